"""Parameters: listed, read and validated through the standard parameter
services; every accepted change announced on /parameter_events."""
import time

import pytest
import rclpy
from conftest import call
from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.qos import qos_profile_parameter_events

EXPECTED = {"task_file", "loop_rate_hz", "stiffness_linear", "max_force", "master_timeout_s", "guidance_enabled"}


@pytest.fixture(scope="module")
def param_clients(ros, pmf_node):
    c = {
        "list": ros.create_client(ListParameters, "/pmf_node/list_parameters"),
        "get": ros.create_client(GetParameters, "/pmf_node/get_parameters"),
        "set": ros.create_client(SetParameters, "/pmf_node/set_parameters"),
    }
    for name, cl in c.items():
        assert cl.wait_for_service(timeout_sec=20.0), f"{name}:\n{pmf_node.output()}"
    return c


def test_parameters_are_listed_and_read(ros, param_clients):
    r = call(ros, param_clients["list"], ListParameters.Request())
    assert EXPECTED <= set(r.result.names), r.result.names
    g = call(ros, param_clients["get"], GetParameters.Request(names=["loop_rate_hz", "task_file", "max_force"]))
    assert g.values[0].type == ParameterType.PARAMETER_DOUBLE and g.values[0].double_value == 1000.0
    assert g.values[1].string_value == "config/tasks/painting.yaml"
    assert g.values[2].double_value == 10.0


def test_invalid_values_are_refused_with_the_parameter_named(ros, param_clients):
    bad = Parameter(name="max_force", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-1.0))
    r = call(ros, param_clients["set"], SetParameters.Request(parameters=[bad]))
    assert not r.results[0].successful and "max_force" in r.results[0].reason
    good = Parameter(name="max_force", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=8.0))
    r = call(ros, param_clients["set"], SetParameters.Request(parameters=[good]))
    assert r.results[0].successful, r.results[0].reason
    g = call(ros, param_clients["get"], GetParameters.Request(names=["max_force"]))
    assert g.values[0].double_value == 8.0


def test_start_up_only_parameters_are_refused_while_running(ros, param_clients):
    """A start-up-only parameter set at run time would change nothing: it is
    refused with the reason, and keeps its value."""
    p = Parameter(name="loop_rate_hz", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=5000.0))
    r = call(ros, param_clients["set"], SetParameters.Request(parameters=[p]))
    assert not r.results[0].successful and "start-up" in r.results[0].reason, r.results[0].reason
    g = call(ros, param_clients["get"], GetParameters.Request(names=["loop_rate_hz"]))
    assert g.values[0].double_value == 1000.0
    topic = Parameter(name="master_pose_topic",
                      value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="/elsewhere"))
    r = call(ros, param_clients["set"], SetParameters.Request(parameters=[topic]))
    assert not r.results[0].successful and "master_pose_topic" in r.results[0].reason


def test_accepted_changes_are_announced_on_parameter_events(ros, param_clients):
    events = []
    sub = ros.create_subscription(ParameterEvent, "/parameter_events", events.append, qos_profile_parameter_events)
    try:
        # Let the subscription match the node's writer.
        deadline = time.monotonic() + 5.0
        while sub.get_publisher_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(ros, timeout_sec=0.05)
        # Events of earlier changes that the node's writer still holds for
        # late joiners arrive first: drain them.
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            rclpy.spin_once(ros, timeout_sec=0.05)
        events.clear()

        def set_force(value):
            p = Parameter(name="max_force",
                          value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
            return call(ros, param_clients["set"], SetParameters.Request(parameters=[p])).results[0]

        def ours():
            deadline = time.monotonic() + 3.0
            while time.monotonic() < deadline:
                rclpy.spin_once(ros, timeout_sec=0.05)
            return [e for e in events if e.node == "/pmf_node"]

        assert not set_force(-2.0).successful
        assert ours() == [], "a refused value is not announced"
        assert set_force(7.5).successful
        got = ours()
        assert len(got) == 1, got
        changed = {p.name: p.value for p in got[0].changed_parameters}
        assert changed["max_force"].type == ParameterType.PARAMETER_DOUBLE
        assert changed["max_force"].double_value == 7.5
        assert got[0].stamp.sec > 0
    finally:
        ros.destroy_subscription(sub)
