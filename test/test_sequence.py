"""Task sequences through the `follow_sequence` action (rclpy ActionClient
on Fast DDS against ros2-client's action server): the paper's assembly
a → d followed by a simulated operator who asks the node where each step's
pose is (`instance`), moves the master there and holds it; every reached
pose checked against its step's task; cancel mid-way (zero wrench, task
cleared); a step that is incompatible; a fixed object moved during a step
(the step and the next follow it); a manual step completed by
`next_step`; a second goal refused while one runs."""
import copy
import time

import numpy as np
import pytest
import rclpy
from action_msgs.msg import GoalStatus
from conftest import call, client, running_node
from geometry_msgs.msg import PoseStamped
from pmf_helpers import UNLIMITED, load_yaml, pose_to_rt, residuals, task_msg
from pmf_msgs.action import FollowSequence
from pmf_msgs.msg import GuidanceStatus, SequenceStep
from pmf_msgs.srv import Instance
from pmf_operator import Follower as _Follower
from rclpy.action import ActionClient
from std_srvs.srv import Trigger

def Follower(ros, op, feedback, **kw):
    """The simulated operator, asking this session's `instance` client."""
    return _Follower(client(ros, Instance, "/pmf_node/instance"), op, feedback, **kw)


STEPS = [load_yaml(f"assembly_{c}.yaml") for c in "abcd"]
SUCCEEDED, CANCELED, INCOMPATIBLE, INVALID, ABORTED = 0, 1, 2, 3, 4


@pytest.fixture(scope="module")
def pmf_node():
    yield from running_node(UNLIMITED)


@pytest.fixture(scope="module")
def action(ros, pmf_node):
    c = ActionClient(ros, FollowSequence, "/pmf_node/follow_sequence")
    assert c.wait_for_server(timeout_sec=20), "follow_sequence not available"
    yield c
    c.destroy()


def send(ros, action, goal, feedback):
    fut = action.send_goal_async(goal, feedback_callback=lambda m: feedback.append(m.feedback))
    rclpy.spin_until_future_complete(ros, fut, timeout_sec=10)
    assert fut.done(), "no goal response"
    return fut.result()


def result_of(ros, handle, timeout=60):
    fut = handle.get_result_async()
    rclpy.spin_until_future_complete(ros, fut, timeout_sec=timeout)
    assert fut.done(), "no result"
    return fut.result()


def test_the_assembly_sequence_a_to_d(ros, op, action):
    feedback = []
    with Follower(ros, op, feedback):
        handle = send(ros, action, FollowSequence.Goal(sequence_file="config/sequences/assembly.yaml"), feedback)
        assert handle.accepted
        # A second goal while this one runs is refused.
        other = send(ros, action, FollowSequence.Goal(sequence_file="config/sequences/assembly.yaml"), [])
        assert not other.accepted
        res = result_of(ros, handle)
    assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.message
    r = res.result
    assert r.code == SUCCEEDED and r.steps_completed == 4 and len(r.reached) == 4, r
    for task, pose in zip(STEPS, r.reached):
        R, t = pose_to_rt(pose)
        assert max(residuals(task, R, t)) < 1e-9, task["name"]
    steps = [f.step for f in feedback]
    assert steps == sorted(steps) and set(steps) == {0, 1, 2, 3}, steps
    assert all(f.step_count == 4 and f.dof == 0 for f in feedback)
    # Each step completed only after the operator held within 2 mm and
    # 0.02 rad for its dwell (0.5 s).
    for k in range(4):
        last = [f for f in feedback if f.step == k][-1]
        assert last.dwell >= 0.5 - 1e-9 and last.distance <= 0.002 and last.angle <= 0.02, last


def test_cancel_mid_way_stops_guidance(ros, op, action):
    feedback = []
    with Follower(ros, op, feedback, until_step=1):
        handle = send(ros, action, FollowSequence.Goal(sequence_file="config/sequences/assembly.yaml"), feedback)
        t0 = time.monotonic()
        while (not feedback or feedback[-1].step < 1) and time.monotonic() - t0 < 20:
            rclpy.spin_once(ros, timeout_sec=0.05)
    assert feedback and feedback[-1].step == 1, "step 1 never began"
    fut = handle.cancel_goal_async()
    rclpy.spin_until_future_complete(ros, fut, timeout_sec=10)
    assert fut.done() and len(fut.result().goals_canceling) == 1, fut.result()
    res = result_of(ros, handle)
    assert res.status == GoalStatus.STATUS_CANCELED and res.result.code == CANCELED, res.result.message
    assert res.result.steps_completed == 1 and len(res.result.reached) == 1
    # The task is cleared: idle, zero wrench.
    s = op.wait_status(GuidanceStatus.IDLE)
    assert s.state == GuidanceStatus.IDLE, s.state_text
    op.clear()
    time.sleep(0.3)
    with op.lock:
        wrenches = [w for _, w in op.wrenches]
    assert wrenches and all(w.wrench.force.x == w.wrench.force.y == w.wrench.force.z == 0.0 for w in wrenches)


def step_msg(task, advance=SequenceStep.ADVANCE_DWELL, dwell=0.3):
    return SequenceStep(task=task_msg(task), advance=advance, tolerance_m=0.002, tolerance_rad=0.02, dwell_s=dwell)


def test_an_incompatible_step_ends_the_goal_naming_it(ros, op, action):
    bad = copy.deepcopy(STEPS[1])
    bad["name"] = "assembly_b_impossible"
    # The corner lies on the cover's bottom, which lies on the base's top:
    # it cannot also be 0.1 m above it.
    bad["constraints"].append({"relation": "distance", "mobile": "cover_corner", "fixed": "base_top",
                               "value": 0.1, "side": "positive"})
    feedback = []
    with Follower(ros, op, feedback):
        handle = send(ros, action, FollowSequence.Goal(steps=[step_msg(STEPS[0]), step_msg(bad)]), feedback)
        res = result_of(ros, handle)
    r = res.result
    assert res.status == GoalStatus.STATUS_ABORTED and r.code == INCOMPATIBLE, r.message
    assert "steps[1]" in r.message and "assembly_b_impossible" in r.message, r.message
    assert r.steps_completed == 1 and len(r.reached) == 1


def test_a_fixed_object_moved_during_a_step_is_followed(ros, op, action):
    moved_base = copy.deepcopy(STEPS[0]["fixed"][0]["pose"])
    moved_base["position"] = [p + d for p, d in zip(moved_base["position"], (0.0, 0.1, 0.0))]

    def move_base(step):
        if step == 0:
            m = PoseStamped()
            m.header.frame_id = "base"
            m.pose.position.x, m.pose.position.y, m.pose.position.z = moved_base["position"]
            m.pose.orientation.w = 1.0
            op.fixed_pub.publish(m)
            time.sleep(0.3)

    feedback = []
    with Follower(ros, op, feedback, on_step=move_base):
        handle = send(ros, action, FollowSequence.Goal(steps=[step_msg(STEPS[0]), step_msg(STEPS[1])]), feedback)
        res = result_of(ros, handle)
    r = res.result
    assert r.code == SUCCEEDED, r.message
    for task, pose in zip(STEPS[:2], r.reached):
        moved = copy.deepcopy(task)
        moved["fixed"][0]["pose"] = moved_base
        R, t = pose_to_rt(pose)
        assert max(residuals(moved, R, t)) < 1e-9, task["name"]
        assert max(residuals(task, R, t)) > 0.05, "the step did not follow the moved base"


def test_a_manual_step_completes_on_next_step(ros, op, action):
    nxt = client(ros, Trigger, "/pmf_node/next_step")
    r = call(ros, nxt, Trigger.Request())
    assert not r.success and "no sequence" in r.message
    feedback = []
    goal = FollowSequence.Goal(steps=[step_msg(STEPS[0], advance=SequenceStep.ADVANCE_MANUAL)])
    with Follower(ros, op, feedback):
        handle = send(ros, action, goal, feedback)
        res = None
        try:
            # Held at the pose well past the 0.3 s a dwell step needs (by the
            # node's own dwell count, so a slow machine only takes longer):
            # a manual step waits.
            deadline = time.monotonic() + 30
            while not (feedback and feedback[-1].dwell > 0.6) and time.monotonic() < deadline:
                rclpy.spin_once(ros, timeout_sec=0.05)
            assert feedback and feedback[-1].dwell > 0.6 and feedback[-1].step == 0, feedback[-1:]
            result = handle.get_result_async()
            rclpy.spin_until_future_complete(ros, result, timeout_sec=0.5)
            assert not result.done(), "a manual step completed without next_step"
            r = call(ros, nxt, Trigger.Request())
            assert r.success and "steps[0]" in r.message, r.message
            rclpy.spin_until_future_complete(ros, result, timeout_sec=60)
            assert result.done(), "no result after next_step"
            res = result.result()
        finally:
            # A failure above leaves no goal running into the next test.
            if res is None:
                rclpy.spin_until_future_complete(ros, handle.cancel_goal_async(), timeout_sec=10)
    assert res.result.code == SUCCEEDED and res.result.steps_completed == 1
    R, t = pose_to_rt(res.result.reached[0])
    assert max(residuals(STEPS[0], R, t)) < 1e-9


def test_a_malformed_goal_is_answered_with_the_field(ros, op, action):
    handle = send(ros, action, FollowSequence.Goal(sequence_file="config/sequences/nope.yaml"), [])
    res = result_of(ros, handle)
    assert res.result.code == INVALID and "sequence_file" in res.result.message, res.result.message
    # Any path may be named: a device is refused, not read forever.
    res = result_of(ros, send(ros, action, FollowSequence.Goal(sequence_file="/dev/zero"), []))
    assert res.result.code == INVALID and "not a regular file" in res.result.message, res.result.message
    bad = step_msg(STEPS[0])
    bad.dwell_s = -1.0
    res = result_of(ros, send(ros, action, FollowSequence.Goal(steps=[bad]), []))
    assert res.result.code == INVALID and "steps[0].dwell_s" in res.result.message, res.result.message
