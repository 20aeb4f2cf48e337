"""Guidance through ROS: master poses at 1 kHz in, target poses and wrenches
out, checked geometrically; fixed object moves; stale input; enable/disable."""
import time

import numpy as np
import pytest
from conftest import call, client, parameter, running_node, set_parameters
from geometry_msgs.msg import PoseStamped
from pmf_helpers import UNLIMITED, load_yaml, pose_to_rt, residuals
from pmf_msgs.msg import GuidanceStatus
from pmf_operator import matched, wobbly
from std_srvs.srv import SetBool

PAINT = load_yaml("painting.yaml")


@pytest.fixture(scope="module")
def pmf_node():
    """The node with the target following the projection at once (the
    motion limits and the join rules are tested in test_target_stream.py):
    these tests check the law itself."""
    yield from running_node(UNLIMITED)


def test_targets_satisfy_the_task_and_wrenches_pull_back(op):
    op.clear()
    n = op.stream(3.0, wobbly)
    time.sleep(0.2)
    with op.lock:
        targets = list(op.targets)
    assert n > 2000, f"published only {n} poses in 3 s"
    # Best effort at 1 kHz into a Python client: many samples are dropped on
    # a loaded 2-core machine; enough must arrive for the checks to mean
    # something.
    assert len(targets) > 0.2 * n, f"received {len(targets)} targets for {n} master poses"
    for _, m in targets:
        R, t = pose_to_rt(m.pose)
        assert max(residuals(PAINT, R, t)) < 1e-9
    pairs = matched(op, targets)
    assert len(pairs) > 0.2 * n
    for (pos, _), m in pairs:
        # The projection keeps the in-plane position (identity mapping).
        assert abs(m.pose.position.x - 0.8) < 1e-9
        assert abs(m.pose.position.y - pos[1]) < 1e-9 and abs(m.pose.position.z - pos[2]) < 1e-9
    wpairs = matched(op, op.wrenches)
    assert len(wpairs) > 0.2 * n
    # The pull blends in from zero at engagement (engage_ramp_s): only the
    # very first wrench of the stream may be zero.
    zero = [(i, w.header.stamp) for i, (_, w) in enumerate(wpairs) if w.wrench.force.x == 0.0]
    assert zero in ([], [(0, wpairs[0][1].header.stamp)]), f"{len(zero)} zero wrenches of {len(wpairs)}: {zero[:5]}"
    for (pos, _), w in wpairs[len(zero):]:
        f = np.array([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
        assert np.linalg.norm(f) <= 10.0 + 1e-9
        assert f[0] > 0, "pulls toward the wall plane"
        assert abs(f[1]) < 1e-6 and abs(f[2]) < 1e-6, "no pull along the plane"
    with op.lock:
        seen = [m for _, m in op.statuses]
    assert any(m.state == GuidanceStatus.GUIDING and m.dof == 3 and m.task_name == "painting" for m in seen), seen[-3:]


def test_moving_the_wall_moves_the_targets(op):
    m = PoseStamped()
    m.header.frame_id = "wall"
    m.pose.position.x = 1.1
    m.pose.orientation.w = 1.0
    op.fixed_pub.publish(m)
    time.sleep(0.3)
    op.clear()
    op.stream(1.0, wobbly)
    time.sleep(0.1)
    with op.lock:
        xs = [t.pose.position.x for _, t in op.targets[-200:]]
    assert xs and all(abs(x - 0.9) < 1e-9 for x in xs), xs[:5]
    # Put it back.
    m.pose.position.x = 1.0
    op.fixed_pub.publish(m)
    time.sleep(0.3)


def test_stopping_the_master_makes_status_stale_and_wrench_zero(op):
    op.stream(0.5, wobbly)
    op.clear()
    s = op.wait_status(GuidanceStatus.STALE_INPUT, timeout=2.0)
    assert s is not None and s.state == GuidanceStatus.STALE_INPUT, s
    time.sleep(0.4)  # > watchdog ramp (0.2 s)
    with op.lock:
        last = [w for _, w in op.wrenches[-20:]]
    assert last, "wrench still published while stale"
    for w in last:
        assert w.wrench.force.x == 0.0 and w.wrench.force.y == 0.0 and w.wrench.force.z == 0.0


def test_guidance_can_be_disabled_and_enabled(ros, op):
    cl = client(ros, SetBool, "/pmf_node/enable_guidance")
    assert cl.wait_for_service(timeout_sec=10)
    assert call(ros, cl, SetBool.Request(data=False)).success
    op.clear()
    op.stream(0.5, wobbly)
    s = op.wait_status(GuidanceStatus.DISABLED)
    assert s.state == GuidanceStatus.DISABLED
    with op.lock:
        ws = [w for _, w in op.wrenches[-50:]]
    assert ws and all(w.wrench.force.x == 0.0 for w in ws)
    assert call(ros, cl, SetBool.Request(data=True)).success
    states = op.states_while_streaming(0.5, wobbly)
    with op.lock:
        forces = [w.wrench.force.x for _, w in op.wrenches]
    assert GuidanceStatus.GUIDING in states, states
    assert any(f > 0 for f in forces)


def test_markers_show_the_painting_plane(ros, op):
    from visualization_msgs.msg import Marker, MarkerArray
    got = []
    sub = op.node.create_subscription(MarkerArray, "subspace_markers", lambda m: got.append(m), 10)
    op.stream(1.2, wobbly)
    t0 = time.monotonic()
    while not got and time.monotonic() - t0 < 3:
        time.sleep(0.05)
    op.destroy(sub)
    assert got, "no MarkerArray received"
    ms = got[-1].markers
    plane = [m for m in ms if m.ns == "locus" and m.type == Marker.CUBE]
    assert plane, [(m.ns, m.type) for m in ms]
    R, t = pose_to_rt(plane[0].pose)
    assert abs(t[0] - 0.8) < 1e-9 and abs(abs(R[0, 2]) - 1.0) < 1e-9, "plane x = 0.8, normal along x"
    assert any(m.ns == "fixed" for m in ms) and any(m.ns == "target" for m in ms)


def test_enabling_blends_the_wrench_in_without_a_kick(ros, op):
    """Guidance enabled while the master holds 4 cm off the wall: the
    published force rises from zero to the spring's 8 N over
    engage_ramp_s (0.3 s), monotonically, never by more than 2 N between
    two received messages (best effort into Python drops many; the ramp's
    own rate, 40 N/s at most, is checked tick by tick in
    tests/guidance.rs), where before it jumped by the whole 8 N."""
    def master_timeout(seconds):
        [r] = set_parameters(ros, parameter("master_timeout_s", float(seconds)))
        assert r.successful, r.reason

    # A Python publisher on a loaded machine stalls past the 0.1 s
    # master_timeout_s (the node's default) now and then (113 ms seen): the
    # master goes stale, the wrench ramps out and engages again, and the
    # last wrench is mid-ramp. This test is about the engage ramp, so the
    # watchdog (tested above) waits 1 s here.
    master_timeout(1.0)
    try:
        blends_in(ros, op)
    finally:
        master_timeout(0.1)


def blends_in(ros, op):
    import threading
    cl = client(ros, SetBool, "/pmf_node/enable_guidance")
    assert call(ros, cl, SetBool.Request(data=False)).success
    held = ((0.76, 0.3, 0.4), (0.0, 0.7071067811865476, 0.0, 0.7071067811865476))
    op.stream(0.3, lambda t: held)
    op.clear()
    streamer = threading.Thread(target=op.stream, args=(2.0, lambda t: held))
    streamer_start = time.monotonic()
    streamer.start()
    time.sleep(0.6)
    assert call(ros, cl, SetBool.Request(data=True)).success
    enabled = time.monotonic()
    streamer.join()
    # Held on until the ramp is surely over: the call can be answered late
    # (a request resent by `call`).
    more = enabled + 0.3 + 0.4 - time.monotonic()
    if more > 0.0:
        print(f"enabled {enabled - streamer_start:.2f} s into the stream: {more:.2f} s more")
        op.stream(more, lambda t: held)
    # Received while the master streamed (after it stops, the master goes
    # stale and the wrench ramps down).
    end = time.monotonic()
    with op.lock:
        forces = [(t, m.wrench.force.x) for t, m in op.wrenches if t <= end]
        stale = [t - enabled for t, m in op.statuses if m.state == GuidanceStatus.STALE_INPUT and t <= end]
    assert not stale, f"the master went stale {stale[:3]} s after enabling: the stream stalled over 1 s"
    assert forces[0][1] == 0.0, "disabled at first"
    assert abs(forces[-1][1] - 8.0) < 1e-6, forces[-1]
    steps = [f1 - f0 for (_, f0), (_, f1) in zip(forces, forces[1:])]
    assert min(steps) > -1e-9, "monotone rise"
    assert max(steps) < 2.0, max(steps)
    start = next(t for t, f in forces if f > 0.0)
    full = next(t for t, f in forces if f > 0.99 * 8.0)
    print(f"force rose from 0 to 99 % of 8 N in {full - start:.3f} s, largest step {max(steps):.2f} N "
          f"over {len(forces)} wrenches")
    assert full - start > 0.2


def test_clutch_holds_the_target_and_reengages_without_a_jump(ros, op):
    """std_msgs/Bool on operator_present: false releases the clutch (zero
    wrench, the target held while the master moves 20 cm, status
    CLUTCH_RELEASED); true re-engages: the target continues from the held
    one (no jump), then follows the master's motion again; the service
    ~/operator_present does the same."""
    from std_msgs.msg import Bool
    pub = op.node.create_publisher(Bool, "operator_present", 10)
    cl = client(ros, SetBool, "/pmf_node/operator_present")
    try:
        # A volatile sample published before the node's reader is matched
        # reaches nobody: wait for the match, not a fixed time.
        t0 = time.monotonic()
        while pub.get_subscription_count() == 0 and time.monotonic() - t0 < 10:
            time.sleep(0.05)
        assert pub.get_subscription_count() > 0, "the node's operator_present reader never matched"
        time.sleep(0.2)
        here = ((0.78, 0.2, 0.4), (0.0, 0.7071067811865476, 0.0, 0.7071067811865476))
        away = ((0.7, 0.4, 0.3), (0.0, 0.7071067811865476, 0.0, 0.7071067811865476))
        op.stream(0.5, lambda t: here)
        with op.lock:
            held = op.targets[-1][1].pose.position
        pub.publish(Bool(data=False))
        time.sleep(0.2)
        op.clear()
        op.stream(0.5, lambda t: away)
        with op.lock:
            targets = [m.pose.position for _, m in op.targets]
            forces = [np.linalg.norm([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z]) for _, w in op.wrenches]
            states = [m.state for _, m in op.statuses]
        assert targets and all(abs(p.x - held.x) + abs(p.y - held.y) + abs(p.z - held.z) < 1e-9 for p in targets)
        assert forces and max(forces) == 0.0
        assert GuidanceStatus.CLUTCH_RELEASED in states
        # Engaged again (by the service), the master still away.
        r = call(ros, cl, SetBool.Request(data=True))
        assert r.success and "engaged" in r.message, r.message
        time.sleep(0.05)
        op.clear()
        op.stream(0.3, lambda t: away)
        with op.lock:
            first = op.targets[0][1].pose.position
        assert abs(first.y - held.y) < 1e-9 and abs(first.z - held.z) < 1e-9, (first, held)
        # And following again: 5 cm along the wall moves the target 5 cm.
        on = ((0.7, 0.45, 0.3), away[1])
        op.clear()
        op.stream(0.3, lambda t: on)
        with op.lock:
            last = op.targets[-1][1].pose.position
        assert abs(np.hypot(last.y - held.y, last.z - held.z) - 0.05) < 1e-6, (last, held)
    finally:
        pub.publish(Bool(data=True))
        op.destroy(pub)
