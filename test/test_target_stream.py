"""The published target stream through ROS (issue #16), with the default
motion limits (0.25 m/s, 1 rad/s, 2.5 m/s², 10 rad/s²): a master circling
twice as fast as the target may move, the wall moved 1 cm (joined) and
10 cm (disconnected until the clutch is released and engaged again).
Speed and acceleration are taken from the targets' header stamps; every
target satisfies the task it is published for; the wrench pulls toward
the projection, not toward the lagging target."""
import math
import threading
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from pmf_helpers import load_yaml, pose_to_rt, residuals
from pmf_msgs.msg import GuidanceStatus
from pmf_operator import NOZZLE_DOWN_X
from std_msgs.msg import Bool

PAINT = load_yaml("painting.yaml")
LIMITS = {"speed": 0.25, "angular speed": 1.0, "acceleration": 2.5, "angular acceleration": 10.0}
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


def rotvec(q0, q1):
    """Rotation vector of q1 · q0⁻¹ (quaternions x y z w)."""
    x0, y0, z0, w0 = q0
    x1, y1, z1, w1 = q1
    # q1 * conj(q0)
    w = w1 * w0 + x1 * x0 + y1 * y0 + z1 * z0
    x = -w1 * x0 + x1 * w0 - y1 * z0 + z1 * y0
    y = -w1 * y0 + x1 * z0 + y1 * w0 - z1 * x0
    z = -w1 * z0 - x1 * y0 + y1 * x0 + z1 * w0
    v = np.array([x, y, z])
    if w < 0:
        v, w = -v, -w
    n = np.linalg.norm(v)
    return v * (2 * math.atan2(n, w) / n) if n > 0 else v


def stream_figures(targets, sent):
    """The largest speed, angular speed, acceleration and angular
    acceleration of a target stream (by header stamp; a repeated stamp is
    a repeated target; `sent`: the stamps of every master sample)."""
    # Times from the first second, in integer nanoseconds first (seconds
    # since 1970 as floats keep only 0.2 µs).
    base = min(sec for sec, _ in sent)
    at = lambda sec, ns: ((sec - base) * 1_000_000_000 + ns) * 1e-9  # noqa: E731
    by_stamp = {}
    for _, m in targets:
        by_stamp[at(m.header.stamp.sec, m.header.stamp.nanosec)] = m.pose
    seq = sorted(by_stamp.items())
    sent = np.array(sorted(at(sec, ns) for sec, ns in sent))
    worst = dict.fromkeys(LIMITS, 0.0)
    prev_v = None
    for (t0, p0), (t1, p1) in zip(seq, seq[1:]):
        h = t1 - t0
        # A dropped target between these two (a master sample's, or more
        # than 1.5 ms between targets: the node publishes at least every
        # tick while the target moves, and the subscriber drops some when
        # the Python process stalls): no acceleration across it. Nor over
        # intervals under 0.5 ms (the Python publisher's jitter; see the
        # docs/guidance.md on irregular sample intervals).
        lo, hi = np.searchsorted(sent, t0 + 1e-10), np.searchsorted(sent, t1 - 1e-10)
        broken = h > 1.5e-3 or h < 0.5e-3 or hi > lo
        if broken:
            prev_v = None
        a = np.array([p0.position.x, p0.position.y, p0.position.z])
        b = np.array([p1.position.x, p1.position.y, p1.position.z])
        q0 = (p0.orientation.x, p0.orientation.y, p0.orientation.z, p0.orientation.w)
        q1 = (p1.orientation.x, p1.orientation.y, p1.orientation.z, p1.orientation.w)
        v, w = (b - a) / h, rotvec(q0, q1) / h
        if h <= 0.05:
            worst["speed"] = max(worst["speed"], np.linalg.norm(v))
            worst["angular speed"] = max(worst["angular speed"], np.linalg.norm(w))
        if prev_v is not None:
            acc = np.linalg.norm(v - prev_v[0]) / h
            worst["acceleration"] = max(worst["acceleration"], np.linalg.norm(v - prev_v[0]) / h)
            worst["angular acceleration"] = max(worst["angular acceleration"], np.linalg.norm(w - prev_v[1]) / h)
        prev_v = None if broken else (v, w)
    return worst, len(seq)


def assert_within_limits(op, targets, what):
    with op.lock:
        sent = list(op.sent)
    worst, n = stream_figures(targets, sent)
    print(f"{what}: {n} targets; " + ", ".join(f"{k} {v:.4f}" for k, v in worst.items()))
    assert n > 100, f"{what}: only {n} targets"
    for k, v in worst.items():
        assert v <= MARGIN * LIMITS[k], f"{what}: {k} {v:.4f} over the limit {LIMITS[k]}"


def publish_wall(op, x):
    """Publishes the wall's pose: at x, unturned."""
    m = PoseStamped()
    m.header.frame_id = "wall"
    m.pose.position.x = x
    m.pose.orientation.w = 1.0
    op.fixed_pub.publish(m)


def circling_while_the_wall_moves(op, x):
    """Streams the circle for 1.5 s, the wall moved to x 0.3 s in; returns
    what `Operator.streamed` returns."""
    timer = threading.Timer(0.3, publish_wall, (op, x))
    timer.start()
    try:
        return op.streamed(1.5, circle)
    finally:
        timer.join()


def on_task(task, targets):
    return [max(residuals(task, *pose_to_rt(m.pose))) < 1e-9 for _, m in targets]


def test_the_target_follows_within_the_limits_along_the_subspace_and_the_wrench_pulls_to_the_projection(op):
    op.stream(1.0, circle)
    op.clear()
    op.stream(2.0, circle)
    time.sleep(0.1)
    with op.lock:
        targets, wrenches, statuses = list(op.targets), list(op.wrenches), [m for _, m in op.statuses]
    assert_within_limits(op, targets, "circling at 0.5 m/s")
    assert all(on_task(PAINT, targets)), "every target on the painting task"
    lags = [s.lag_distance for s in statuses if s.state == GuidanceStatus.GUIDING]
    assert lags and max(lags) > 0.01, f"the master outruns the target: lag up to {max(lags, default=0):.4f} m"
    print(f"lag behind the projection up to {max(lags) * 1e3:.1f} mm")
    # The wrench pulls toward the projection (along the wall normal only),
    # not toward the lagging target.
    for _, w in wrenches:
        f = w.wrench.force
        assert f.x > 0 and abs(f.y) < 1e-6 and abs(f.z) < 1e-6, f


def test_a_small_wall_move_is_joined_and_a_large_one_waits_for_the_clutch(op):
    pub = op.node.create_publisher(Bool, "operator_present", 10)
    try:
        op.stream(0.5, circle)
        # 1 cm: joined within the limits.
        targets, _, statuses = circling_while_the_wall_moves(op, 1.01)
        states = [m.state for m in statuses]
        assert_within_limits(op, targets, "wall moved 1 cm")
        assert GuidanceStatus.JOINING in states and states[-1] == GuidanceStatus.GUIDING, states
        assert all(on_task(painting_at(1.01), targets[-200:])), "on the moved wall after joining"
        # 10 cm: disconnected, stopped on the old wall, no pull.
        targets, wrenches, statuses = circling_while_the_wall_moves(op, 1.11)
        assert_within_limits(op, targets, "wall moved 10 cm")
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
        targets, _, statuses = op.streamed(2.0, circle)
        states = [m.state for m in statuses]
        assert_within_limits(op, targets, "joining after the clutch")
        assert GuidanceStatus.JOINING in states and states[-1] == GuidanceStatus.GUIDING, states
        assert all(on_task(painting_at(1.11), targets[-200:])), "on the far wall after joining"
    finally:
        # Put the wall back (disconnected again), and join it.
        publish_wall(op, 1.0)
        op.stream(0.3, circle)
        pub.publish(Bool(data=False))
        op.stream(0.1, circle)
        pub.publish(Bool(data=True))
        op.stream(1.0, circle)
        op.node.destroy_publisher(pub)
