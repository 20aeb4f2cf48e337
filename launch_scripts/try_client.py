"""A first look at a running pmf_node (launch_scripts/try.sh): solve a task
file, activate it, stream a circle of master poses for a few seconds, and
print what came back. Usage: python launch_scripts/try_client.py [TASK_FILE]
[SECONDS]."""
import math
import os
import sys
import time

import yaml

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "test"))
import rclpy  # noqa: E402
from pmf_helpers import task_msg  # noqa: E402
from pmf_msgs.msg import GuidanceStatus  # noqa: E402
from pmf_msgs.srv import SetTask, Solve  # noqa: E402
from pmf_operator import Operator  # noqa: E402

STATES = {v: k for k, v in vars(GuidanceStatus).items() if k.isupper() and isinstance(v, int)}


def call(node, client, request, timeout=10.0):
    if not client.wait_for_service(timeout_sec=timeout):
        sys.exit(f"try: no {client.srv_name} within {timeout} s: is the node running (bash launch_scripts/run.sh)?")
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    if future.result() is None:
        sys.exit(f"try: {client.srv_name} did not answer within {timeout} s")
    return future.result()


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "config/tasks/painting.yaml"
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 3.0
    with open(path) as f:
        task = task_msg(yaml.safe_load(f))
    rclpy.init()
    node = rclpy.create_node("pmf_try")
    r = call(node, node.create_client(Solve, "/pmf_node/solve"), Solve.Request(task=task))
    print(f"solve {path}: code {r.code} {r.message!r}, {len(r.solutions)} solution(s), DOF {r.dof}, "
          f"complete: {r.complete}")
    for k, s in enumerate(r.solutions):
        p, q = s.pose.position, s.pose.orientation
        print(f"  #{k} DOF {s.dof} {s.method}: position ({p.x:.4f}, {p.y:.4f}, {p.z:.4f}) m, "
              f"orientation ({q.x:.4f}, {q.y:.4f}, {q.z:.4f}, {q.w:.4f}); {s.rotation}; {s.translation}")
    for d in r.diagnoses:
        print(f"  {d}")
    if not r.solutions:
        return
    a = call(node, node.create_client(SetTask, "/pmf_node/set_task"),
             SetTask.Request(task=task, selection=SetTask.Request.SELECT_INDEX, branch_index=0))
    print(f"set_task: code {a.code} {a.message!r}, guiding on solution {a.branch}")
    base = r.solutions[0].pose
    op = Operator()
    centre = (base.position.x, base.position.y, base.position.z)
    quat = (base.orientation.x, base.orientation.y, base.orientation.z, base.orientation.w)

    def circle(t):
        w = 2 * math.pi / seconds
        return (centre[0] + 0.05 * math.cos(w * t), centre[1] + 0.05 * math.sin(w * t), centre[2] + 0.02), quat

    time.sleep(0.5)
    start = time.monotonic()
    n = op.stream(seconds, circle, rate=500.0)
    end = time.monotonic()
    time.sleep(0.3)
    with op.lock:
        targets, wrenches = list(op.targets), list(op.wrenches)
        statuses = [(t, m) for t, m in op.statuses if start <= t <= end]
    print(f"streamed {n} master poses (a 5 cm circle, 2 cm off the first solution) over {seconds} s: "
          f"{len(targets)} targets, {len(wrenches)} wrenches, {len(statuses)} statuses back")
    if targets:
        p = targets[-1][1].pose.position
        print(f"  last target: ({p.x:.4f}, {p.y:.4f}, {p.z:.4f}) m, frame {targets[-1][1].header.frame_id!r}")
    if wrenches:
        f = max(math.dist((0, 0, 0), (m.wrench.force.x, m.wrench.force.y, m.wrench.force.z)) for _, m in wrenches)
        print(f"  largest guidance force: {f:.3f} N")
    if statuses:
        s = statuses[-1][1]
        print(f"  status while streaming: {STATES.get(s.state, s.state)} ({s.state_text}), task {s.task_name!r}, "
              f"DOF {s.dof}, master {s.distance * 1000:.1f} mm from the subspace")
    op.running = False
    op.thread.join()
    op.node.destroy_node()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
