"""The rclpy 'operator' shared by the guidance and reliability tests and
the demos: publishes master poses, records targets, wrenches and status;
and the sequence follower (a simulated operator for task sequences)."""
import math
import queue
import threading
import time

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from pmf_msgs.msg import GuidanceStatus
from pmf_msgs.srv import Instance
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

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

    def __init__(self, streams=True):
        """`streams`: also record the target and the wrench (best effort);
        a test that records the targets itself leaves the Python process
        less to take in at 1 kHz."""
        self.node = Node("pmf_test_operator")
        self.pub = self.node.create_publisher(PoseStamped, "master_pose", qos_profile_sensor_data)
        self.fixed_pub = self.node.create_publisher(PoseStamped, "fixed_object_poses",
                                                    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.lock = threading.Lock()
        self.sent = {}
        self.targets, self.wrenches, self.statuses = [], [], []
        if streams:
            self.node.create_subscription(PoseStamped, "target_pose", lambda m: self._rec(self.targets, m),
                                          qos_profile_sensor_data)
            self.node.create_subscription(WrenchStamped, "guidance_wrench", lambda m: self._rec(self.wrenches, m),
                                          qos_profile_sensor_data)
        self.node.create_subscription(GuidanceStatus, "guidance_status", lambda m: self._rec(self.statuses, m), 10)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._doomed = queue.Queue()
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self.running:
            self.executor.spin_once(timeout_sec=0.01)
            while not self._doomed.empty():
                entity, done = self._doomed.get()
                self.node.destroy_publisher(entity) or self.node.destroy_subscription(entity)
                done.set()

    def destroy(self, entity):
        """Destroys one of the node's publishers or subscriptions between two
        spins. Destroyed from another thread, an entity can go while the
        executor builds its wait set, and the executor's thread dies with
        InvalidHandle (then nothing more is recorded)."""
        done = threading.Event()
        self._doomed.put((entity, done))
        assert done.wait(5.0), "the operator's spin thread did not destroy the entity"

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

    def wait_ready(self, describe=lambda: "", timeout=20.0):
        """Waits until the node's streams are matched and a status came."""
        t0 = time.monotonic()
        while self.node.count_subscribers("/master_pose") == 0 or self.node.count_publishers("/target_pose") == 0:
            assert time.monotonic() - t0 < timeout, describe()
            time.sleep(0.05)
        assert self.last_status(timeout=timeout) is not None, "no guidance status received"

    def streamed(self, seconds, pose_fn):
        """Clears, streams `pose_fn` for `seconds`, waits 0.1 s for what is
        in flight; returns the targets, wrenches and the statuses received
        while the master streamed (one received later may already say the
        master went stale: master_timeout_s is 0.1 s)."""
        self.clear()
        self.stream(seconds, pose_fn)
        end = time.monotonic()
        time.sleep(0.1)
        with self.lock:
            return list(self.targets), list(self.wrenches), [m for t, m in self.statuses if t <= end]

    def states_while_streaming(self, seconds, pose_fn):
        """Clears, streams `pose_fn` for `seconds`, returns the states seen."""
        self.clear()
        self.stream(seconds, pose_fn)
        with self.lock:
            return [m.state for _, m in self.statuses]

    def close(self):
        self.running = False
        self.thread.join()
        self.node.destroy_node()


def publish_wall(op, x):
    """Publishes the painting wall's pose on `op`: at x, unturned."""
    m = PoseStamped()
    m.header.frame_id = "wall"
    m.pose.position.x = x
    m.pose.orientation.w = 1.0
    op.fixed_pub.publish(m)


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


def quat_slerp(a, b, s):
    a, b = np.array(a), np.array(b)
    if np.dot(a, b) < 0:
        b = -b
    q = (1 - s) * a + s * b
    return q / np.linalg.norm(q)


class Follower:
    """A simulated operator for task sequences: while a goal runs, it asks
    the node's `instance` service where the active step's pose is (again
    every 0.2 s: a fixed object may move), moves the master there over
    `move_time` and holds it (500 Hz), with an optional tremor. The step it
    is on comes from the action's `feedback` list; `until_step` stops it
    once that step begins, `on_step(k)` is called as step k begins."""

    def __init__(self, instance_client, op, feedback, move_time=0.3, until_step=None, on_step=None, tremor=0.0):
        self.op, self.feedback, self.tremor = op, feedback, tremor
        self.move_time, self.until_step, self.on_step = move_time, until_step, on_step
        self.stop = threading.Event()
        self.pos, self.quat = np.array([0.9, -0.1, 0.8]), np.array([0.0, 0.0, 0.0, 1.0])
        self.inst = instance_client
        self.thread = threading.Thread(target=self.run, daemon=True)

    def current_step(self):
        """The step the feedback says is running (-1 before any)."""
        return self.feedback[-1].step if self.feedback else -1

    def goal_pose(self):
        fut = self.inst.call_async(Instance.Request())
        t0 = time.monotonic()
        while not fut.done() and time.monotonic() - t0 < 5:
            time.sleep(0.005)
        r = fut.result() if fut.done() else None
        if r is None or r.code != 0:
            return None
        p = r.tool_pose
        return (np.array([p.position.x, p.position.y, p.position.z]),
                np.array([p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]))

    def publish(self, pos, quat):
        m = PoseStamped()
        m.header.frame_id = "master"
        m.header.stamp = self.op.node.get_clock().now().to_msg()
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(x) for x in pos)
        (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w) = (float(x) for x in quat)
        self.op.pub.publish(m)

    def run(self):
        step, goal, t_move, asked = -1, None, 0.0, 0.0
        start = (self.pos, self.quat)
        while not self.stop.is_set():
            k = self.current_step()
            if self.until_step is not None and k >= self.until_step:
                break
            if k != step and k >= 0 and self.on_step:
                self.on_step(k)
            if k != step or time.monotonic() - asked > 0.2:
                # Where the active step's pose is now (a new step, a moved
                # fixed object): a new goal restarts the move from here.
                asked = time.monotonic()
                new = self.goal_pose()
                moved = new is not None and (goal is None or np.linalg.norm(new[0] - goal[0]) > 1e-9
                                             or np.linalg.norm(new[1] - goal[1]) > 1e-9)
                if moved:
                    goal, start, t_move = new, (self.pos, self.quat), time.monotonic()
                step = k
            s = 1.0 if goal is None else min(1.0, (time.monotonic() - t_move) / self.move_time)
            if goal is not None:
                self.pos = (1 - s) * start[0] + s * goal[0]
                self.quat = quat_slerp(start[1], goal[1], s)
            # A hand is never still: a tremor of `tremor` metres.
            shake = self.tremor * np.array([math.sin(31 * time.monotonic()), math.sin(23 * time.monotonic()), 0.0])
            self.publish(self.pos + shake, self.quat)
            time.sleep(0.002)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()


def master_msg(pos, quat, ns, cls=PoseStamped):
    """A master pose (`cls`: rclpy's PoseStamped, or another binding's type
    of the same fields) at `pos`, `quat` (x y z w), stamped `ns`."""
    m = cls()
    m.header.frame_id = "master"
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
    (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w) = quat
    return m


def stream_wobbly(put, seconds, rate=1000.0, cls=PoseStamped):
    """Puts the wobbly curve's master poses at `rate` for `seconds`: stamp
    (sec, nanosec) → (send time, master position)."""
    sent, t0 = {}, time.monotonic()
    nxt = t0
    while time.monotonic() - t0 < seconds:
        pos, quat = wobbly(time.monotonic() - t0)
        ns = time.time_ns()
        sent[divmod(ns, 1_000_000_000)] = (time.monotonic(), np.array(pos))
        put(master_msg(pos, quat, ns, cls))
        nxt += 1.0 / rate
        time.sleep(max(0.0, nxt - time.monotonic()))
    return sent
