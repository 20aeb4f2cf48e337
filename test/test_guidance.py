"""Guidance through ROS: master poses at 1 kHz in, target poses and wrenches
out, checked geometrically; fixed object moves; stale input; enable/disable."""
import math
import threading
import time

import numpy as np
import pytest
from conftest import call, client
from geometry_msgs.msg import PoseStamped, WrenchStamped
from pmf_helpers import load_yaml, pose_to_rt, residuals
from pmf_msgs.msg import GuidanceStatus
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from std_srvs.srv import SetBool

PAINT = load_yaml("painting.yaml")
NOZZLE_DOWN_X = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))  # tool z along world +x


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def axis_quat(axis, angle):
    s = math.sin(angle / 2)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))


class Operator:
    """An rclpy 'operator': publishes master poses, records what comes back."""

    def __init__(self):
        self.node = Node("pmf_test_operator")
        self.pub = self.node.create_publisher(PoseStamped, "master_pose", qos_profile_sensor_data)
        self.fixed_pub = self.node.create_publisher(PoseStamped, "fixed_object_poses",
                                                    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.lock = threading.Lock()
        self.sent = {}
        self.targets, self.wrenches, self.statuses = [], [], []
        self.node.create_subscription(PoseStamped, "target_pose", lambda m: self._rec(self.targets, m),
                                      qos_profile_sensor_data)
        self.node.create_subscription(WrenchStamped, "guidance_wrench", lambda m: self._rec(self.wrenches, m),
                                      qos_profile_sensor_data)
        self.node.create_subscription(GuidanceStatus, "guidance_status", lambda m: self._rec(self.statuses, m), 10)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self.running:
            self.executor.spin_once(timeout_sec=0.01)

    def _rec(self, lst, m):
        with self.lock:
            lst.append((time.monotonic(), m))

    def clear(self):
        with self.lock:
            self.targets.clear()
            self.wrenches.clear()
            self.statuses.clear()

    def stream(self, seconds, pose_fn, rate=1000.0):
        """Publishes pose_fn(t) at `rate` for `seconds`; returns the count."""
        period = 1.0 / rate
        t0 = time.monotonic()
        n = 0
        nxt = t0
        while True:
            now = time.monotonic()
            if now - t0 >= seconds:
                break
            pos, quat = pose_fn(now - t0)
            m = PoseStamped()
            m.header.frame_id = "master"
            stamp = self.node.get_clock().now().to_msg()
            m.header.stamp = stamp
            m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
            (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w) = quat
            with self.lock:
                self.sent[(stamp.sec, stamp.nanosec)] = (np.array(pos), quat)
            self.pub.publish(m)
            n += 1
            nxt += period
            delay = nxt - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        return n

    def last_status(self, timeout=5.0):
        """The latest status, waiting for the first one if none came yet."""
        t0 = time.monotonic()
        while True:
            with self.lock:
                if self.statuses:
                    return self.statuses[-1][1]
            if time.monotonic() - t0 > timeout:
                return None
            time.sleep(0.01)

    def wait_status(self, state, timeout=3.0):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            s = self.last_status()
            if s is not None and s.state == state:
                return s
            time.sleep(0.01)
        return self.last_status()

    def close(self):
        self.running = False
        self.thread.join()
        self.node.destroy_node()


@pytest.fixture(scope="module")
def op(ros, pmf_node):
    o = Operator()
    # Wait until the node's streams are matched.
    t0 = time.monotonic()
    while o.node.count_subscribers("master_pose") == 0 or o.node.count_publishers("target_pose") == 0:
        assert time.monotonic() - t0 < 20, pmf_node.output()
        time.sleep(0.05)
    assert o.last_status(timeout=20) is not None, "no guidance status received"
    yield o
    o.close()


def wobbly(t):
    """A wobbly curve off the wall: the nozzle 0.15–0.25 m short of x = 0.8,
    tilted, tracing a loop."""
    pos = (0.6 + 0.05 * math.sin(7 * t), 0.2 * math.cos(2 * t), 0.3 + 0.2 * math.sin(2 * t))
    tilt = axis_quat((0.0, 0.6, 0.8), 0.3 * math.sin(3 * t))
    return pos, quat_mul(tilt, NOZZLE_DOWN_X)


def matched(op, msgs):
    """(master sample, output) for the first output computed from each
    master sample (later ones with the same stamp are held / stale ticks)."""
    out, seen = [], set()
    with op.lock:
        for _, m in msgs:
            key = (m.header.stamp.sec, m.header.stamp.nanosec)
            if key in op.sent and key not in seen:
                seen.add(key)
                out.append((op.sent[key], m))
    return out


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
    zero = [(i, w.header.stamp) for i, (_, w) in enumerate(wpairs) if w.wrench.force.x == 0.0]
    assert not zero, f"{len(zero)} zero wrenches of {len(wpairs)}: {zero[:5]}"
    for (pos, _), w in wpairs:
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
    op.clear()
    op.stream(0.5, wobbly)
    with op.lock:
        states = [m.state for _, m in op.statuses]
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
    op.node.destroy_subscription(sub)
    assert got, "no MarkerArray received"
    ms = got[-1].markers
    plane = [m for m in ms if m.ns == "locus" and m.type == Marker.CUBE]
    assert plane, [(m.ns, m.type) for m in ms]
    R, t = pose_to_rt(plane[0].pose)
    assert abs(t[0] - 0.8) < 1e-9 and abs(abs(R[0, 2]) - 1.0) < 1e-9, "plane x = 0.8, normal along x"
    assert any(m.ns == "fixed" for m in ms) and any(m.ns == "target" for m in ms)
