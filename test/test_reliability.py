"""Reliability through ROS: bad messages and requests, load, faults. After
each, the node must still answer correct requests. Figures measured here are
printed and written to test/out/reliability.json (reports, not asserts,
except the stated bounds)."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import call, client, parameter, running_node, set_parameters
from geometry_msgs.msg import PoseStamped
import pmf_helpers
from pmf_helpers import ROOT, Figures, NodeProcess, abrupt_env, load_yaml, pose_to_rt, residuals, task_msg
from pmf_msgs.msg import GuidanceStatus
from pmf_msgs.srv import SetTask, Solve
from pmf_operator import Operator, wobbly

record = Figures("reliability.json").record
# A tick may be late, never starved: the node's own largest loop period
# (GuidanceStatus.period_max, per status window) must stay below this under
# solve load. Jitter itself is reported, not asserted: on this 2-core VM,
# gaps of 10–80 ms were seen with and without load, with the loop body
# itself under 0.1 ms (the whole VM is descheduled), so the bound is set to
# catch starvation by service work, not scheduling noise.
MAX_TICK_GAP_S = 0.25


@pytest.fixture(scope="module")
def pmf_node():
    """The default node, but its target follows the projection at once and
    joins wherever the wall goes (the motion limits and the join rules are
    tested in test_target_stream.py; here the inputs' robustness is)."""
    yield from running_node(pmf_helpers.UNLIMITED)


@pytest.fixture(scope="module")
def solve_client(ros, pmf_node):
    c = ros.create_client(Solve, "/pmf_node/solve")
    assert c.wait_for_service(timeout_sec=20)
    return c


def still_serving(ros, solve_client):
    r = call(ros, solve_client, Solve.Request(task=task_msg(load_yaml("assembly_d.yaml"))))
    assert r.code == Solve.Response.OK and len(r.solutions) == 1


def publish_raw(op, pos, quat, frame="master", n=50):
    for _ in range(n):
        m = PoseStamped()
        m.header.frame_id = frame
        m.header.stamp = op.node.get_clock().now().to_msg()
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w) = quat
        op.pub.publish(m)
        time.sleep(0.001)


def test_nan_and_non_unit_master_poses_are_dropped_counted_and_held(ros, op, solve_client, pmf_node):
    op.stream(0.5, wobbly)
    before = op.last_status().dropped_inputs
    op.clear()
    publish_raw(op, (float("nan"), 0.0, 0.0), (0.0, 0.7071068, 0.0, 0.7071068))
    publish_raw(op, (0.6, 0.0, 0.3), (0.0, 2.0, 0.0, 1.0))
    publish_raw(op, (0.6, 0.0, 0.3), (0.0, 0.0, 0.0, 0.0))
    publish_raw(op, (float("inf"), 0.0, 0.3), (0.0, 0.0, 0.0, 1.0))
    time.sleep(0.5)
    s = op.last_status()
    assert s.dropped_inputs >= before + 150, (before, s.dropped_inputs)
    assert s.state == GuidanceStatus.STALE_INPUT, s.state_text
    with op.lock:
        held = [t.pose for _, t in op.targets[-20:]]
        forces = [w.wrench.force for _, w in op.wrenches[-10:]]
    assert held and all(h == held[0] for h in held), "the last good target is held"
    R, t = pose_to_rt(held[0])
    assert max(residuals(load_yaml("painting.yaml"), R, t)) < 1e-9
    assert forces and all(f.x == 0.0 and f.y == 0.0 and f.z == 0.0 for f in forces), "wrench ramped to zero"
    assert pmf_node.alive()
    still_serving(ros, solve_client)


def set_param(ros, name, value):
    [r] = set_parameters(ros, parameter(name, value))
    assert r.successful, r.reason


def test_master_poses_in_the_wrong_frame_are_dropped(ros, op, solve_client):
    set_param(ros, "master_frame_id", "master")
    try:
        op.stream(0.3, wobbly)
        before = op.last_status().dropped_inputs
        publish_raw(op, (0.6, 0.0, 0.3), (0.0, 0.7071068, 0.0, 0.7071068), frame="camera", n=100)
        time.sleep(0.4)
        s = op.last_status()
        assert s.dropped_inputs >= before + 100
        assert s.state == GuidanceStatus.STALE_INPUT
    finally:
        set_param(ros, "master_frame_id", "")
    still_serving(ros, solve_client)


def test_the_wrench_is_stamped_in_the_master_frame(ros, op, solve_client):
    """With master_frame_id set, accepted master poses are in that frame and
    the wrench says so in its header; unset, the wrench is in 'master'."""
    set_param(ros, "master_frame_id", "haptic_base")
    try:
        publish_raw(op, (0.6, 0.0, 0.3), (0.0, 0.7071068, 0.0, 0.7071068), frame="haptic_base", n=100)
        op.clear()
        publish_raw(op, (0.6, 0.0, 0.3), (0.0, 0.7071068, 0.0, 0.7071068), frame="haptic_base", n=200)
        time.sleep(0.1)
        with op.lock:
            frames = {w.header.frame_id for _, w in op.wrenches}
        assert frames == {"haptic_base"}, frames
    finally:
        set_param(ros, "master_frame_id", "")
    op.stream(0.3, wobbly)
    op.clear()
    op.stream(0.3, wobbly)
    with op.lock:
        frames = {w.header.frame_id for _, w in op.wrenches}
    assert frames == {"master"}, frames
    still_serving(ros, solve_client)


def test_fixed_pose_for_an_unknown_object_is_ignored_and_counted(ros, op, solve_client):
    op.stream(0.3, wobbly)
    before = op.last_status().dropped_inputs
    m = PoseStamped()
    m.header.frame_id = "no_such_object"
    m.pose.position.x = 5.0
    m.pose.orientation.w = 1.0
    op.fixed_pub.publish(m)
    time.sleep(0.3)
    op.clear()
    op.stream(0.5, wobbly)
    with op.lock:
        xs = [t.pose.position.x for _, t in op.targets[-50:]]
    assert xs and all(abs(x - 0.8) < 1e-9 for x in xs), "targets unchanged"
    assert op.last_status().dropped_inputs >= before + 1
    still_serving(ros, solve_client)


def test_incompatible_set_task_while_guiding_stops_guidance_cleanly(ros, op, solve_client):
    st = client(ros, SetTask, "/pmf_node/set_task")
    assert st.wait_for_service(timeout_sec=10)
    op.stream(0.3, wobbly)
    try:
        r = call(ros, st, SetTask.Request(task=task_msg(load_yaml("incompatible.yaml"))))
        assert r.code == SetTask.Response.INCOMPATIBLE and "guidance stopped" in r.message
        time.sleep(0.3)  # let targets already in flight arrive
        op.clear()
        op.stream(0.5, wobbly)
        s = op.wait_status(GuidanceStatus.INCOMPATIBLE)
        assert s.state == GuidanceStatus.INCOMPATIBLE and "incompatible" in s.state_text
        with op.lock:
            forces = [w.wrench.force for _, w in op.wrenches[-50:]]
            n_targets = len(op.targets)
        assert forces and all(f.x == 0 and f.y == 0 and f.z == 0 for f in forces)
        assert n_targets == 0, "no target from an incompatible task"
        # An invalid request leaves the state as it was (still incompatible).
        bad = task_msg(load_yaml("painting.yaml"))
        bad.constraints[0].relation = 9
        r = call(ros, st, SetTask.Request(task=bad))
        assert r.code == SetTask.Response.INVALID_REQUEST
        assert op.wait_status(GuidanceStatus.INCOMPATIBLE).state == GuidanceStatus.INCOMPATIBLE
    finally:
        # A good task brings guidance back.
        r = call(ros, st, SetTask.Request(task=task_msg(load_yaml("painting.yaml"))))
        assert r.code == SetTask.Response.OK
    assert GuidanceStatus.GUIDING in op.states_while_streaming(0.5, wobbly)


def test_huge_requests_are_refused_with_the_limit_named(ros, solve_client):
    t = task_msg(load_yaml("painting.yaml"))
    t.constraints = [t.constraints[0]] * 300
    r = call(ros, solve_client, Solve.Request(task=t))
    assert r.code == Solve.Response.INVALID_REQUEST and "task.constraints" in r.message and "64" in r.message
    t = task_msg(load_yaml("painting.yaml"))
    e = t.fixed_elements[0]
    for i in range(2000):
        t.fixed_elements.append(type(e)(id=f"x{i}", object_id=e.object_id, kind=e.kind, position=e.position,
                                        direction=e.direction))
    r = call(ros, solve_client, Solve.Request(task=t))
    assert r.code == Solve.Response.INVALID_REQUEST and "256" in r.message
    # Too many branches: 13 either/either plane–plane distances.
    y = load_yaml("painting.yaml")
    y["constraints"] = y["constraints"] * 7
    for c in y["constraints"]:
        c["sense"] = "either"
        c["side"] = "either"
    r = call(ros, solve_client, Solve.Request(task=task_msg(y)))
    assert r.code == Solve.Response.INVALID_REQUEST and "branches" in r.message
    still_serving(ros, solve_client)


def test_long_names_are_refused_with_the_field_named(ros, solve_client):
    """Every id and name has a limit (256 bytes): a 1 MB task name or element
    id is refused with the field named, and nothing of it is echoed."""
    t = task_msg(load_yaml("painting.yaml"))
    t.name = "n" * 1_000_000
    r = call(ros, solve_client, Solve.Request(task=t))
    assert r.code == Solve.Response.INVALID_REQUEST and "task.name" in r.message and "256" in r.message
    assert len(r.message) < 1000
    t = task_msg(load_yaml("painting.yaml"))
    t.fixed_elements[0].id = "e" * 300
    t.constraints[0].fixed_element = t.fixed_elements[0].id
    r = call(ros, solve_client, Solve.Request(task=t))
    assert r.code == Solve.Response.INVALID_REQUEST and "task.fixed_elements[0].id" in r.message
    still_serving(ros, solve_client)


@pytest.mark.parametrize("topic", ["fixed", "master"])
def test_poses_with_long_frame_ids_are_dropped_and_counted(ros, op, solve_client, topic):
    """Fixed-object poses (reliable) and master poses (best effort) whose
    frame id exceeds 256 bytes are dropped and counted; 256 bytes pass."""
    op.stream(0.3, wobbly)
    pub = op.fixed_pub if topic == "fixed" else op.pub
    for length, dropped in [(300, True), (1000, True)] + ([(256, False)] if topic == "master" else []):
        before = op.last_status().dropped_inputs
        m = PoseStamped()
        m.header.frame_id = "o" * length
        m.pose.orientation.w = 1.0
        for _ in range(5):
            pub.publish(m)
            time.sleep(0.02)
        time.sleep(0.4)
        s = op.last_status()
        if dropped:
            assert s.dropped_inputs >= before + 1, (length, before, s.dropped_inputs)
        else:
            assert s.dropped_inputs == before, (length, before, s.dropped_inputs)
        assert len(s.state_text) < 300
    still_serving(ros, solve_client)


LOAD_CLIENT = r'''
import sys, time, json, rclpy
sys.path.insert(0, "test")
from pmf_helpers import load_yaml, task_msg
from pmf_msgs.srv import Solve
rclpy.init()
n = rclpy.create_node("load_client_" + sys.argv[1])
c = n.create_client(Solve, "/pmf_node/solve")
c.wait_for_service(timeout_sec=20)
req = Solve.Request(task=task_msg(load_yaml("thirty_two.yaml")))
# Warm-up: a new client's first reply can be lost while DDS matches the
# reply reader (as in conftest.call); the timed loop starts after one reply.
for _ in range(5):
    f = c.call_async(req)
    rclpy.spin_until_future_complete(n, f, timeout_sec=2)
    if f.done():
        break
lat, t_end, wrong, lost = [], time.monotonic() + float(sys.argv[2]), 0, 0
while time.monotonic() < t_end:
    t0 = time.monotonic()
    f = c.call_async(req)
    rclpy.spin_until_future_complete(n, f, timeout_sec=5)
    if not f.done():
        lost += 1
    elif f.result().code == 0 and len(f.result().solutions) == 32:
        lat.append(time.monotonic() - t0)
    else:
        wrong += 1
print(json.dumps({"ok": len(lat), "wrong": wrong, "lost": lost, "lat": lat}), flush=True)
# Without rclpy's teardown, which can spin for good in Fast DDS
# (test_concurrency.py's LOAD_CLIENT).
import os
os._exit(0)
'''


def loop_figures(statuses):
    ms = [m for _, m in statuses if m.state == GuidanceStatus.GUIDING]
    if not ms:
        return None
    last = ms[-1]
    return {"period_p50_us": round(last.period_p50 * 1e6, 1), "period_p99_us": round(last.period_p99 * 1e6, 1),
            "period_max_us": round(max(m.period_max for m in ms) * 1e6, 1), "overruns": last.overruns,
            "ticks": last.ticks}


def test_loop_keeps_its_rate_under_solve_load(ros, op):
    seconds = 5.0
    # Without load.
    op.clear()
    op.stream(seconds, wobbly)
    with op.lock:
        quiet = loop_figures(list(op.statuses))
    # With load: two client processes calling solve as fast as they can.
    env = pmf_helpers.abrupt_env()
    procs = [subprocess.Popen([sys.executable, "-c", LOAD_CLIENT, str(i), str(seconds)], cwd=ROOT,
                              stdout=subprocess.PIPE, env=env) for i in range(2)]
    time.sleep(1.0)  # let them discover the service
    op.clear()
    op.stream(seconds, wobbly)
    outs = [json.loads(p.communicate(timeout=60)[0].decode().strip().splitlines()[-1]) for p in procs]
    with op.lock:
        loaded = loop_figures(list(op.statuses))
        gaps = [m.period_max for _, m in op.statuses]
    lat = sorted(x for o in outs for x in o["lat"])
    ok = sum(o["ok"] for o in outs)
    record("load", {
        "solve_clients": 2, "seconds": seconds, "solves_ok": ok,
        "solves_wrong": sum(o["wrong"] for o in outs), "replies_lost": sum(o["lost"] for o in outs),
        "solve_throughput_per_s": round(ok / seconds, 1),
        "solve_latency_p50_ms": round(1e3 * float(np.percentile(lat, 50)), 2) if lat else None,
        "solve_latency_p99_ms": round(1e3 * float(np.percentile(lat, 99)), 2) if lat else None,
        "loop_without_load": quiet, "loop_with_load": loaded,
    })
    assert ok > 0 and sum(o["wrong"] for o in outs) == 0 and sum(o["lost"] for o in outs) == 0
    assert gaps and max(gaps) < MAX_TICK_GAP_S, f"a tick gap of {max(gaps)} s under load"


def test_master_publisher_dies_and_comes_back(ros, op):
    from rclpy.qos import qos_profile_sensor_data
    op.stream(0.3, wobbly)
    # The operator's publisher goes away entirely.
    op.destroy(op.pub)
    try:
        s = op.wait_status(GuidanceStatus.STALE_INPUT)
        assert s.state == GuidanceStatus.STALE_INPUT
    finally:
        op.pub = op.node.create_publisher(PoseStamped, "master_pose", qos_profile_sensor_data)
    time.sleep(0.5)
    assert GuidanceStatus.GUIDING in op.states_while_streaming(0.7, wobbly)


def test_fixed_pose_stream_stopping_keeps_the_last_pose(ros, op):
    m = PoseStamped()
    m.header.frame_id = "wall"
    m.pose.position.x = 1.05
    m.pose.orientation.w = 1.0
    for _ in range(20):
        op.fixed_pub.publish(m)
        time.sleep(0.01)
    time.sleep(1.0)  # the stream has stopped
    op.clear()
    op.stream(0.5, wobbly)
    with op.lock:
        xs = [t.pose.position.x for _, t in op.targets[-50:]]
    assert xs and all(abs(x - 0.85) < 1e-9 for x in xs)
    m.pose.position.x = 1.0
    op.fixed_pub.publish(m)
    time.sleep(0.3)


# The node's writers' reliable send window (RustDDS's default resource
# limit): unacknowledged samples before a writer must wait or give way.
WINDOW = 8192


def test_a_stopped_reliable_target_reader_does_not_stop_the_stream_for_the_others(ros, op, solve_client):
    """A reliable /target_pose reader whose process stops (SIGSTOP: a frozen
    rviz, a paused recorder) acknowledges nothing until its lease ends (20 s
    for Fast DDS). Once it is a send window (8192 samples, 8 s at 1 kHz)
    behind, the node's writer drops its oldest sample for each new one, as
    DDS KEEP_LAST does: the other readers, reliable or best effort, go on
    receiving every target. (Before, every new target was refused from then
    on: no reader got one for the rest of the freeze.)"""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    code = ("import rclpy; from rclpy.qos import QoSProfile, ReliabilityPolicy; "
            "from geometry_msgs.msg import PoseStamped; rclpy.init(); n = rclpy.create_node('frozen_reader'); "
            "n.create_subscription(PoseStamped, 'target_pose', lambda m: None, "
            "QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)); rclpy.spin(n)")
    arrivals = []
    healthy = op.node.create_subscription(PoseStamped, "target_pose", lambda m: arrivals.append(time.monotonic()),
                                          QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    frozen = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT)
    try:
        t0 = time.monotonic()
        while op.node.count_subscribers("/target_pose") < 3:
            assert time.monotonic() - t0 < 20, "the frozen reader never matched"
            time.sleep(0.1)
        op.stream(1.0, wobbly)
        frozen.send_signal(signal.SIGSTOP)
        stopped = time.monotonic()
        op.clear()
        # Every target from now on is one the stopped reader has not
        # acknowledged: streamed until the reliable reader here has 1000
        # more than the window, inside the lease (18 s at most).
        def since_stop():
            return sum(1 for t in arrivals if t >= stopped)

        while since_stop() < WINDOW + 1000 and time.monotonic() - stopped < 18.0:
            op.stream(0.5, wobbly)
        end = time.monotonic()
        with op.lock:
            best_effort = [t for t, _ in op.targets]
        for name, ts in (("reliable", arrivals), ("best effort", best_effort)):
            ts = [t for t in ts if stopped <= t <= end]
            # (To the end too: a stream that stops leaves its last gap open.)
            gaps = [b - a for a, b in zip([stopped] + ts, ts + [end])]
            record(f"frozen_reader_{name.replace(' ', '_')}_largest_gap_s", max(gaps))
            print(f"{name} reader beside the stopped one: {len(ts)} targets in {end - stopped:.1f} s "
                  f"(the window: {WINDOW}), largest gap {max(gaps):.3f} s")
            assert max(gaps) < 1.0, (name, len(ts), max(gaps))
        assert sum(1 for t in arrivals if stopped <= t <= end) >= WINDOW + 1000, "the window was not passed"
    finally:
        frozen.send_signal(signal.SIGCONT)
        frozen.kill()
        frozen.wait()
        op.destroy(healthy)
    still_serving(ros, solve_client)


def test_client_disappearing_mid_request(ros, solve_client):
    code = ("import sys, rclpy; sys.path.insert(0, 'test'); from pmf_helpers import load_yaml, task_msg; "
            "from pmf_msgs.srv import Solve; rclpy.init(); n = rclpy.create_node('vanishing'); "
            "c = n.create_client(Solve, '/pmf_node/solve'); c.wait_for_service(timeout_sec=20); "
            "c.call_async(Solve.Request(task=task_msg(load_yaml('thirty_two.yaml')))); "
            "import os; os._exit(0)")
    for _ in range(3):
        subprocess.run([sys.executable, "-c", code], cwd=ROOT, timeout=60, env=abrupt_env())
    still_serving(ros, solve_client)


def test_sigterm_mid_guidance_and_restart_with_the_same_task_file(ros):
    """A second node of its own: killed with SIGTERM while guiding, then
    restarted with the same task_file: it comes back guiding."""
    node = NodeProcess(name="pmf_restart")
    o = Operator()
    try:
        for attempt in range(2):
            t0 = time.monotonic()
            while o.node.count_publishers("/target_pose") < 2 and time.monotonic() - t0 < 20:
                time.sleep(0.05)
            o.clear()
            o.stream(0.8, wobbly)
            with o.lock:
                tasks = {m.task_name for _, m in o.statuses if m.state == GuidanceStatus.GUIDING}
            assert "painting" in tasks, f"attempt {attempt}: {tasks}\n{node.output()[-2000:]}"
            rc = node.stop()
            assert rc == 0, f"SIGTERM exit code {rc}"
            assert "SIGTERM: shutting down" in open(node.log_path).read()
            if attempt == 0:
                node = NodeProcess(name="pmf_restart")
    finally:
        o.close()
        if node.alive():
            node.stop()
