# Environment for the project-local ROS 2 Jazzy (pip wheels in .venv) and the
# pmf_msgs interface package built from msg/. Source it: `. launch_scripts/env.sh`.
PMF_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PMF_ROOT
export PMF_VENV="$PMF_ROOT/.venv"
export PMF_MSGS_PREFIX="$PMF_ROOT/.ros_install"
# tf2_msgs for the tests (setup.sh builds it from test/interfaces): last in
# every path, so a system tf2_msgs sourced before this wins over it.
PMF_TEST_PREFIX="$PMF_ROOT/.ros_test_install"
PMF_SITE="$PMF_VENV/lib/python3.11/site-packages"
export AMENT_PREFIX_PATH="$PMF_MSGS_PREFIX:$PMF_VENV:$PMF_TEST_PREFIX"
export CMAKE_PREFIX_PATH="$PMF_MSGS_PREFIX:$PMF_VENV"
export PYTHONPATH="$PMF_MSGS_PREFIX/lib/python3.11/site-packages:$PMF_SITE${PYTHONPATH:+:$PYTHONPATH}:$PMF_TEST_PREFIX/lib/python3.11/site-packages"
export LD_LIBRARY_PATH="$PMF_MSGS_PREFIX/lib:$PMF_VENV/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}:$PMF_TEST_PREFIX/lib"
export PATH="$PMF_VENV/bin:$PATH"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DISTRO=jazzy
