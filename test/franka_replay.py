"""Replays a target stream to a simulated Franka FR3 through libfranka.

Runs in the test-only venv `.venv-franka` (franka-sim, pylibfranka,
franky-sim; launch_scripts/setup.sh), inside the caller's private network
namespace: starts franka-sim's server with the FCI's motion-limit checks
(`--enforce-motion-limits`: libfranka's Cartesian and joint-side
discontinuity and limit checks, applied to every command cycle), connects
pylibfranka (Franka Robotics' binding of libfranka 0.21, the active-control
path franka_ros2 uses), and commands the stream as a Cartesian pose motion,
one pose per robot cycle, from the FR3's start pose, the stream's tool
frame mounted on the flange: the fixed rotation A = R_start R_0^T takes
the task frame into the robot's base frame, and pose k is
(A R_k, p_start + A (p_k - p_0)); a rotation keeps every norm, so speeds,
accelerations and jerks are the stream's. (For the painting task the
nozzle is the flange's axis and the wall a surface below it; the turn
about the wall normal is then a turn about the flange axis.)

The simulator does not keep real time on two cores; its
communication-constraint checks (lost cycles) are left off for that reason.

Like a libfranka motion generator, the replay commands the pose for the
time that passed: when the simulator published states the client did not
answer (it runs slower than real time here), the next command is the pose
that many cycles on, so the poses the simulator judges are the stream's
own, some skipped; the grid checker checks every one. (The simulator
extrapolates the unanswered cycles as the FCI does; see after_skip.)

Usage: franka_replay.py STREAM.json RESULT.json, where STREAM.json is a list
of [x, y, z, qx, qy, qz, qw] on the 1 ms grid. RESULT.json gets
{"ok", "cycles" (grid cycles reached), "commands", "skipped", "after_skip"
(a reflex right after unanswered states: the simulator's artefact),
"commanded", "error", "tracking_m", "tracking_rad", "wall_s"}."""
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def quat_to_matrix(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def column_major(rot, pos):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, pos
    return list(m.T.reshape(16))


def from_column_major(t):
    m = np.array(t).reshape(4, 4).T
    return m[:3, :3], m[:3, 3]


def rotation_angle(r):
    return math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))


def start_server(log_path):
    env = dict(os.environ)
    env["FR3_MJCF"] = os.environ["PMF_FR3_MJCF"]
    log = open(log_path, "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "franka_sim.run_server", "--no-gripper", "--enforce-motion-limits"],
        stdout=log, stderr=subprocess.STDOUT, env=env)
    from franka_sim.health_check import check_server

    check_server(timeout=120)
    return proc, log


def realtime():
    """SCHED_FIFO for the client where granted (root in the test's network
    namespace), as libfranka asks for: it answers every state in time."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(40))
    except (PermissionError, OSError):
        pass


def replay(poses):
    import pylibfranka as fr

    realtime()
    robot = fr.Robot("127.0.0.1", fr.RealtimeConfig.kIgnore)
    # The commands made before the motion, so that the loop answers each
    # state at once.
    r_start, p_start = from_column_major(robot.read_once().O_T_EE_c)
    r0, p0 = quat_to_matrix(poses[0][3:]), np.array(poses[0][:3])
    # The stream's tool frame mounted on the flange: its first pose is the
    # flange's start pose, so the rotation A = R_start R_0^T takes the
    # task frame into the base frame (distances and angles kept).
    a = r_start @ r0.T
    commands = []
    for pose in poses:
        rot = a @ quat_to_matrix(pose[3:])
        commands.append(fr.CartesianPose(column_major(rot, p_start + a @ (np.array(pose[:3]) - p0))))
    commands[-1].motion_finished = True
    control = robot.start_cartesian_pose_control(fr.ControllerMode.CartesianImpedance)
    control.readOnce()
    worst_m = worst_rad = 0.0
    done = skipped = 0
    skips_at = []
    k = 0
    try:
        while k < len(poses):
            cmd = commands[k]
            last = k == len(poses) - 1
            control.writeOnce(cmd)
            done += 1
            if last:
                break
            state, duration = control.readOnce()
            # As a libfranka motion generator does: the pose for the time
            # that passed (more than one cycle when the simulator, slower
            # than real time, published states the client did not answer).
            cycles = max(1, round(duration.to_sec() * 1000.0))
            if cycles > 1:
                skipped += cycles - 1
                skips_at.append(k + cycles)
            k = min(k + cycles, len(poses) - 1)
            r_meas, p_meas = from_column_major(state.O_T_EE)
            r_cmd, p_cmd = from_column_major(state.O_T_EE_c)
            worst_m = max(worst_m, float(np.linalg.norm(p_meas - p_cmd)))
            worst_rad = max(worst_rad, rotation_angle(r_meas @ r_cmd.T))
        result = {"ok": True, "error": None}
    except Exception as e:  # a reflex arrives as a ControlException
        result = {"ok": False, "error": f"{type(e).__name__}: {e}"}
    result.update({"cycles": k + 1 if result["ok"] else k, "commands": done, "skipped": skipped,
                   "tracking_m": worst_m, "tracking_rad": worst_rad})
    # A reflex within the simulator's differencing window (its jerk spans
    # three steps) of unanswered states is the client's timing, not the
    # stream's: the simulator, as the FCI does, continues the last command
    # through a missed cycle at frozen acceleration, and the client's next
    # pose, back on the stream, then differences to 4 times the stream's
    # jerk after one missed cycle, 10 times after two (computed for a stream
    # at 500 m/s^3, session 36). A client without SCHED_FIFO on a loaded
    # machine misses cycles; a real FR3 needs a real-time client.
    result["after_skip"] = not result["ok"] and any(k - 4 <= at <= k for at in skips_at)
    return result


def main():
    stream_path, result_path = sys.argv[1], sys.argv[2]
    with open(stream_path) as f:
        poses = json.load(f)
    server, log = start_server(result_path + ".server.log")
    t0 = time.monotonic()
    try:
        result = replay(poses)
    finally:
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()
    result["commanded"] = len(poses)
    result["wall_s"] = time.monotonic() - t0
    with open(result_path, "w") as f:
        json.dump(result, f)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
