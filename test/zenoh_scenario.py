"""The node over Zenoh on a lossy link, run by test_zenoh.py inside a network
namespace of its own (only loopback): a router-mode session on
tcp/localhost:7447 (rmw_zenohd's place), the node as a peer of it, and this
process's raw rmw_zenoh peer (zenoh_peer.py). After discovery, nftables drops
LOSS % of all IP packets at random (lossy_scenario.start_loss). Every session
has a 60 s link lease (the README's lossy-link setting). Then, one at a
time and each sent once: 100 solve calls, 20 set_task calls, 20 parameter
set+get round trips; then 3 s of master poses at 1 kHz with the targets and
status that arrive. Prints one JSON line of figures, last.

Usage: python zenoh_scenario.py LOSS [udp]
  udp: every session with a UDP link beside TCP (ZENOH_CONFIG_OVERRIDE for
       the node), which the best-effort streams take
"""
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zenoh_peer  # noqa: E402
from pmf_operator import stream_wobbly  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from lossy_scenario import start_loss, stop_loss, summary  # noqa: E402
from pmf_helpers import UNLIMITED, NodeProcess, load_yaml, pose_to_rt, residuals, task_msg  # noqa: E402
from pmf_msgs.msg import GuidanceStatus  # noqa: E402
from pmf_msgs.srv import SetTask, Solve  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import GetParameters, SetParameters  # noqa: E402

PAINT = load_yaml("painting.yaml")
# One attempt per call: what is lost must be repaired by the transport. Every
# session has the lossy-link lease (zenoh_peer.LOSSY_LEASE_MS); a TCP link
# that stalls through its backoff delays a call by tens of seconds at most.
ONE_CALL_S = 60.0
# How long the guidance figures wait for the stream's statuses (s).
STATUS_WAIT_S = 20.0


def timed(call, n):
    """n calls of `call()` (True when right), one at a time: latencies (s),
    lost, wrong."""
    lat, lost, wrong = [], 0, 0
    for _ in range(n):
        t0 = time.monotonic()
        try:
            ok = call()
        except AssertionError:
            lost += 1
            continue
        lat.append(time.monotonic() - t0)
        wrong += not ok
    return lat, lost, wrong


def solve_ok(peer):
    r = peer.call("/pmf_node/solve", "pmf_msgs/srv/Solve", Solve.Request(task=task_msg(PAINT), samples=10),
                  Solve.Response, timeout=ONE_CALL_S)
    poses = [r.solutions[0].pose] + list(r.solutions[0].samples) if r.code == 0 and r.solutions else []
    return len(poses) == 11 and all(max(residuals(PAINT, *pose_to_rt(p))) < 1e-9 for p in poses)


def set_task_ok(peer):
    r = peer.call("/pmf_node/set_task", "pmf_msgs/srv/SetTask", SetTask.Request(task=task_msg(PAINT)),
                  SetTask.Response, timeout=ONE_CALL_S)
    return r.code == 0 and max(residuals(PAINT, *pose_to_rt(r.solution.pose))) < 1e-9


def parameter_ok(peer, k):
    value = 5.0 + 0.01 * k
    p = Parameter(name="max_force", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
    r = peer.call("/pmf_node/set_parameters", "rcl_interfaces/srv/SetParameters",
                  SetParameters.Request(parameters=[p]), SetParameters.Response, timeout=ONE_CALL_S)
    g = peer.call("/pmf_node/get_parameters", "rcl_interfaces/srv/GetParameters",
                  GetParameters.Request(names=["max_force"]), GetParameters.Response, timeout=ONE_CALL_S)
    return r.results[0].successful and g.values[0].double_value == value


def guide(peer):
    targets = peer.subscribe("/target_pose", "geometry_msgs/msg/PoseStamped", PoseStamped)
    statuses = peer.subscribe("/guidance_status", "pmf_msgs/msg/GuidanceStatus", GuidanceStatus)
    put = peer.publisher("/master_pose", "geometry_msgs/msg/PoseStamped")
    time.sleep(0.5)
    sent = stream_wobbly(put, 3.0)
    time.sleep(0.5)
    # Statuses are reliable, over TCP: at 20 % loss a stalled connection
    # (retransmission back-off) can hold those of the whole stream for
    # seconds; wait for them (the lease is 60 s).
    deadline = time.monotonic() + STATUS_WAIT_S
    while time.monotonic() < deadline and not any(
            s.state == GuidanceStatus.GUIDING for _, s, _ in list(statuses[1])):
        time.sleep(0.1)
    got, st = list(targets[1]), list(statuses[1])
    firsts = {}
    for arrived, m, _ in got:
        firsts.setdefault((m.header.stamp.sec, m.header.stamp.nanosec), arrived)
    lat = sorted(arrived - sent[k][0] for k, arrived in firsts.items() if k in sent)
    worst = max((max(residuals(PAINT, *pose_to_rt(m.pose))) for _, m, _ in got), default=None)
    q = (lambda p: round(1e3 * lat[min(len(lat) - 1, int(p * len(lat)))], 3)) if lat else (lambda p: None)
    return {"sent": len(sent), "targets": len(got), "answered": len(lat), "latency_p50_ms": q(0.5),
            "latency_p99_ms": q(0.99), "worst_residual": worst,
            "guiding": sum(s.state == GuidanceStatus.GUIDING for _, s, _ in st),
            "stale": sum(s.state == GuidanceStatus.STALE_INPUT for _, s, _ in st),
            "tick_gap_max_s": max((s.period_max for _, s, _ in st), default=None),
            "loop_period_p99_us": round(st[-1][1].period_p99 * 1e6, 1) if st else None}


def main():
    loss, udp = int(sys.argv[1]), sys.argv[2:] == ["udp"]
    stop_loss()
    lease = zenoh_peer.LOSSY_LEASE_MS
    router = zenoh_peer.router(udp, lease)
    override = f"transport/link/tx/lease={lease}" + (";" + zenoh_peer.UDP_OVERRIDE if udp else "")
    node = NodeProcess(UNLIMITED, env={"RMW_IMPLEMENTATION": "rmw_zenoh_cpp", "ZENOH_CONFIG_OVERRIDE": override})
    peer = zenoh_peer.Peer(udp, lease_ms=lease)
    figures = {}
    try:
        t0 = time.monotonic()
        while not any(e.get("name") == "%pmf_node%solve" for e in peer.graph()):
            assert node.alive() and time.monotonic() - t0 < 20, node.output()[-3000:]
            time.sleep(0.05)
        peer.call("/pmf_node/solve", "pmf_msgs/srv/Solve", Solve.Request(task=task_msg(PAINT)), Solve.Response)
        start_loss(loss)
        for name, call, n in [("solve", lambda k: solve_ok(peer), 100), ("set_task", lambda k: set_task_ok(peer), 20),
                              ("parameter_round_trips", lambda k: parameter_ok(peer, k), 20)]:
            counter = iter(range(n))
            lat, lost, wrong = timed(lambda: call(next(counter)), n)
            figures[name] = dict(summary(lat, lost), wrong=wrong)
        figures["guide"] = guide(peer)
    finally:
        stop_loss()
        peer.close()
        rc = node.stop()
        router.close()
    figures["node_exit"] = rc
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
