"""The published target stream through ROS (issues #16, #25), with the
default motion limits (0.25 m/s, 0.8 rad/s, 1 m/s², 2 rad/s², 500 m/s³,
1000 rad/s³): a master circling twice as fast as the target may move, the
wall moved 1 cm (joined) and 10 cm (disconnected until the clutch is
released and engaged again). Speed, acceleration and jerk are checked on a
1 kHz grid of the targets' header stamps (test/grid_check.py, every target
recorded by a reliable reader); every target satisfies the task it is
published for; the wrench pulls toward the projection, not toward the
lagging target."""
import math
import threading
import time

from grid_check import NODE_DEFAULT, describe, figures, on_grid, over
from pmf_helpers import load_yaml, pose_to_rt, residuals
from pmf_msgs.msg import GuidanceStatus
from pmf_operator import NOZZLE_DOWN_X, publish_wall
from std_msgs.msg import Bool

from conftest import DEEP_TARGETS

PAINT = load_yaml("painting.yaml")
MARGIN = 1.01


def painting_at(wall_x):
    """The painting task with the wall at x = wall_x."""
    t = load_yaml("painting.yaml")
    t["fixed"][0]["pose"]["position"][0] = wall_x
    return t


def circle(t):
    """2 cm short of the wall plane x = 0.8, a circle of 10 cm at 5 rad/s
    (0.5 m/s), the nozzle at the wall."""
    return (0.78, 0.1 + 0.1 * math.cos(5 * t), 0.3 + 0.1 * math.sin(5 * t)), NOZZLE_DOWN_X


# The node's parameters (conftest's pmf_node): every target recorded.
NODE_PARAMS = DEEP_TARGETS


def assert_within_limits(recorded, what):
    """The recorded targets on the 1 kHz grid: every limit kept."""
    grid = on_grid(list(recorded))
    worst = figures(grid)
    print(f"{what}: {len(grid)} grid cycles; {describe(worst)}")
    assert len(grid) > 100, f"{what}: only {len(grid)} grid cycles"
    assert not over(worst, NODE_DEFAULT, MARGIN), f"{what}: over the limits: {over(worst, NODE_DEFAULT, MARGIN)}"


def circling_while_the_wall_moves(op, recorder, x):
    """Streams the circle for 1.5 s, the wall moved to x 0.3 s in; returns
    what `Operator.streamed` returns (the recorder cleared first)."""
    recorder.clear()
    timer = threading.Timer(0.3, publish_wall, (op, x))
    timer.start()
    try:
        return op.streamed(1.5, circle)
    finally:
        timer.join()


def joined(states):
    """Joining, then guiding. (Not necessarily the last state: a stall of
    this Python stream on a loaded machine can leave a stale master at the
    end; one CI run's last status said STALE_INPUT.)"""
    if GuidanceStatus.JOINING not in states:
        return False
    return GuidanceStatus.GUIDING in states[states.index(GuidanceStatus.JOINING):]


def on_task(task, targets):
    return [max(residuals(task, *pose_to_rt(m.pose))) < 1e-9 for _, m in targets]


def test_the_target_follows_within_the_limits_along_the_subspace_and_the_wrench_pulls_to_the_projection(op, recorder):
    op.stream(1.0, circle)
    op.clear()
    recorder.clear()
    op.stream(2.0, circle)
    time.sleep(0.1)
    with op.lock:
        targets, wrenches, statuses = list(op.targets), list(op.wrenches), [m for _, m in op.statuses]
    assert_within_limits(recorder, "circling at 0.5 m/s")
    assert all(on_task(PAINT, targets)), "every target on the painting task"
    lags = [s.lag_distance for s in statuses if s.state == GuidanceStatus.GUIDING]
    assert lags and max(lags) > 0.01, f"the master outruns the target: lag up to {max(lags, default=0):.4f} m"
    print(f"lag behind the projection up to {max(lags) * 1e3:.1f} mm")
    # The wrench pulls toward the projection (along the wall normal only),
    # not toward the lagging target.
    for _, w in wrenches:
        f = w.wrench.force
        assert f.x > 0 and abs(f.y) < 1e-6 and abs(f.z) < 1e-6, f


def test_a_small_wall_move_is_joined_and_a_large_one_waits_for_the_clutch(op, recorder):
    pub = op.node.create_publisher(Bool, "operator_present", 10)
    try:
        op.stream(0.5, circle)
        # 1 cm: joined within the limits.
        targets, _, statuses = circling_while_the_wall_moves(op, recorder, 1.01)
        states = [m.state for m in statuses]
        assert_within_limits(recorder, "wall moved 1 cm")
        assert joined(states), states
        assert all(on_task(painting_at(1.01), targets[-200:])), "on the moved wall after joining"
        # 10 cm: disconnected, stopped on the old wall, no pull.
        targets, wrenches, statuses = circling_while_the_wall_moves(op, recorder, 1.11)
        assert_within_limits(recorder, "wall moved 10 cm")
        assert statuses[-1].state == GuidanceStatus.DISCONNECTED, statuses[-1]
        assert "clutch" in statuses[-1].state_text and 0.09 < statuses[-1].lag_distance < 0.11, statuses[-1]
        assert all(on_task(painting_at(1.01), targets)), "held on the old wall"
        last = [m.pose.position for _, m in targets[-50:]]
        assert all(abs(p.y - last[-1].y) + abs(p.z - last[-1].z) < 1e-12 for p in last), "stopped"
        f = wrenches[-1][1].wrench.force
        assert f.x == 0.0 and f.y == 0.0 and f.z == 0.0
        # The clutch released and engaged again: joined.
        pub.publish(Bool(data=False))
        op.stream(0.2, circle)
        pub.publish(Bool(data=True))
        recorder.clear()
        targets, _, statuses = op.streamed(2.0, circle)
        states = [m.state for m in statuses]
        assert_within_limits(recorder, "joining after the clutch")
        assert joined(states), states
        assert all(on_task(painting_at(1.11), targets[-200:])), "on the far wall after joining"
    finally:
        # Put the wall back (disconnected again), and join it.
        publish_wall(op, 1.0)
        op.stream(0.3, circle)
        pub.publish(Bool(data=False))
        op.stream(0.1, circle)
        pub.publish(Bool(data=True))
        op.stream(1.0, circle)
        op.destroy(pub)
