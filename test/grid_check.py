"""An independent check of a published target stream on a robot's 1 kHz
grid, with libfranka's definitions (the FCI's checks of a Cartesian pose
command, `franka/rate_limiting.h`): every grid cycle takes the latest
target whose stamp is not after it, then speed, acceleration and jerk are
norms of successive finite differences over 1 ms, linear from the
positions, angular from the angle-axis of successive orientations.

Nothing here comes from the node: positions and quaternions are read from
the messages, the rotation arithmetic is written out below. No ROS import,
so the franka replay's venv can use it too."""
import math

import numpy as np

CYCLE_NS = 1_000_000

# libfranka 0.21 rate_limiting.h, FR3 Cartesian limits (m, rad; per s^k).
FR3 = {
    "speed": 3.0, "acceleration": 9.0, "jerk": 4500.0,
    "angular speed": 2.5, "angular acceleration": 17.0, "angular jerk": 8500.0,
}

# The node's default target_max_* parameters.
NODE_DEFAULT = {
    "speed": 0.25, "acceleration": 1.0, "jerk": 500.0,
    "angular speed": 0.8, "angular acceleration": 2.0, "angular jerk": 1000.0,
}


def quat_conj_mul(q1, q0):
    """q1 · q0⁻¹ for unit quaternions (x, y, z, w)."""
    x0, y0, z0, w0 = q0
    x1, y1, z1, w1 = q1
    return (
        -w1 * x0 + x1 * w0 - y1 * z0 + z1 * y0,
        -w1 * y0 + x1 * z0 + y1 * w0 - z1 * x0,
        -w1 * z0 - x1 * y0 + y1 * x0 + z1 * w0,
        w1 * w0 + x1 * x0 + y1 * y0 + z1 * z0,
    )


def angle_axis(q):
    """The rotation vector (axis times angle in [0, π]) of a unit quaternion."""
    x, y, z, w = q
    v = np.array([x, y, z])
    if w < 0:
        v, w = -v, -w
    n = np.linalg.norm(v)
    return v * (2.0 * math.atan2(n, w) / n) if n > 0 else v


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def pose_tuple(msg):
    p, q = msg.pose.position, msg.pose.orientation
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def on_grid(stream):
    """The poses a 1 kHz consumer takes from `stream` ((stamp ns, pose
    7-tuple) in any order, repeats allowed): on the grid from the first
    stamp, each cycle the latest pose stamped at or before it."""
    by_stamp = {}
    for ns, pose in stream:
        by_stamp[ns] = pose
    seq = sorted(by_stamp.items())
    if not seq:
        return []
    grid, i = [], 0
    t = seq[0][0]
    while t <= seq[-1][0]:
        while i + 1 < len(seq) and seq[i + 1][0] <= t:
            i += 1
        grid.append(seq[i][1])
        t += CYCLE_NS
    return grid


def figures(grid, h=1e-3):
    """The largest of each quantity over a grid of poses, and the cycle
    index where it occurred."""
    worst = {k: (0.0, -1) for k in FR3}
    prev_v = prev_a = None
    for k in range(1, len(grid)):
        p0, p1 = np.array(grid[k - 1][:3]), np.array(grid[k][:3])
        v = np.concatenate([(p1 - p0) / h, angle_axis(quat_conj_mul(grid[k][3:], grid[k - 1][3:])) / h])
        a = (v - prev_v) / h if prev_v is not None else None
        j = (a - prev_a) / h if a is not None and prev_a is not None else None
        for name, vec in (("speed", v), ("acceleration", a), ("jerk", j)):
            if vec is None:
                continue
            for part, sl in (("", slice(0, 3)), ("angular ", slice(3, 6))):
                x = float(np.linalg.norm(vec[sl]))
                if x > worst[part + name][0]:
                    worst[part + name] = (x, k)
        prev_v, prev_a = v, a
    return worst


def over(worst, limits, margin=1.0):
    """The quantities of `worst` over `limits` (times `margin`)."""
    return {k: v for k, (v, _) in worst.items() if v > margin * limits[k]}


def describe(worst):
    return ", ".join(f"{k} {v:.4g}" for k, (v, _) in worst.items())
