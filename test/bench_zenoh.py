"""Both transports in one run (reports, never asserts): pmf_node over DDS and
over Zenoh (a router-mode session on tcp/localhost:7447), each timed by the
Rust client (examples/latency_probe: master → target latency at 1 kHz) and
a Python client (rclpy over DDS, the raw rmw_zenoh peer of zenoh_peer.py
over Zenoh): master → target latency and the samples without a target of
their own (lost, or coalesced with the next one in the same loop wake-up) at
1 kHz, and the solve round trip. Run through launch_scripts/bench.sh (private network
namespace); the table goes to stdout and test/out/bench_zenoh.json."""
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zenoh_peer  # noqa: E402
from pmf_helpers import ROOT, UNLIMITED, NodeProcess, load_yaml, task_msg  # noqa: E402
from pmf_msgs.srv import Solve  # noqa: E402
from pmf_operator import stream_wobbly  # noqa: E402

SECONDS = float(os.environ.get("PMF_BENCH_SECONDS", "5"))
CALLS = 200
PAINT = load_yaml("painting.yaml")
PROBE = os.path.join(ROOT, "target", "release", "examples", "latency_probe")


def quantiles(xs):
    xs = sorted(xs)
    return (round(float(np.percentile(xs, 50)), 1), round(float(np.percentile(xs, 99)), 1)) if xs else (None, None)


def rust_probe(env):
    p = subprocess.run([PROBE, "probe", str(SECONDS), "1000"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120, env=dict(os.environ, **env))
    f = json.loads(p.stdout.strip().splitlines()[-1])
    return {"latency_p50_us": f["p50_us"], "latency_p99_us": f["p99_us"], "sent": f["sent"],
            "unanswered": f["sent"] - f["answered"]}


def first_latencies(sent, arrivals):
    """µs from each sample's send to its first target."""
    first = {}
    for at, key in arrivals:
        first.setdefault(key, at)
    return [1e6 * (at - sent[k][0]) for k, at in first.items() if k in sent]


def zenoh_python():
    from geometry_msgs.msg import PoseStamped
    peer = zenoh_peer.Peer()
    try:
        sub, got = peer.subscribe("/target_pose", "geometry_msgs/msg/PoseStamped", PoseStamped)
        put = peer.publisher("/master_pose", "geometry_msgs/msg/PoseStamped")
        time.sleep(1.0)
        sent = stream_wobbly(put, SECONDS)
        time.sleep(0.3)
        lat = first_latencies(sent, [(at, (m.header.stamp.sec, m.header.stamp.nanosec)) for at, m, _ in got])
        sub.undeclare()
        calls = []
        for _ in range(CALLS):
            t0 = time.monotonic()
            peer.call("/pmf_node/solve", "pmf_msgs/srv/Solve", Solve.Request(task=task_msg(PAINT)), Solve.Response)
            calls.append(1e6 * (time.monotonic() - t0))
    finally:
        peer.close()
    return stream_row(sent, lat), calls


def stream_row(sent, lat):
    p50, p99 = quantiles(lat)
    return {"latency_p50_us": p50, "latency_p99_us": p99, "sent": len(sent), "unanswered": len(sent) - len(lat)}


def dds_python():
    import rclpy
    from conftest import call
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    rclpy.init()
    n = Node("bench_transports")
    got = []
    n.create_subscription(PoseStamped, "target_pose",
                          lambda m: got.append((time.monotonic(), (m.header.stamp.sec, m.header.stamp.nanosec))), 100)
    pub = n.create_publisher(PoseStamped, "master_pose", qos_profile_sensor_data)
    t0 = time.monotonic()
    while pub.get_subscription_count() == 0 and time.monotonic() - t0 < 20:
        rclpy.spin_once(n, timeout_sec=0.05)
    spinning = [True]

    def spin():
        while spinning[0]:
            rclpy.spin_once(n, timeout_sec=0.01)
    t = threading.Thread(target=spin)
    t.start()
    sent = stream_wobbly(pub.publish, SECONDS)
    time.sleep(0.3)
    spinning[0] = False
    t.join()
    lat = first_latencies(sent, got)
    client = n.create_client(Solve, "/pmf_node/solve")
    client.wait_for_service(timeout_sec=20)
    call(n, client, Solve.Request(task=task_msg(PAINT)))
    calls = []
    for _ in range(CALLS):
        t0 = time.monotonic()
        call(n, client, Solve.Request(task=task_msg(PAINT)))
        calls.append(1e6 * (time.monotonic() - t0))
    n.destroy_node()
    rclpy.shutdown()
    return stream_row(sent, lat), calls


def main():
    rows = []
    for transport in ("DDS", "Zenoh"):
        env = {"RMW_IMPLEMENTATION": "rmw_zenoh_cpp"} if transport == "Zenoh" else {}
        router = zenoh_peer.router() if transport == "Zenoh" else None
        node = NodeProcess(UNLIMITED, env=env)
        time.sleep(1.5)
        try:
            rust = rust_probe(env)
            py, calls = zenoh_python() if transport == "Zenoh" else dds_python()
        finally:
            node.stop()
            if router:
                router.close()
        c50, c99 = quantiles(calls)
        client = "raw rmw_zenoh peer (Python)" if transport == "Zenoh" else "rclpy (Fast DDS)"
        rows.append(dict(transport=transport, client="Rust ros2-client", **rust))
        rows.append(dict(transport=transport, client=client, **py, solve_p50_us=c50, solve_p99_us=c99))
    out = os.path.join(ROOT, "test", "out", "bench_zenoh.json")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    json.dump(rows, open(out, "w"), indent=2)
    keys = ["transport", "client", "sent", "unanswered", "latency_p50_us", "latency_p99_us", "solve_p50_us", "solve_p99_us"]
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r.get(k, "—")) for k in keys) + " |")
    print(f"(written to {out})")


if __name__ == "__main__":
    main()
