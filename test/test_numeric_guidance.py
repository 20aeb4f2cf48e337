"""Guidance on a subspace only the numeric stage describes (two runners on
two rails, a tool tip at a fixed reach from a landmark: 1 DOF in a local
chart): targets satisfy every constraint, the wrench pulls the master back,
and the solve service says how the solution was found."""
import math
import time

import numpy as np
import pytest
from conftest import call, client, connected_operator, running_node
from pmf_helpers import UNLIMITED, load_yaml, pose_to_rt, residuals, task_msg
from pmf_msgs.msg import GuidanceStatus
from pmf_msgs.srv import Solve
from pmf_operator import matched

RAILS = load_yaml("two_rails_reach.yaml")
# The pose the task was built from (on the subspace).
BASE_T = np.array([0.4, 0.1, 0.3])
BASE_Q = (0.102598, 0.205196, 0.307794, 0.923381)


@pytest.fixture(scope="module")
def rails_node():
    # The target follows the projection at once: the wrench is checked
    # against it (the motion limits are tested in test_target_stream.py
    # and, on this subspace, in tests/target_stream.rs).
    yield from running_node({"task_file": "config/tasks/two_rails_reach.yaml", **UNLIMITED})


@pytest.fixture(scope="module")
def rails_op(ros, rails_node):
    yield from connected_operator(rails_node)


def off_the_rails(t):
    """The master a few centimetres off the subspace, moving."""
    pos = BASE_T + np.array([0.03 * math.sin(5 * t), 0.02 * math.cos(3 * t), 0.015])
    return tuple(pos), BASE_Q


def test_the_solve_service_marks_the_solution_numeric(ros, rails_node):
    r = call(ros, client(ros, Solve, "/pmf_node/solve"), Solve.Request(task=task_msg(RAILS)))
    assert r.code == Solve.Response.OK, r.message
    assert len(r.solutions) >= 1
    assert all(s.method == "numeric" for s in r.solutions), [s.method for s in r.solutions]
    assert r.solutions[0].dof == 1
    assert not r.complete, "a multi-start search does not prove the list complete"


def test_the_certified_search_answers_complete_through_the_service(ros, rails_node):
    # A door on a hinge, its corner on a sloping floor, its handle at a
    # distance from a fixed point: the certified search finds both turns and
    # proves there is no other.
    door = load_yaml("door_hinge.yaml")
    r = call(ros, client(ros, Solve, "/pmf_node/solve"), Solve.Request(task=task_msg(door)))
    assert r.code == Solve.Response.OK, r.message
    assert r.complete, r.message
    assert len(r.solutions) == 2
    assert all(s.method == "numeric" and s.dof == 0 for s in r.solutions), [s.method for s in r.solutions]
    for s in r.solutions:
        R, t = pose_to_rt(s.pose)
        assert max(residuals(door, R, t)) < 1e-9
    # The pose the task was built from (0.4 rad about z, 0.1 m up) is one.
    built = [s for s in r.solutions if abs(s.pose.position.z - 0.1) < 1e-9]
    assert len(built) == 1 and abs(built[0].pose.orientation.z - 0.198669330795) < 1e-9


def test_targets_satisfy_every_constraint_and_wrenches_pull_back(rails_op):
    op = rails_op
    op.clear()
    n = op.stream(2.0, off_the_rails)
    time.sleep(0.2)
    with op.lock:
        targets = list(op.targets)
    assert n > 1000 and len(targets) > 0.2 * n, f"{len(targets)} targets for {n} master poses"
    for _, m in targets:
        R, t = pose_to_rt(m.pose)
        assert max(residuals(RAILS, R, t)) < 1e-9
    pairs = matched(op, targets)
    assert len(pairs) > 0.2 * n
    wpairs = matched(op, op.wrenches)
    assert len(wpairs) > 0.2 * n
    by_stamp = {(m.header.stamp.sec, m.header.stamp.nanosec): m for _, m in pairs}
    pulled = 0
    # The pull blends in from zero at engagement: the first wrench may be 0.
    for k, ((pos, _), w) in enumerate(wpairs):
        target = by_stamp.get((w.header.stamp.sec, w.header.stamp.nanosec))
        if target is None:
            continue
        p = target.pose.position
        towards = np.array([p.x, p.y, p.z]) - pos
        f = np.array([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
        assert np.linalg.norm(f) <= 10.0 + 1e-9
        if np.linalg.norm(towards) > 1e-3 and not (k == 0 and np.linalg.norm(f) == 0.0):
            assert np.dot(f, towards) > 0, "the force pulls the master toward its target"
            pulled += 1
    assert pulled > 100
    with op.lock:
        seen = [m for _, m in op.statuses]
    assert any(m.state == GuidanceStatus.GUIDING and m.dof == 1 and m.task_name == "two_rails_reach" for m in seen), seen[-3:]
