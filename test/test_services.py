"""The node's services, called like a user from rclpy; every returned pose
is checked against every constraint with numpy (pmf_helpers.residuals)."""
import math

import numpy as np
import pytest
from conftest import call
from pmf_helpers import load_yaml, pose_to_rt, residuals, task_msg
from pmf_msgs.srv import SetTask, Solve
from std_srvs.srv import SetBool, Trigger

TOL = 1e-9


@pytest.fixture(scope="module")
def clients(ros, pmf_node):
    c = {
        "solve": ros.create_client(Solve, "/pmf_node/solve"),
        "set_task": ros.create_client(SetTask, "/pmf_node/set_task"),
        "clear_task": ros.create_client(Trigger, "/pmf_node/clear_task"),
        "enable": ros.create_client(SetBool, "/pmf_node/enable_guidance"),
    }
    for name, cl in c.items():
        assert cl.wait_for_service(timeout_sec=20.0), f"{name} not available:\n{pmf_node.output()}"
    return c


def solve(ros, clients, t):
    return call(ros, clients["solve"], Solve.Request(task=task_msg(t)))


def check_all(t, resp):
    for s in resp.solutions:
        R, tr = pose_to_rt(s.pose)
        res = residuals(t, R, tr)
        assert max(res) < TOL, (s, res)


def yaw_pose(x, y, z, yaw):
    R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    return R, np.array([x, y, z])


def has(resp, R, t):
    for s in resp.solutions:
        R2, t2 = pose_to_rt(s.pose)
        if np.linalg.norm(R2 - R) < 1e-9 and np.linalg.norm(t2 - t) < 1e-9:
            return True
    return False


@pytest.mark.parametrize("name,dv,dh,alpha", [
    ("assembly_a.yaml", 0.05, 0.04, 0.35), ("assembly_b.yaml", 0.0, 0.04, 0.35),
    ("assembly_c.yaml", 0.0, 0.0, 0.35), ("assembly_d.yaml", 0.0, 0.0, 0.0)])
def test_assembly_sequence(ros, clients, name, dv, dh, alpha):
    t = load_yaml(name)
    r = solve(ros, clients, t)
    assert r.code == Solve.Response.OK, r.message
    assert r.complete and r.dof == 0
    check_all(t, r)
    x, y, z = 0.5 + 0.4 + dv, -0.15 + 0.01 + dh, 0.8
    assert len(r.solutions) == (2 if alpha else 1)
    assert has(r, *yaw_pose(x, y, z, alpha)) and has(r, *yaw_pose(x, y, z, -alpha))


def test_thirty_two_solutions(ros, clients):
    t = load_yaml("thirty_two.yaml")
    r = solve(ros, clients, t)
    assert r.code == Solve.Response.OK and len(r.solutions) == 32
    check_all(t, r)
    poses = [np.concatenate([pose_to_rt(s.pose)[0].ravel(), pose_to_rt(s.pose)[1]]) for s in r.solutions]
    for i in range(32):
        for j in range(i + 1, 32):
            assert np.linalg.norm(poses[i] - poses[j]) > 1e-6


def test_incompatible_names_both_constraints(ros, clients):
    r = solve(ros, clients, load_yaml("incompatible.yaml"))
    assert r.code == Solve.Response.INCOMPATIBLE
    assert list(r.conflicting) == [0, 1]
    assert len(r.solutions) == 0
    assert "conflicting" in r.message


def test_painting_through_set_task(ros, clients):
    t = load_yaml("painting.yaml")
    r = call(ros, clients["set_task"], SetTask.Request(task=task_msg(t), selection=SetTask.Request.SELECT_NEAREST_REFERENCE))
    assert r.code == SetTask.Response.OK, r.message
    assert r.solution.dof == 3 and r.solution_count == 1
    R, tr = pose_to_rt(r.solution.pose)
    assert max(residuals(t, R, tr)) < TOL
    # Nozzle (mobile z) points at the wall (+x), 0.2 m in front of it.
    assert np.allclose(R[:, 2], [1, 0, 0], atol=1e-12) and abs(tr[0] - 0.8) < 1e-12
    assert {p.name for p in r.solution.parameters} == {"theta", "u", "v"}


def bad_cases():
    """(description, mutate(task dict or msg), expected field in the message)."""
    def msg_mut(f):
        return ("msg", f)

    def zero_dir(m):
        m.mobile_elements[0].direction.x = 0.0
        m.mobile_elements[0].direction.y = 0.0
        m.mobile_elements[0].direction.z = 0.0

    def nan_value(m):
        m.constraints[0].value = float("nan")

    def nan_point(m):
        m.fixed_elements[0].position.x = float("nan")

    def unknown_id(m):
        m.constraints[0].fixed_element = "no_such_element"

    def unsupported(m):
        m.constraints[0].relation = 2  # parallel between two points
        m.constraints[0].mobile_element = "p"
        m.constraints[0].fixed_element = "a"

    def empty(m):
        del m.constraints[:]

    def bad_quat(m):
        m.fixed_objects[0].pose.orientation.w = 2.0

    return [
        ("zero-length direction", "painting.yaml", zero_dir, "task.mobile_elements[0].direction"),
        ("NaN value", "painting.yaml", nan_value, "task.constraints[0].value"),
        ("NaN coordinate", "painting.yaml", nan_point, "task.fixed_elements[0].position"),
        ("unknown element id", "painting.yaml", unknown_id, "task.constraints[0].fixed_element"),
        ("unsupported pair", "incompatible.yaml", unsupported, "task.constraints[0].relation"),
        ("empty task", "painting.yaml", empty, "task.constraints"),
        ("non-unit quaternion", "painting.yaml", bad_quat, "task.fixed_objects[0].pose.orientation"),
    ]


@pytest.mark.parametrize("desc,base,mutate,field", bad_cases(), ids=[c[0] for c in bad_cases()])
def test_bad_input_is_refused_and_the_node_keeps_serving(ros, clients, pmf_node, desc, base, mutate, field):
    m = task_msg(load_yaml(base))
    mutate(m)
    r = call(ros, clients["solve"], Solve.Request(task=m))
    assert r.code == Solve.Response.INVALID_REQUEST, (desc, r.message)
    assert field in r.message, (desc, r.message)
    s = call(ros, clients["set_task"], SetTask.Request(task=m))
    assert s.code == SetTask.Response.INVALID_REQUEST and field in s.message
    # A good request still succeeds.
    good = solve(ros, clients, load_yaml("assembly_d.yaml"))
    assert good.code == Solve.Response.OK and len(good.solutions) == 1
    assert pmf_node.alive()


def test_clear_and_enable(ros, clients):
    r = call(ros, clients["clear_task"], Trigger.Request())
    assert r.success
    r = call(ros, clients["enable"], SetBool.Request(data=False))
    assert r.success and "disabled" in r.message
    r = call(ros, clients["enable"], SetBool.Request(data=True))
    assert r.success and "enabled" in r.message
