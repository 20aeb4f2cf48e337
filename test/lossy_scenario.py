"""One lossy-link scenario, run by test_lossy_link.py inside its own network
namespace (only loopback): the node, a pure-rclpy Solve server as the
baseline, and this process as their rclpy client, every Fast DDS participant
on UDP only (FASTDDS_BUILTIN_TRANSPORTS=UDPv4; over its default shared
memory, rclpy to rclpy would bypass the lossy link). After discovery, nftables
drops LOSS % of all IP packets at random (before defragmentation, so one lost
fragment loses its datagram). Prints one JSON line of figures, last.

Usage: python lossy_scenario.py MODE LOSS [MTU]
  solve     100 solve calls to the node, then 100 to the baseline, one at a time
  services  solve, set_task, parameter get/set and a follow_sequence goal
            (accepted, canceled, result), each sent once: what is lost
  large     one solve reply of 20 000 sampled poses (1.1 MB)
  guide     3 s of master poses at 1 kHz: the targets and status that arrive
"""
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rclpy  # noqa: E402
from action_msgs.msg import GoalStatus  # noqa: E402
from pmf_helpers import ROOT, UNLIMITED, NodeProcess, load_yaml, pose_to_rt, residuals, task_msg  # noqa: E402
from pmf_msgs.action import FollowSequence  # noqa: E402
from pmf_msgs.msg import GuidanceStatus  # noqa: E402
from pmf_msgs.srv import SetTask, Solve  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import GetParameters, SetParameters  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.node import Node  # noqa: E402

TABLE = "pmf_loss"
# One attempt per call: a reliable request or reply that is lost on the way
# must be repaired by DDS, not re-sent by the test.
ONE_CALL_S = 20.0


def nft(*args):
    subprocess.run(["nft", *args], check=True)


def start_loss(percent):
    nft("add", "table", "inet", TABLE)
    nft("add", "chain", "inet", TABLE, "pre", "{ type filter hook prerouting priority -450; }")
    nft("add", "rule", "inet", TABLE, "pre", "numgen", "random", "mod", "100", "<", str(percent), "drop")


def stop_loss():
    subprocess.run(["nft", "delete", "table", "inet", TABLE], check=False, stderr=subprocess.DEVNULL)


def once(ros, future, timeout=ONE_CALL_S):
    """Spins until `future` is done; its result, or None when it timed out."""
    rclpy.spin_until_future_complete(ros, future, timeout_sec=timeout)
    return future.result() if future.done() else None


def timed_calls(ros, client, request, n):
    """n calls one at a time: the latencies (s) of the answered, and the lost."""
    lat, lost = [], 0
    for _ in range(n):
        t0 = time.monotonic()
        fut = client.call_async(request)
        if once(ros, fut) is None:
            lost += 1
            client.remove_pending_request(fut)
        else:
            lat.append(time.monotonic() - t0)
    return lat, lost


def summary(lat, lost):
    lat = sorted(lat)
    q = (lambda p: lat[min(len(lat) - 1, int(p * len(lat)))]) if lat else (lambda p: None)
    return {"answered": len(lat), "lost": lost, "p50": q(0.5), "p90": q(0.9), "p99": q(0.99),
            "max": lat[-1] if lat else None, "over_1s": sum(x > 1.0 for x in lat)}


def mode_solve(ros, node, loss):
    base = subprocess.Popen([sys.executable, os.path.join(ROOT, "test", "rclpy_solve_server.py"), "/baseline/solve"],
                            stdout=subprocess.DEVNULL)
    try:
        clients = {"pmf": ros.create_client(Solve, "/pmf_node/solve"),
                   "rclpy": ros.create_client(Solve, "/baseline/solve")}
        request = Solve.Request(task=task_msg(load_yaml("assembly_d.yaml")))
        for c in clients.values():
            assert c.wait_for_service(timeout_sec=30), "a solve service was not discovered"
            assert once(ros, c.call_async(request), 10) is not None, "a first call failed without loss"
        start_loss(loss)
        out = {}
        for name, c in clients.items():
            out[name] = summary(*timed_calls(ros, c, request, 100))
        return out
    finally:
        base.send_signal(2)
        base.wait(timeout=10)


def mode_services(ros, node, loss):
    solve = ros.create_client(Solve, "/pmf_node/solve")
    set_task = ros.create_client(SetTask, "/pmf_node/set_task")
    get_p = ros.create_client(GetParameters, "/pmf_node/get_parameters")
    set_p = ros.create_client(SetParameters, "/pmf_node/set_parameters")
    action = ActionClient(ros, FollowSequence, "/pmf_node/follow_sequence")
    for c in (solve, set_task, get_p, set_p):
        assert c.wait_for_service(timeout_sec=30), "a service was not discovered"
    assert action.wait_for_server(timeout_sec=30), "follow_sequence was not discovered"
    start_loss(loss)
    out = {}
    tasks = [load_yaml("assembly_d.yaml"), load_yaml("painting.yaml")]
    lat, lost = timed_calls(ros, solve, Solve.Request(task=task_msg(tasks[0])), 30)
    out["solve"] = summary(lat, lost)
    lat, lost, wrong = [], 0, 0
    for k in range(20):
        t0 = time.monotonic()
        r = once(ros, set_task.call_async(SetTask.Request(task=task_msg(tasks[k % 2]))))
        if r is None:
            lost += 1
        else:
            lat.append(time.monotonic() - t0)
            wrong += r.code != SetTask.Response.OK
    out["set_task"] = dict(summary(lat, lost), wrong=wrong)
    lat, lost, wrong = [], 0, 0
    for k in range(10):
        speed = 0.1 + 0.01 * k
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=speed)
        t0 = time.monotonic()
        r = once(ros, set_p.call_async(SetParameters.Request(
            parameters=[Parameter(name="target_max_linear_speed", value=value)])))
        g = once(ros, get_p.call_async(GetParameters.Request(names=["target_max_linear_speed"])))
        if r is None or g is None:
            lost += 1
        else:
            lat.append(time.monotonic() - t0)
            wrong += not r.results[0].successful or abs(g.values[0].double_value - speed) > 1e-12
    out["parameter_round_trips"] = dict(summary(lat, lost), wrong=wrong)
    out["action"] = action_goal(ros, action)
    action.destroy()
    return out


def action_goal(ros, action):
    """A follow_sequence goal, accepted, canceled, and its result: the goal,
    cancel and result services and the status topic, all over the lossy link."""
    t0 = time.monotonic()
    handle = once(ros, action.send_goal_async(FollowSequence.Goal(sequence_file="config/sequences/assembly.yaml")))
    if handle is None or not handle.accepted:
        return {"lost": handle is None, "accepted": handle is not None and handle.accepted}
    cancel = once(ros, handle.cancel_goal_async())
    result = once(ros, handle.get_result_async())
    return {"lost": cancel is None or result is None, "accepted": True,
            "canceled": cancel is not None and len(cancel.goals_canceling) == 1,
            "status": None if result is None else result.status,
            "status_canceled": result is not None and result.status == GoalStatus.STATUS_CANCELED,
            "seconds": time.monotonic() - t0}


def mode_large(ros, node, loss):
    c = ros.create_client(Solve, "/pmf_node/solve")
    assert c.wait_for_service(timeout_sec=30)
    t = load_yaml("painting.yaml")
    start_loss(loss)
    t0 = time.monotonic()
    r = once(ros, c.call_async(Solve.Request(task=task_msg(t), samples=20_000)), 60.0)
    elapsed = time.monotonic() - t0
    if r is None:
        return {"lost": True}
    worst = max(max(residuals(t, *pose_to_rt(p))) for s in r.solutions for p in s.samples)
    return {"lost": False, "seconds": elapsed, "code": r.code,
            "samples": sum(len(s.samples) for s in r.solutions), "worst_residual": worst}


def mode_guide(ros, node, loss):
    from pmf_operator import Operator, wobbly
    op = Operator()
    try:
        op.wait_ready(node.output)
        start_loss(loss)
        time.sleep(0.5)
        targets, wrenches, statuses = op.streamed(3.0, wobbly)
        t = load_yaml("painting.yaml")
        worst = max((max(residuals(t, *pose_to_rt(m.pose))) for _, m in targets), default=None)
        return {"targets": len(targets), "wrenches": len(wrenches), "worst_residual": worst,
                "states": sorted({s.state for s in statuses}),
                "stale": sum(s.state == GuidanceStatus.STALE_INPUT for s in statuses),
                "guiding": sum(s.state == GuidanceStatus.GUIDING for s in statuses)}
    finally:
        op.close()


MODES = {"solve": mode_solve, "services": mode_services, "large": mode_large, "guide": mode_guide}


def main():
    mode, loss = sys.argv[1], int(sys.argv[2])
    if len(sys.argv) > 3:
        subprocess.run(["ip", "link", "set", "lo", "mtu", sys.argv[3]], check=True)
    assert os.environ.get("FASTDDS_BUILTIN_TRANSPORTS") == "UDPv4"
    stop_loss()
    node = NodeProcess(UNLIMITED if mode == "guide" else None)
    rclpy.init()
    ros = Node("lossy_link_client")
    try:
        figures = MODES[mode](ros, node, loss)
    finally:
        stop_loss()
        ros.destroy_node()
        rclpy.try_shutdown()
        rc = node.stop()
    figures["node_exit"] = rc
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
