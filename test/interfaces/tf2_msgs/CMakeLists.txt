# The standard tf2_msgs/TFMessage (the pinned ROS 2 wheels do not carry
# tf2_msgs), built for the rclpy tests only, by launch_scripts/setup.sh with
# the same rosidl step as pmf_msgs, into its own prefix (.ros_test_install).
# launch_scripts/env.sh puts that prefix after every other one, so a system
# tf2_msgs, when one is sourced, wins.
cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
