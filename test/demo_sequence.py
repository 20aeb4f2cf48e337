"""Sequence demo: the paper's assembly a → d (config/sequences/assembly.yaml)
through the follow_sequence action, with the node's default motion limits
and a simulated operator who asks `instance` where each step's pose is,
moves the master there in 0.8 s with a 0.4 mm tremor and holds it. Writes
test/out/demo_sequence.png (the step over time, the commanded pose's
distance and angle to the step's subspace against the tolerances, the force
on the master) and prints what it measured. Run through
launch_scripts/demo_sequence.sh."""
import math
import os
import sys
import time

import matplotlib
import numpy as np
import rclpy

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pmf_helpers import ROOT, NodeProcess, load_yaml, pose_to_rt, residuals  # noqa: E402
from pmf_msgs.action import FollowSequence  # noqa: E402
from pmf_msgs.srv import Instance  # noqa: E402
from pmf_operator import Follower, Operator  # noqa: E402

SEQUENCE = "config/sequences/assembly.yaml"


def main():
    node = NodeProcess()
    time.sleep(0.5)
    rclpy.init()
    op = Operator()
    op.wait_ready(node.output)
    ros = rclpy.create_node("pmf_demo_sequence")
    action = ActionClient(ros, FollowSequence, "/pmf_node/follow_sequence")
    assert action.wait_for_server(timeout_sec=20)
    inst = ros.create_client(Instance, "/pmf_node/instance")
    assert inst.wait_for_service(timeout_sec=20)
    feedback, times = [], []

    def on_feedback(m):
        feedback.append(m.feedback)
        times.append(time.monotonic())

    op.clear()
    t0 = time.monotonic()
    with Follower(inst, op, feedback, move_time=0.8, tremor=0.0004):
        fut = action.send_goal_async(FollowSequence.Goal(sequence_file=SEQUENCE), feedback_callback=on_feedback)
        rclpy.spin_until_future_complete(ros, fut, timeout_sec=10)
        res_fut = fut.result().get_result_async()
        rclpy.spin_until_future_complete(ros, res_fut, timeout_sec=120)
    result = res_fut.result().result
    with op.lock:
        wrenches = [(t - t0, w) for t, w in op.wrenches]
    op.close()
    ros.destroy_node()
    rclpy.shutdown()
    node.stop()
    steps = [load_yaml(f"assembly_{c}.yaml") for c in "abcd"]
    print(f"result: code {result.code}, {result.steps_completed} steps: {result.message}")
    for task, pose in zip(steps, result.reached):
        print(f"  {task['name']}: reached, worst residual {max(residuals(task, *pose_to_rt(pose))):.1e}")
    tf = np.array(times) - t0
    k = np.array([f.step for f in feedback])
    for s in range(4):
        if (k == s).any():
            print(f"  step {s}: {tf[k == s][0]:.2f} s to {tf[k == s][-1]:.2f} s")
    d = np.array([f.distance for f in feedback])
    a = np.array([f.angle for f in feedback])
    tw = np.array([t for t, _ in wrenches])
    fw = np.array([math.sqrt(w.wrench.force.x ** 2 + w.wrench.force.y ** 2 + w.wrench.force.z ** 2) for _, w in wrenches])
    fig, ax = plt.subplots(4, 1, figsize=(8, 11), sharex=True)
    ax[0].step(tf, k, where="post")
    ax[0].set_yticks(range(4), [f"({c}) {t['name']}" for c, t in zip("abcd", steps)])
    ax[0].set_title("Assembly a → d through follow_sequence (simulated operator)")
    ax[1].semilogy(tf, np.maximum(d, 1e-6), lw=0.8, label="commanded pose to the step's subspace")
    ax[1].axhline(0.002, color="0.5", ls="--", label="tolerance 2 mm")
    ax[1].set_ylabel("distance (m)")
    ax[1].legend()
    ax[2].semilogy(tf, np.maximum(a, 1e-6), lw=0.8)
    ax[2].axhline(0.02, color="0.5", ls="--", label="tolerance 0.02 rad")
    ax[2].set_ylabel("angle (rad)")
    ax[2].legend()
    ax[3].plot(tw, fw, lw=0.8)
    ax[3].set_ylabel("|F| on the master (N)")
    ax[3].set_xlabel("t (s)")
    fig.tight_layout()
    out = os.path.join(ROOT, "test", "out")
    os.makedirs(out, exist_ok=True)
    fig.savefig(os.path.join(out, "demo_sequence.png"), dpi=110)
    print(f"wrote {os.path.join(out, 'demo_sequence.png')}")
    return 0 if result.code == 0 and result.steps_completed == 4 else 1


if __name__ == "__main__":
    sys.exit(main())
