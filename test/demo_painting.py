"""Painting demo: pmf_node with the painting task, an rclpy 'operator'
tracing a wobbly curve off the wall at 1 kHz; the operator's clutch is
released from 2.5 s to 4 s (the master keeps moving, the target stops
within the motion limits and holds) and
engaged again (re-indexed: the target continues from where it was held;
translation only, once the nozzle is within 0.1 rad of the held target's
orientation).
Records master poses, target poses and wrenches from the very first sample
(the engagement), writes test/out/demo_painting.png and prints the figures
it measured. Run through launch_scripts/demo_painting.sh."""
import math
import os
import sys
import time

import matplotlib
import numpy as np
import rclpy

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pmf_helpers import ROOT, NodeProcess, load_yaml, pose_to_rt, residuals  # noqa: E402
from pmf_operator import NOZZLE_DOWN_X, Operator, axis_quat, matched, quat_mul  # noqa: E402

SECONDS = float(os.environ.get("PMF_DEMO_SECONDS", "6"))
CLUTCH = (2.5, 4.0)  # released from, engaged again at (s)


def wobbly(t):
    """The operator traces a figure eight on the wall, wobbling ±3 cm in and
    out of the painting distance and tilting the nozzle by up to 0.3 rad."""
    pos = (0.8 + 0.03 * math.sin(7 * t), 0.25 * math.sin(1.2 * t), 0.3 + 0.15 * math.sin(2.4 * t))
    tilt = axis_quat((0.0, 0.6, 0.8), 0.3 * math.sin(3 * t))
    return pos, quat_mul(tilt, NOZZLE_DOWN_X)


def main():
    # Re-engagement re-indexes the translation once the tilting nozzle is
    # within 0.1 rad of the held target's orientation (dVRK-style).
    node = NodeProcess({"alignment_gate_rad": 0.1})
    time.sleep(0.5)
    rclpy.init()
    op = Operator()
    op.wait_ready(node.output)
    from std_msgs.msg import Bool
    clutch = op.node.create_publisher(Bool, "operator_present", 10)
    time.sleep(0.5)
    op.clear()
    op.sent.clear()
    start = time.time()

    def operator_clutch():
        time.sleep(CLUTCH[0])
        clutch.publish(Bool(data=False))
        time.sleep(CLUTCH[1] - CLUTCH[0])
        clutch.publish(Bool(data=True))

    import threading
    hand = threading.Thread(target=operator_clutch)
    hand.start()
    n = op.stream(SECONDS, wobbly)
    hand.join()
    time.sleep(0.2)
    pairs = matched(op, op.targets)
    wpairs = matched(op, op.wrenches)
    op.close()
    rclpy.shutdown()
    node.stop()
    paint = load_yaml("painting.yaml")
    master = np.array([p for (p, _), _ in pairs])
    target = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for _, m in pairs])
    res = [max(residuals(paint, *pose_to_rt(m.pose))) for _, m in pairs]
    stamp = lambda m: m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec - start  # noqa: E731
    tt = np.array([stamp(m) for _, m in pairs])
    tw = np.array([stamp(w) for _, w in wpairs])
    fw = np.array([math.sqrt(w.wrench.force.x ** 2 + w.wrench.force.y ** 2 + w.wrench.force.z ** 2) for _, w in wpairs])
    fig, ax = plt.subplots(4, 1, figsize=(8, 13))
    ax[0].plot(master[:, 1], master[:, 2], lw=0.8, label="master (operator)")
    ax[0].plot(target[:, 1], target[:, 2], lw=0.8, ls="--", label="projected target")
    ax[0].set_xlabel("y (m)")
    ax[0].set_ylabel("z (m)")
    ax[0].set_title("Path in the wall plane")
    ax[0].axis("equal")
    ax[0].legend()
    ax[1].plot(tt, 1.0 - master[:, 0], lw=0.8, label="master distance to wall")
    ax[1].plot(tt, 1.0 - target[:, 0], lw=0.8, label="target distance to wall (p = 0.2 m)")
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("m")
    ax[1].legend()
    ax[2].plot(tw, fw, lw=0.8)
    ax[2].axvspan(*CLUTCH, color="0.85", label="clutch released")
    ax[2].set_xlabel("t (s)")
    ax[2].set_ylabel("|F| (N)")
    ax[2].set_title("Force on the master: blended in at engagement (t = 0) and re-engagement")
    ax[2].legend()
    ax[3].plot(tt, master[:, 1], lw=0.8, label="master y")
    ax[3].plot(tt, target[:, 1], lw=0.8, ls="--", label="target y")
    ax[3].axvspan(*CLUTCH, color="0.85", label="clutch released: target held")
    ax[3].set_xlabel("t (s)")
    ax[3].set_ylabel("y (m)")
    ax[3].set_title("Clutch: the target holds, then continues from where it was (re-indexed)")
    ax[3].legend()
    fig.tight_layout()
    out = os.path.join(ROOT, "test", "out", "demo_painting.png")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    fig.savefig(out, dpi=90)
    print(f"master poses sent: {n} in {SECONDS:.1f} s; targets matched: {len(pairs)}; wrenches matched: {len(wpairs)}")
    print(f"master distance to wall: {np.min(1 - master[:, 0]):.3f} .. {np.max(1 - master[:, 0]):.3f} m")
    print(f"target distance to wall: {np.min(1 - target[:, 0]):.9f} .. {np.max(1 - target[:, 0]):.9f} m")
    print(f"max constraint residual of the targets: {max(res):.2e}")
    print(f"force |F|: mean {fw.mean():.2f} N, max {fw.max():.2f} N")
    dt = np.diff(tw)
    release = np.abs(tw[1:] - CLUTCH[0]) < 0.05  # the release drops the force at once, by design
    ok = (dt > 5e-4) & ~release
    rates = np.abs(np.diff(fw))[ok] / dt[ok]
    print(f"largest force rate between received wrenches (≥ 0.5 ms apart, the release excepted): {rates.max():.0f} N/s")
    # Released, the target stops within the motion limits (0.25 m/s,
    # 2.5 m/s²: at most 0.1 s and 12.5 mm), then holds.
    stopping = target[(tt >= CLUTCH[0]) & (tt < CLUTCH[0] + 0.15)]
    held = target[(tt >= CLUTCH[0] + 0.15) & (tt < CLUTCH[1])]
    if len(stopping) and len(held):
        print(f"target after the release: stopped within {np.linalg.norm(held[0] - stopping[0]):.2e} m, "
              f"then moved {np.ptp(held, axis=0).max():.2e} m while released")
    after = target[tt >= CLUTCH[1]]
    if len(after) and len(held):
        print(f"target jump at re-engagement: {np.linalg.norm(after[0] - held[-1]):.2e} m")
    print(f"plot: {out}")


if __name__ == "__main__":
    main()
