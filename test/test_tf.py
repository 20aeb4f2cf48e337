"""TF in and out through ROS: a fixed object mapped to a TF frame
(`fixed_object_frames`) is placed from a chain of /tf_static and /tf
transforms, the task re-solved and the targets checked against the wall
where TF puts it; frames that are unknown or do not connect are reported in
the status, /diagnostics and the log; bad transforms are dropped and
counted; set_task places mapped objects from TF; the target is broadcast as
frame `pmf_target` at a decimated rate. tf2_msgs comes from the test-only
build of test/interfaces (launch_scripts/setup.sh)."""
import copy
import math
import threading
import time

import numpy as np
import pytest
import rclpy
from conftest import call, client, parameter, running_node, set_parameters
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TransformStamped
from pmf_helpers import UNLIMITED, load_yaml, pose_to_rt, quat_to_matrix, residuals, task_msg, transform_to_rt
from pmf_msgs.srv import SetTask
from pmf_operator import axis_quat, quat_mul, wobbly
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

PAINT = load_yaml("painting.yaml")
DECIMATION = 5
# world -> base (static), base -> wall_link (dynamic): rotations about
# different axes, so composing in the wrong order puts the wall elsewhere.
BASE = ((0.3, -0.2, 0.1), axis_quat((0.0, 0.0, 1.0), 0.4))
WALL = ((0.9, 0.15, -0.05), axis_quat((0.0, 1.0, 0.0), -0.25))
STATIC_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def transform(parent, child, pose, stamp):
    m = TransformStamped()
    m.header.frame_id, m.child_frame_id, m.header.stamp = parent, child, stamp
    (m.transform.translation.x, m.transform.translation.y, m.transform.translation.z) = pose[0]
    (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z, m.transform.rotation.w) = pose[1]
    return TFMessage(transforms=[m])


def compose(a, b):
    """Pose a·b of (position, quaternion xyzw) pairs."""
    return tuple(quat_to_matrix(a[1]) @ np.array(b[0]) + np.array(a[0])), quat_mul(a[1], b[1])


def painting_with_wall_at(pose):
    t = copy.deepcopy(PAINT)
    t["fixed"][0]["pose"] = {"position": [float(x) for x in pose[0]], "orientation": [float(x) for x in pose[1]]}
    return t


WALL_IN_WORLD = compose(BASE, WALL)
PLACED = painting_with_wall_at(WALL_IN_WORLD)


@pytest.fixture(scope="module")
def static_base(ros):
    """world -> base on /tf_static, published once before the node starts:
    the node, a late subscriber, must still receive it (transient local)."""
    pub = ros.create_publisher(TFMessage, "/tf_static", STATIC_QOS)
    pub.publish(transform("world", "base", BASE, ros.get_clock().now().to_msg()))
    yield pub
    ros.destroy_publisher(pub)


@pytest.fixture(scope="module")
def pmf_node(static_base):
    params = dict(UNLIMITED, fixed_object_frames=["wall=wall_link"], target_frame_decimation=DECIMATION)
    yield from running_node(params)


@pytest.fixture(scope="module")
def tf(ros, pmf_node, op):
    pub = ros.create_publisher(TFMessage, "/tf", TF_QOS)
    t0 = time.monotonic()
    while pub.get_subscription_count() == 0:
        assert time.monotonic() - t0 < 10, "the node does not subscribe to /tf"
        time.sleep(0.05)
    node_answers(op)
    yield pub
    ros.destroy_publisher(pub)


def node_answers(op, timeout=10.0):
    """Streams master poses until the node answers with a target. That this
    side sees the node's reader does not say the node has discovered this
    side's writers yet: in one CI run it took RustDDS over a second at the
    module's start, and every test of the module, each building on the
    last, failed from the first one's "no target"."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if targets_of(op, 0.2):
            return
    raise AssertionError(f"the node answers no master pose in {timeout} s")


def wait_for(op, pred, timeout=5.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        s = op.last_status()
        if s is not None and pred(s):
            return s
        time.sleep(0.02)
    return op.last_status()


def targets_of(op, seconds=1.0):
    op.clear()
    op.stream(seconds, wobbly)
    time.sleep(0.1)
    with op.lock:
        return [m for _, m in op.targets]


def assert_targets_on(op, task, seconds=0.5):
    """Streams the master for `seconds`: the last targets satisfy `task`."""
    targets = targets_of(op, seconds)[-50:]
    assert targets, "no target"
    for m in targets:
        R, t = pose_to_rt(m.pose)
        assert max(residuals(task, R, t)) < 1e-9


def test_an_unknown_frame_is_reported_then_a_chain_places_the_wall(ros, op, tf, pmf_node):
    s = wait_for(op, lambda s: s.tf_problems)
    assert len(s.tf_problems) == 1 and "'wall'" in s.tf_problems[0] and "'wall_link'" in s.tf_problems[0], s.tf_problems
    assert "has not been received" in s.tf_problems[0], s.tf_problems
    assert "has not been received" in pmf_node.output()
    # Before TF, the wall is where the task file puts it.
    assert_targets_on(op, PAINT)
    tf.publish(transform("base", "wall_link", WALL, ros.get_clock().now().to_msg()))
    s = wait_for(op, lambda s: not s.tf_problems)
    assert list(s.tf_problems) == [], s.tf_problems
    time.sleep(0.2)
    targets = targets_of(op)
    assert len(targets) > 100
    for m in targets[-200:]:
        R, t = pose_to_rt(m.pose)
        assert max(residuals(PLACED, R, t)) < 1e-9, "the target is not on the wall TF placed"
        assert max(residuals(PAINT, R, t)) > 1e-3, "the wall did not move"
    assert "TF placed fixed object(s) 'wall': task re-solved" in pmf_node.output()


def test_the_target_is_broadcast_as_a_decimated_frame(ros, op, tf):
    frames = []
    sub = ros.create_subscription(
        TFMessage, "/tf", lambda m: frames.extend(t for t in m.transforms if t.child_frame_id == "pmf_target"), TF_QOS)
    try:
        op.clear()
        with op.lock:
            earlier = set(op.sent)
        streamer = threading.Thread(target=op.stream, args=(1.5, wobbly))
        streamer.start()
        while streamer.is_alive():
            rclpy_spin(ros)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.5:
            rclpy_spin(ros)
    finally:
        ros.destroy_subscription(sub)
    assert len(frames) > 50, f"{len(frames)} pmf_target frames"
    with op.lock:
        sent = sorted(k for k in op.sent if k not in earlier)
        targets = {(m.header.stamp.sec, m.header.stamp.nanosec): m for _, m in op.targets}
    index = {k: i for i, k in enumerate(sent)}
    stamps = [(f.header.stamp.sec, f.header.stamp.nanosec) for f in frames]
    assert all(f.header.frame_id == "world" for f in frames)
    # While samples stream, each frame carries one's stamp, every
    # DECIMATION-th target (a target held through a gap in the samples, and
    # the held target after them, carry the last stamp plus the delay).
    during = [s for s in stamps if sent[0] <= s <= sent[-1]]
    positions = [index[s] for s in during if s in index]
    assert len(during) > 50 and len(positions) > 0.5 * len(during), "frames are not stamped with the master samples"
    ns = [a * 1_000_000_000 + b for a, b in sent]
    for s in during:
        if s not in index:
            # Held through a gap in the samples: the last sample's stamp
            # plus the time held, which ends when the next sample arrives
            # (after its stamp, by up to the master timeout, 0.1 s); past
            # the timeout the node is stale and still holds (a pause in
            # this Python stream under load: 100.01 ms in one CI run).
            t = s[0] * 1_000_000_000 + s[1]
            before = max(x for x in ns if x < t)
            after = min(x for x in ns if x > before)
            assert t - before < (after - before) + 100_000_000, (s, t - before, after - before)
    # Without motion limits a target held on ticks while samples pause
    # (over 5 ms: the Python stream stalls under load) is that sample's
    # projection and keeps its stamp, so a frame can repeat the previous
    # one's (gap 0: 149 of about 380 frames in one CI run): the decimation
    # shows in the gaps between distinct stamps.
    gaps = np.diff(positions)
    assert np.median(gaps[gaps > 0]) == DECIMATION, np.bincount(gaps)[:12]
    same = 0
    for f, s in zip(frames, stamps):
        if s in targets:
            p = targets[s].pose
            tr, q = f.transform.translation, f.transform.rotation
            assert abs(tr.x - p.position.x) + abs(tr.y - p.position.y) + abs(tr.z - p.position.z) < 1e-12
            assert abs(abs(q.x * p.orientation.x + q.y * p.orientation.y + q.z * p.orientation.z
                           + q.w * p.orientation.w) - 1.0) < 1e-12
            same += 1
        R, t = transform_to_rt(f.transform)
        assert max(residuals(PLACED, R, t)) < 1e-9
    assert same > 0.2 * len(frames), f"only {same} of {len(frames)} frames matched a received target"


def rclpy_spin(ros):
    rclpy.spin_once(ros, timeout_sec=0.01)


def test_set_task_places_mapped_objects_from_tf(ros, op, tf):
    req = SetTask.Request(task=task_msg(PAINT), selection=SetTask.Request.SELECT_NEAREST_REFERENCE)
    r = call(ros, client(ros, SetTask, "/pmf_node/set_task"), req)
    assert r.code == 0, r.message
    assert "fixed object(s) 'wall' placed from TF" in r.message, r.message
    R, t = pose_to_rt(r.solution.pose)
    assert max(residuals(PLACED, R, t)) < 1e-9
    assert max(residuals(PAINT, R, t)) > 1e-3


def test_a_chain_that_does_not_connect_is_reported_and_the_task_kept(ros, op, tf, pmf_node):
    diagnostics = []
    sub = ros.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
    try:
        # wall_link re-parented to a tree of its own.
        tf.publish(transform("odom", "wall_link", WALL, ros.get_clock().now().to_msg()))
        s = wait_for(op, lambda s: s.tf_problems)
        assert len(s.tf_problems) == 1 and "does not connect" in s.tf_problems[0], s.tf_problems
        assert "'odom'" in s.tf_problems[0] and "'world'" in s.tf_problems[0], s.tf_problems
        t0 = time.monotonic()
        while time.monotonic() - t0 < 3 and not any(
                st.name == "pmf_node: tf" and st.level == DiagnosticStatus.WARN for d in diagnostics for st in d.status):
            rclpy_spin(ros)
        tf_status = [st for d in diagnostics for st in d.status if st.name == "pmf_node: tf"]
        assert tf_status and tf_status[-1].level == DiagnosticStatus.WARN and "does not connect" in tf_status[-1].message, tf_status[-1:]
    finally:
        ros.destroy_subscription(sub)
    assert "does not connect" in pmf_node.output()
    # The wall stays where TF last put it.
    assert_targets_on(op, PLACED)
    tf.publish(transform("base", "wall_link", WALL, ros.get_clock().now().to_msg()))
    s = wait_for(op, lambda s: not s.tf_problems)
    assert list(s.tf_problems) == [], s.tf_problems


def test_bad_transforms_are_dropped_counted_and_the_node_keeps_serving(ros, op, tf, pmf_node):
    before = op.last_status().dropped_inputs
    stamp = ros.get_clock().now().to_msg()
    nan = transform("base", "wall_link", ((math.nan, 0.0, 0.0), WALL[1]), stamp)
    tf.publish(nan)
    tf.publish(transform("wall_link", "wall_link", WALL, stamp))
    tf.publish(transform("base", "wall_link", (WALL[0], (0.0, 0.0, 0.0, 2.0)), stamp))
    s = wait_for(op, lambda s: s.dropped_inputs >= before + 3)
    assert s.dropped_inputs >= before + 3, (before, s.dropped_inputs)
    assert "TF transform dropped" in pmf_node.output()
    assert_targets_on(op, PLACED)
    assert pmf_node.alive()


def set_frames(ros, entries):
    return set_parameters(ros, parameter("fixed_object_frames", list(entries)))[0]


def test_the_mapping_changes_at_run_time_and_a_bad_one_is_refused(ros, op, tf):
    r = set_frames(ros, ["wall"])
    assert not r.successful and "fixed_object_frames" in r.reason and "object=frame" in r.reason, r.reason
    r = set_frames(ros, ["wall=camera_wall"])
    assert r.successful, r.reason
    s = wait_for(op, lambda s: s.tf_problems)
    assert len(s.tf_problems) == 1 and "'camera_wall'" in s.tf_problems[0], s.tf_problems
    tf.publish(transform("base", "camera_wall", WALL, ros.get_clock().now().to_msg()))
    s = wait_for(op, lambda s: not s.tf_problems)
    assert list(s.tf_problems) == [], s.tf_problems
    assert_targets_on(op, PLACED)
    assert set_frames(ros, ["wall=wall_link"]).successful
