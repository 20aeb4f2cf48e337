"""Plots examples/fold_stream's CSV (stdin or the file named): the projected
and the published target through the two-angle family's folds, the
published target's angular speed and acceleration against the limits.
Writes test/out/fold_stream.png."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    src = open(sys.argv[1]) if len(sys.argv) > 1 else sys.stdin
    rows = list(csv.DictReader(src))
    t = [float(r["t"]) for r in rows]
    col = lambda k: [float(r[k]) for r in rows]  # noqa: E731
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    ax[0].plot(t, col("projected_angle"), label="projected target (the law's nearest pose)", lw=1)
    ax[0].plot(t, col("target_angle"), label="published target", lw=1.5)
    ax[0].set_ylabel("angle from the first target (rad)")
    ax[0].set_title("Two-angle family: the master turns once in 4 s; the projection leaps at the folds")
    ax[0].legend(loc="upper left", fontsize=8)
    ax[1].plot(t, col("projected_speed"), label="projection (leaps up to 400 rad/s, clipped)", lw=0.8, alpha=0.6)
    ax[1].plot(t, col("target_speed"), label="published target", lw=1.5)
    ax[1].axhline(1.0, color="k", ls="--", lw=0.8, label="limit 1 rad/s")
    ax[1].set_ylim(0, 2.0)
    ax[1].set_ylabel("angular speed (rad/s)")
    ax[1].legend(loc="upper left", fontsize=8)
    ax[2].plot(t, col("target_accel"), label="published target", lw=1)
    ax[2].axhline(10.0, color="k", ls="--", lw=0.8, label="limit 10 rad/s²")
    ax[2].set_ylim(0, 12)
    ax[2].set_ylabel("angular acceleration (rad/s²)")
    ax[2].set_xlabel("time (s)")
    ax[2].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    out = os.path.join(ROOT, "test", "out", "fold_stream.png")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}: largest target speed {max(col('target_speed')):.4f} rad/s, "
          f"acceleration {max(col('target_accel')):.3f} rad/s², projection {max(col('projected_speed')):.1f} rad/s")


if __name__ == "__main__":
    main()
