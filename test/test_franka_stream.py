"""Issue #25: the target stream a real arm accepts, through ROS and then a
simulated Franka FR3 (franka-sim and pylibfranka in .venv-franka).

The node runs its default configuration (painting task, the default
target_max_* limits: 0.25 m/s, 0.8 rad/s, 1 m/s², 2 rad/s², 500 m/s³,
1000 rad/s³). An rclpy operator drives the scenario the issue measured: a
0.2 m circle at 0.6 m/s while turning the nozzle ±0.8 rad about the wall
normal (both over the limits), a 5 cm / 0.3 rad step, the clutch released
and engaged again, a stale master (0.3 s without samples), the wall moved
1 cm (joined), then still. Three runs: master samples stamped with the
clock, stamped on a perfectly regular 1 ms grid, and with 5 % of them
dropped.

Each recorded /target_pose stream (a reliable reader, rclpy's default QoS
kind; none may be lost) is checked on a 1 kHz grid by an independent
checker with libfranka's definitions (test/grid_check.py): speed,
acceleration and jerk within the node's limits (and so the FR3's) in every
cycle. Then the grid is replayed to the simulated FR3 with its motion
limits enforced, one pose per robot cycle: no reflex may occur. A
negative control first shows the simulator does abort a stream with a
5 cm step."""
import json
import math
import os
import random
import subprocess
import tempfile
import threading
import time

import pytest
from geometry_msgs.msg import PoseStamped
from grid_check import FR3, NODE_DEFAULT, describe, figures, on_grid, over, stamp_ns
from pmf_msgs.msg import GuidanceStatus
from pmf_operator import NOZZLE_DOWN_X, axis_quat, publish_wall, quat_mul
from std_msgs.msg import Bool

from conftest import DEEP_TARGETS, connected_operator

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FRANKA_PY = os.path.join(ROOT, ".venv-franka", "bin", "python")
FR3_MJCF = os.path.join(ROOT, ".venv-franka", "fr3", "fr3.xml")
MARGIN = 1.01

# The recorded grids, by (stamps, drop), for the replay at the end.
GRIDS = {}


# The node's parameters (conftest's pmf_node): every target recorded.
NODE_PARAMS = DEEP_TARGETS


@pytest.fixture(scope="module")
def op(ros, pmf_node):
    """The operator without its own target and wrench readers: the recorder
    is the one reader of the 1 kHz stream in this process."""
    yield from connected_operator(pmf_node, streams=False)


def replay_to_fr3(grid, tag):
    """Replays a grid of poses to the simulated FR3; its result."""
    assert os.path.exists(FRANKA_PY), "no .venv-franka: run launch_scripts/setup.sh"
    out = os.path.join(ROOT, "test", "out")
    os.makedirs(out, exist_ok=True)
    stream = os.path.join(out, f"fr3_{tag}.json")
    result = stream.replace(".json", ".result.json")
    with open(stream, "w") as f:
        json.dump(grid, f)
    # The franka venv's own Python, without the ROS environment.
    env = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/tmp"), "PMF_FR3_MJCF": FR3_MJCF,
           "MUJOCO_GL": "disable"}
    run = subprocess.run([FRANKA_PY, os.path.join(ROOT, "test", "franka_replay.py"), stream, result],
                         env=env, cwd=tempfile.gettempdir(), capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, f"franka replay failed:\n{run.stdout[-2000:]}\n{run.stderr[-3000:]}"
    with open(result) as f:
        return json.load(f)


def test_the_simulated_fr3_aborts_a_stream_with_a_step():
    """Negative control: the simulator's checks are on."""
    rest = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    stepped = [0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    r = replay_to_fr3([rest] * 50 + [stepped] * 50, "control_step")
    print(f"5 cm step: {r}")
    assert not r["ok"] and "discontinuity" in r["error"] and r["cycles"] < 60, r


def master_pose(t):
    """The circle (0.2 m across, 6 rad/s: 0.6 m/s) with the nozzle turning
    ±0.8 rad about the wall normal; 2 cm short of the wall."""
    turn = axis_quat((1.0, 0.0, 0.0), 0.8 * math.sin(6.0 * t))
    return (0.78, 0.1 + 0.1 * math.cos(6.0 * t), 0.5 + 0.1 * math.sin(6.0 * t)), quat_mul(turn, NOZZLE_DOWN_X)


def stepped_pose(t):
    """Still, then 5 cm and 0.3 rad away in one sample."""
    (x, y, z), q = master_pose(2.0)
    return (x, y + 0.05, z), quat_mul(axis_quat((1.0, 0.0, 0.0), 0.3), q)


def scenario(op, stamps, drop, seed):
    """Drives the issue's scenario at 1 kHz for 6.5 s: circle and turn
    (0–2 s), a 5 cm / 0.3 rad step (2–2.6 s), the clutch released
    (2.6–2.9 s, the master circling on) and engaged again, circle and turn
    (2.9–3.6 s), stale (3.6–3.9 s), circle and turn with the wall moved
    1 cm at 4.2 s (3.9–5 s), then still (5–6.5 s). `stamps`: "clock" or
    "regular" (t0 + k ms); `drop`: the share of samples not sent."""
    rng = random.Random(seed)
    present = op.node.create_publisher(Bool, "operator_present", 10)
    wall = threading.Timer(4.2, publish_wall, (op, 1.01))
    t0 = time.monotonic()
    clock0 = op.node.get_clock().now().nanoseconds
    wall.start()
    clutch = [(2.6, False), (2.9, True)]
    k = 0
    try:
        while True:
            t = time.monotonic() - t0
            if t >= 6.5:
                break
            while clutch and t >= clutch[0][0]:
                present.publish(Bool(data=clutch.pop(0)[1]))
            if 3.6 <= t < 3.9:
                pose = None
            elif 2.0 <= t < 2.6:
                pose = stepped_pose(t)
            else:
                pose = master_pose(min(t, 5.0))
            if pose is not None and rng.random() >= drop:
                m = PoseStamped()
                m.header.frame_id = "master"
                if stamps == "regular":
                    ns = clock0 + k * 1_000_000
                    m.header.stamp.sec, m.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
                else:
                    m.header.stamp = op.node.get_clock().now().to_msg()
                m.pose.position.x, m.pose.position.y, m.pose.position.z = pose[0]
                (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
                 m.pose.orientation.w) = pose[1]
                op.pub.publish(m)
            k += 1
            delay = t0 + k * 1e-3 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    finally:
        wall.join()
        op.destroy(present)


def settle_at_rest(op, timeout=20.0):
    """Streams the master still at the circle's start until the target rests
    on its projection: every status stamped in the last 0.2 s of a 0.3 s
    stretch guiding, without lag. (A loop that runs behind, as on a loaded
    machine without SCHED_FIFO, takes longer than its trajectory's time to
    join; one CI run's window began while the target still moved, and the
    motion's stamps, one period apart, trailed the clock by 0.5 s.)"""
    op.stream(2.0, lambda t: master_pose(0.0))
    t0 = time.monotonic()
    while True:
        from_ns = op.node.get_clock().now().nanoseconds + 100_000_000
        op.stream(0.3, lambda t: master_pose(0.0))
        with op.lock:
            recent = [m for _, m in op.statuses if stamp_ns(m) >= from_ns]
        if len(recent) >= 3 and all(at_rest(m) for m in recent):
            return
        assert time.monotonic() - t0 < timeout, (
            f"the target is not at rest after {timeout} s: {[(m.state_text, m.lag_distance) for m in recent]}")


def at_rest(status):
    """The status says the target guides without lag behind the projection."""
    return status.state == GuidanceStatus.GUIDING and status.lag_distance < 1e-9 and status.lag_angle < 1e-9


def recorded_between(recorder, start_ns, end_ns, timeout=60.0):
    """The recorded targets stamped from `start_ns` to `end_ns`, once one
    stamped later has come in (the Python executor lags a 1 kHz stream: what
    it delivers after a clear may be older; the node goes on publishing the
    held target)."""
    t0 = time.monotonic()
    while not any(ns > end_ns for ns, _ in recorder[-50:]):
        assert time.monotonic() - t0 < timeout, (
            f"no target after the scenario in {timeout} s: {len(recorder)} recorded, the last stamped "
            f"{(recorder[-1][0] - end_ns) / 1e9 if recorder else float('nan'):.3f} s from its end")
        time.sleep(0.1)
    return [(ns, p) for ns, p in list(recorder) if start_ns <= ns <= end_ns]


@pytest.mark.parametrize("stamps,drop", [("clock", 0.0), ("regular", 0.0), ("clock", 0.05)],
                         ids=["clock-stamped", "regular-stamps", "5pc-dropped"])
def test_the_scenario_keeps_the_limits_on_the_grid_and_the_fr3_accepts_it(op, recorder, stamps, drop):
    # Back on the original wall, joined and at rest (streamed on, so that
    # the target has settled and is not joining again below).
    publish_wall(op, 1.0)
    settle_at_rest(op)
    start = op.last_status()
    recorder.clear()
    op.clear()
    start_ns = op.node.get_clock().now().nanoseconds
    # Still for 1 s more inside the recorded window: the grid starts at
    # rest, as a robot's motion does, even when the recorder (the Python
    # executor lags a 1 kHz stream) loses the first targets after the
    # clear. (One CI run's 5 % grid began 12.7 mm/s into the circle; the
    # simulated FR3 refused it at its second cycle.)
    op.stream(1.0, lambda t: master_pose(0.0))
    scenario(op, stamps, drop, seed=25)
    # Up to the end of the scenario (the master still since 5 s).
    end_ns = op.node.get_clock().now().nanoseconds
    stream = recorded_between(recorder, start_ns, end_ns)
    with open(os.path.join(ROOT, "test", "out", f"stream_{stamps}_{int(drop * 100)}.json"), "w") as f:
        json.dump(stream, f)
    end = op.last_status()
    ticks, overruns = end.ticks - start.ticks, end.overruns
    with op.lock:
        states = {m.state for _, m in op.statuses}
        lags = [m.lag_distance for _, m in op.statuses if m.state == GuidanceStatus.GUIDING]
        # The last status while the master still streamed (still since 5 s).
        last = [m for _, m in op.statuses if m.state == GuidanceStatus.GUIDING][-1]
        # The statuses stamped inside the window, which begins and ends at
        # rest (targets at rest are stamped with the node's clock, as the
        # statuses are).
        inside = [m for _, m in op.statuses if start_ns <= stamp_ns(m) <= end_ns]
    n = len({ns for ns, _ in stream})
    span_ms = (max(ns for ns, _ in stream) - min(ns for ns, _ in stream)) / 1e6
    # One target per loop tick (no task change, the master present or held:
    # the target always goes out), and the reliable reader loses none: as
    # many targets between two statuses as the loop counted ticks between
    # them. (How many ticks a loaded machine's loop misses is its timing,
    # printed; one CI run's loop made 6750 ticks over 7.5 s. The motion's
    # stamps keep one period per target whatever the timing, below.)
    assert at_rest(inside[0]) and at_rest(inside[-1]), (
        f"the window does not begin and end at rest: {inside[0].state_text} {inside[0].lag_distance:.1e} m, "
        f"{inside[-1].state_text} {inside[-1].lag_distance:.1e} m")
    a, b = stamp_ns(inside[0]), stamp_ns(inside[-1])
    published = inside[-1].ticks - inside[0].ticks
    between = len({ns for ns, _ in stream if a <= ns <= b})
    print(f"{n} targets over {span_ms:.0f} ms of stamps; the loop: {ticks} ticks, {overruns} overruns; "
          f"{between} targets for {published} ticks between statuses {(b - a) / 1e6:.0f} ms apart")
    assert published > 1000 and between >= published - 3, f"{between} targets for {published} ticks"
    for s in (GuidanceStatus.GUIDING, GuidanceStatus.CLUTCH_RELEASED, GuidanceStatus.STALE_INPUT,
              GuidanceStatus.JOINING):
        assert s in states, f"state {s} never seen: {states}"
    # Successive targets of a motion are one period apart in their stamps: a
    # gap is a lost target (the reader must lose none). (The first target
    # of a motion is stamped with the clock, after the last one at rest.)
    seq = sorted({ns: p for ns, p in stream}.items())
    moving_gaps = [b[0] - a[0] for z, a, b in zip(seq, seq[1:], seq[2:])
                   if z[1] != a[1] != b[1] and b[0] - a[0] > 1_500_000]
    assert not moving_gaps, f"targets lost while moving: gaps {moving_gaps[:5]} ns"
    grid = on_grid(stream)
    moved = max(math.dist(grid[0][:3], p[:3]) for p in grid[:100])
    assert moved < 1e-6, f"the grid does not start at rest: {moved:.2e} m in its first 100 cycles"
    worst = figures(grid)
    print(f"{stamps}, {drop:.0%} dropped: {n} targets, {len(grid)} grid cycles; {describe(worst)}; "
          f"lag behind the projection up to {max(lags) * 1e3:.1f} mm, {last.lag_distance:.1e} m at the end")
    assert not over(worst, NODE_DEFAULT, MARGIN), f"over the node's limits: {over(worst, NODE_DEFAULT, MARGIN)}"
    assert not over(worst, FR3), f"over the FR3's limits: {over(worst, FR3)}"
    # The limits bind: the accelerations and jerks are reached, the speeds
    # nearly: the fastest move is the 5 cm / 0.3 rad step, which from rest
    # peaks at sqrt(a d) under the acceleration limit a (0.224 m/s, 0.775
    # rad/s), and the turns come before full speed (one CI run: 0.1875 m/s).
    for k in ("acceleration", "angular acceleration", "jerk", "angular jerk"):
        assert worst[k][0] > 0.99 * NODE_DEFAULT[k], f"{k} not reached: {worst[k][0]}"
    for k, (a, d) in (("speed", ("acceleration", 0.05)), ("angular speed", ("angular acceleration", 0.3))):
        reachable = min(NODE_DEFAULT[k], math.sqrt(NODE_DEFAULT[a] * d))
        assert worst[k][0] > 0.75 * reachable, f"{k} not reached: {worst[k][0]}"
    # The deviation from the unlimited projection: what the limits force
    # (the master's 0.2 m circle at 0.6 m/s and the 5 cm step), and none
    # once the master is still.
    assert max(lags) < 0.3, f"lag behind the projection up to {max(lags):.3f} m"
    assert last.lag_distance < 1e-6 and last.lag_angle < 1e-6, last
    GRIDS[(stamps, drop)] = grid


def test_the_simulated_fr3_accepts_the_three_recorded_streams(pmf_node):
    """The three grids above, replayed to the simulated FR3 once the node is
    stopped (less load beside the simulator, which runs slower than real
    time here: test/franka_replay.py commands the pose for the cycles that
    passed, as a libfranka motion generator does)."""
    assert pmf_node.stop() == 0
    assert len(GRIDS) == 3, f"recorded only {sorted(GRIDS)}"
    for (stamps, drop), grid in GRIDS.items():
        # A reflex right after states the client did not answer is the
        # client's timing (test/franka_replay.py, after_skip): replayed
        # again, at most seven times, and said. Any other reflex fails at
        # once. (A CI machine without SCHED_FIFO for the client had three
        # such reflexes in a row on one grid: a missed cycle while the
        # stream is at its jerk limit is enough.)
        for attempt in range(8):
            r = replay_to_fr3(grid, f"scenario_{stamps}_{int(drop * 100)}")
            if not r["after_skip"]:
                break
            print(f"FR3, {stamps}: a reflex right after unanswered states ({r['error']}): replayed again")
        print(f"FR3, {stamps}, {drop:.0%} dropped: {r['cycles']} of {r['commanded']} cycles in "
              f"{r['wall_s']:.0f} s ({r['commands']} commands, {r['skipped']} cycles unanswered), "
              f"tracking within {r['tracking_m'] * 1e3:.2f} mm and {r['tracking_rad']:.4f} rad")
        assert r["ok"] and r["cycles"] == len(grid), (stamps, drop, r)
