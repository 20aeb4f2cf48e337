"""End-to-end guidance benchmark (reports, never asserts): loop rate and
jitter of pmf_node at 1 kHz and 5 kHz, and the latency master pose →
target pose seen by an rclpy client, side by side with a pure-Python rclpy
echo node as the baseline, in the same run. Run through
launch_scripts/bench.sh (private network namespace)."""
import json
import math
import os
import subprocess
import sys
import threading
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from pmf_msgs.msg import GuidanceStatus
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pmf_helpers import ROOT, NodeProcess  # noqa: E402

SECONDS = float(os.environ.get("PMF_BENCH_SECONDS", "5"))

ECHO = r'''
import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from geometry_msgs.msg import PoseStamped
rclpy.init()
n = Node("python_echo")
pub = n.create_publisher(PoseStamped, "target_pose", qos_profile_sensor_data)
n.create_subscription(PoseStamped, "master_pose", lambda m: pub.publish(m), qos_profile_sensor_data)
try:
    rclpy.spin(n)
except BaseException:
    pass
'''


class Client:
    def __init__(self):
        self.node = Node("bench_client")
        self.pub = self.node.create_publisher(PoseStamped, "master_pose", qos_profile_sensor_data)
        self.lat, self.arrivals, self.status, self.seen = [], [], None, set()
        self.lock = threading.Lock()
        self.node.create_subscription(PoseStamped, "target_pose", self._target, qos_profile_sensor_data)
        self.node.create_subscription(GuidanceStatus, "guidance_status", self._status, 10)
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.node)
        self.run = True
        self.t = threading.Thread(target=self._spin, daemon=True)
        self.t.start()

    def _spin(self):
        while self.run:
            self.ex.spin_once(timeout_sec=0.01)

    def _target(self, m):
        now = time.time()
        key = (m.header.stamp.sec, m.header.stamp.nanosec)
        with self.lock:
            self.arrivals.append(now)
            # Latency of the first target computed from each master sample.
            if key != (0, 0) and key not in self.seen:
                self.seen.add(key)
                self.lat.append(now - (key[0] + 1e-9 * key[1]))

    def _status(self, m):
        self.status = m

    def reset(self):
        with self.lock:
            self.lat.clear()
            self.arrivals.clear()
            self.seen.clear()

    def stream(self, seconds, rate=1000.0):
        t0 = time.monotonic()
        nxt = t0
        n = 0
        while time.monotonic() - t0 < seconds:
            m = PoseStamped()
            m.header.frame_id = "master"
            now = time.time()
            m.header.stamp.sec = int(now)
            m.header.stamp.nanosec = int((now - int(now)) * 1e9)
            tt = time.monotonic() - t0
            m.pose.position.x = 0.6 + 0.05 * math.sin(7 * tt)
            m.pose.position.y = 0.2 * math.cos(2 * tt)
            m.pose.position.z = 0.3
            m.pose.orientation.y = math.sin(math.pi / 4)
            m.pose.orientation.w = math.cos(math.pi / 4)
            self.pub.publish(m)
            n += 1
            nxt += 1.0 / rate
            d = nxt - time.monotonic()
            if d > 0:
                time.sleep(d)
        return n

    def close(self):
        self.run = False
        self.t.join()
        self.node.destroy_node()


def pct(v, q):
    return float(np.percentile(np.array(v), q)) if len(v) else float("nan")


def wait_matched(c, timeout=20.0):
    t0 = time.monotonic()
    while c.node.count_subscribers("/master_pose") == 0 or c.node.count_publishers("/target_pose") == 0:
        if time.monotonic() - t0 > timeout:
            raise RuntimeError("streams not matched")
        time.sleep(0.05)
    time.sleep(0.5)


def measure(c, label):
    c.stream(0.5)
    c.reset()
    sent = c.stream(SECONDS)
    time.sleep(0.2)
    with c.lock:
        lat = list(c.lat)
        arr = np.diff(np.array(c.arrivals)) if len(c.arrivals) > 1 else np.array([])
    st = c.status
    row = {
        "setup": label,
        "master_sent": sent,
        "targets_received": len(arr) + 1,
        "samples_answered": len(lat),
        "latency_p50_us": pct(lat, 50) * 1e6,
        "latency_p99_us": pct(lat, 99) * 1e6,
        "target_interarrival_p50_us": pct(arr, 50) * 1e6,
        "target_interarrival_p99_us": pct(arr, 99) * 1e6,
    }
    if st is not None and label.startswith("pmf_node"):
        row.update({
            "loop_period_p50_us": st.period_p50 * 1e6,
            "loop_period_p99_us": st.period_p99 * 1e6,
            "loop_period_max_us": st.period_max * 1e6,
            "loop_overruns": st.overruns,
            "loop_ticks": st.ticks,
        })
    return row


def rust_probe(probe, label, rate=1000):
    """One row from the Rust probe: master poses at `rate` Hz for SECONDS."""
    out = subprocess.run([probe, "probe", str(SECONDS), str(rate)], cwd=ROOT, capture_output=True,
                         text=True, timeout=SECONDS + 60)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    return {"setup": label, "master_sent": r["sent"], "samples_answered": r["answered"],
            "latency_p50_us": r["p50_us"], "latency_p99_us": r["p99_us"]}


def main():
    rclpy.init()
    rows = []
    for rate, on_input in ((1000.0, True), (1000.0, False), (5000.0, True), (5000.0, False)):
        node = NodeProcess({"loop_rate_hz": rate, "publish_on_input": on_input})
        time.sleep(0.5)
        c = Client()
        try:
            wait_matched(c)
            mode = "event-driven" if on_input else "tick-driven"
            rows.append(measure(c, f"pmf_node loop {int(rate)} Hz, {mode}"))
        finally:
            c.close()
            node.stop()
    echo = subprocess.Popen([sys.executable, "-c", ECHO], cwd=ROOT)
    time.sleep(1.0)
    c = Client()
    try:
        wait_matched(c)
        rows.append(measure(c, "baseline: Python rclpy echo"))
    finally:
        c.close()
        echo.terminate()
        echo.wait(timeout=10)
    # The Rust (ros2-client) client: examples/latency_probe, against
    # pmf_node event- and tick-driven and against its own Rust echo.
    probe = os.path.join(ROOT, "target", "release", "examples", "latency_probe")
    for on_input in (True, False):
        node = NodeProcess({"publish_on_input": on_input})
        time.sleep(0.5)
        try:
            mode = "event-driven" if on_input else "tick-driven"
            rows.append(rust_probe(probe, f"Rust client -> pmf_node loop 1000 Hz, {mode}"))
        finally:
            node.stop()
    node = NodeProcess({"loop_rate_hz": 5000.0})
    time.sleep(0.5)
    try:
        rows.append(rust_probe(probe, "Rust client, 5 kHz master -> pmf_node loop 5000 Hz, event-driven", 5000))
    finally:
        node.stop()
    echo = subprocess.Popen([probe, "echo"], cwd=ROOT)
    time.sleep(1.0)
    try:
        rows.append(rust_probe(probe, "Rust client -> baseline: Rust ros2-client echo"))
    finally:
        echo.terminate()
        echo.wait(timeout=10)
    rclpy.shutdown()
    out = os.path.join(ROOT, "test", "out", "bench_guidance.json")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    json.dump(rows, open(out, "w"), indent=2)
    keys = ["setup", "master_sent", "samples_answered", "targets_received", "latency_p50_us", "latency_p99_us",
            "loop_period_p50_us", "loop_period_p99_us", "loop_period_max_us", "loop_overruns", "loop_ticks"]
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(
            (f"{r[k]:.0f}" if isinstance(r.get(k), float) else str(r.get(k, "—"))) for k in keys) + " |")
    print(f"(written to {out})")


if __name__ == "__main__":
    main()
