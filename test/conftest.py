import os
import sys
import time

import pytest
import rclpy
from rclpy.node import Node

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pmf_helpers import NodeProcess  # noqa: E402


def pytest_sessionstart(session):
    if os.environ.get("PMF_IN_NETNS") not in ("1", "0"):
        pytest.exit("run the rclpy tests through launch_scripts/test.sh (private network namespace)", returncode=3)


@pytest.fixture(scope="session")
def ros():
    rclpy.init()
    node = Node("pmf_test_client")
    yield node
    node.destroy_node()
    rclpy.shutdown()


_clients = {}


def client(ros, srv_type, name):
    """One client per (type, name) for the session: a fresh client's first
    response can be lost while DDS is still matching its reply reader."""
    key = (srv_type, name)
    if key not in _clients:
        _clients[key] = ros.create_client(srv_type, name)
    return _clients[key]


def call(ros, client, request, timeout=10.0, attempts=3):
    """Calls a service; re-sends if no answer came (the request or its reply
    can be lost while a new client's endpoints are still being matched —
    the node answers every request it receives). Each attempt is reported."""
    for attempt in range(attempts):
        future = client.call_async(request)
        rclpy.spin_until_future_complete(ros, future, timeout_sec=timeout / attempts if attempt < attempts - 1 else timeout)
        if future.done():
            if attempt:
                print(f"service call answered on attempt {attempt + 1}")
            return future.result()
        client.remove_pending_request(future)
    raise AssertionError(f"service call timed out after {attempts} attempts")


@pytest.fixture(scope="module")
def pmf_node(request):
    """The node with the default configuration (painting task active), with
    the test module's NODE_PARAMS over it when it has some."""
    yield from running_node(getattr(request.module, "NODE_PARAMS", None))


def running_node(params=None):
    """pmf_node started with `params` over the defaults, stopped by PID at
    the end (it must exit cleanly): the body of a node fixture."""
    proc = NodeProcess(params)
    time.sleep(0.3)
    yield proc
    rc = proc.stop()
    assert rc == 0, f"pmf_node exited with {rc}:\n{proc.output()[-3000:]}"


@pytest.fixture(scope="module")
def op(ros, pmf_node):
    """An rclpy operator connected to the module's node."""
    yield from connected_operator(pmf_node)


def parameter(name, value):
    """An rcl_interfaces Parameter typed by `value`: bool, int, float, str, or
    a list of str."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue

    if isinstance(value, bool):
        v = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    elif isinstance(value, int):
        v = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    elif isinstance(value, float):
        v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    elif isinstance(value, str):
        v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    else:
        v = ParameterValue(type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=list(value))
    return Parameter(name=name, value=v)


def set_parameters(ros, *params):
    """Sets `params` (Parameters) on /pmf_node at once through its
    set_parameters service: their results, in order."""
    from rcl_interfaces.srv import SetParameters

    setter = client(ros, SetParameters, "/pmf_node/set_parameters")
    assert setter.wait_for_service(timeout_sec=10), "no /pmf_node/set_parameters"
    return call(ros, setter, SetParameters.Request(parameters=list(params))).results


def connected_operator(node, streams=True):
    """An rclpy operator connected to `node`: the body of an operator fixture."""
    from pmf_operator import Operator

    o = Operator(streams)
    o.wait_ready(node.output)
    yield o
    o.close()


# Node parameters for tests that record the whole target stream: a deep
# writer history, so that a reliable reader loses nothing.
DEEP_TARGETS = {"qos_overrides./target_pose.publisher.depth": 2000}


@pytest.fixture(scope="module")
def recorder(op):
    """Every target as (stamp ns, pose 7-tuple), reliably (a deep queue; run
    the node with DEEP_TARGETS)."""
    from geometry_msgs.msg import PoseStamped
    from grid_check import pose_tuple, stamp_ns
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    got = []
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    sub = op.node.create_subscription(
        PoseStamped, "target_pose", lambda m: got.append((stamp_ns(m), pose_tuple(m))), qos)
    time.sleep(1.0)
    yield got
    op.destroy(sub)
