"""pmf_node started the ROS way: the command line launch_ros and `ros2 run`
build (`--ros-args -r __ns:= -r __node:= --params-file F -p k:=v`), two
nodes side by side in their own namespaces with no cross talk, a remapped
output read by a reliable default-QoS subscriber (as MoveIt Servo and
Cartesian controllers subscribe), a malformed argument refused, and a
clean SIGTERM.

Both nodes start in the same instant, as a launch file starts two arms:
then Fast DDS once lost about one start in five (fixed in the patched
RustDDS, which writes the endpoints' discovery data again after the
start; docs/reliability.md); a test repeats that start with a fresh rclpy
participant each time."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import rclpy
import yaml
from conftest import call, client
from geometry_msgs.msg import PoseStamped, WrenchStamped
from pmf_helpers import ROOT, UNLIMITED, NodeProcess, abrupt_env, load_yaml, pose_to_rt, residuals, task_msg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from pmf_msgs.msg import GuidanceStatus
from pmf_msgs.srv import Solve
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters, GetParameters, GetParameterTypes, ListParameters
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock

BINARY = os.path.join(ROOT, "target", "release", "pmf_node")
PAINTING = load_yaml("painting.yaml")


def start(args, tag):
    """pmf_node with the command line `args`, its output in test/out."""
    return NodeProcess(args=args, tag=f"cli_{tag}")


@pytest.fixture(scope="module")
def arms(ros):
    """Two nodes, /left/pmf and /right/pmf, from one parameters file keyed
    `/**` (status at 20 Hz) with `-p` overriding it per node; the right
    one's target remapped to /servo/pose_cmd."""
    path = params_file("params", dict(UNLIMITED, task_file="config/tasks/painting.yaml", status_rate_hz=20.0))
    common = ["--ros-args", "-r", "__node:=pmf", "--params-file", path]
    left = start(common + ["-r", "__ns:=/left", "-p", "status_rate_hz:=5.0"], "left")
    right = start(common + ["-r", "__ns:=/right", "-r", "target_pose:=/servo/pose_cmd",
                            "-p", "status_rate_hz:=7.0", "--"], "right")
    try:
        for ns in ("left", "right"):
            ready(ros, Solve, f"/{ns}/pmf/solve")
    except AssertionError:
        left.stop()
        right.stop()
        raise
    yield {"left": left, "right": right}
    # Both stopped before either is judged.
    codes = [(name, p.stop(), p) for name, p in (("left", left), ("right", right))]
    for name, rc, p in codes:
        out = p.output()
        assert rc == 0, f"{name} exited with {rc}:\n{out[-3000:]}"
        assert " ERROR " not in out and "panicked" not in out, f"{name}'s output has an error:\n{out[-3000:]}"


class Listener:
    """An rclpy node of its own (spun in a thread) recording the messages of
    `topics` ((type, name, qos) each)."""

    def __init__(self, name, topics):
        self.node = Node(name)
        self.got = {t[1]: [] for t in topics}
        for ty, topic, qos in topics:
            self.node.create_subscription(ty, topic, lambda m, t=topic: self.got[t].append(m), qos)
        self.pub = {}
        self.executor = rclpy.executors.SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self.stop.is_set():
            self.executor.spin_once(timeout_sec=0.02)

    def publisher(self, topic):
        if topic not in self.pub:
            self.pub[topic] = self.node.create_publisher(PoseStamped, topic, qos_profile_sensor_data)
        return self.pub[topic]

    def close(self):
        self.stop.set()
        self.thread.join()
        self.executor.remove_node(self.node)
        self.node.destroy_node()


def master_pose(node, z):
    m = PoseStamped()
    m.header.frame_id = "master"
    m.header.stamp = node.get_clock().now().to_msg()
    m.pose.position.x, m.pose.position.y, m.pose.position.z = 0.9, -0.1, z
    m.pose.orientation.w = 1.0
    return m


def wait_for(cond, timeout=10.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        time.sleep(0.05)
    return False


def ready(ros, srv_type, name):
    """The client of `name`, once its server is discovered (as a user's
    script waits for it)."""
    c = client(ros, srv_type, name)
    assert c.wait_for_service(timeout_sec=30), f"{name} not available"
    return c


def test_two_nodes_and_a_client_started_in_the_same_instant_all_meet():
    """A launch file's start, eight times: an rclpy participant in a
    process of its own and, at once, two pmf nodes
    (`same_instant_probe.py`); each time both solve services become
    available to it and both nodes are in its graph, and both nodes exit
    0. Fast DDS used to lose such starts for good: it acknowledged the
    discovery data of a node's endpoints and never added them (without the
    fix this test failed in both of two runs, at its 2nd and 1st trial).
    The patched RustDDS writes that data again 1, 3 and 7 s after the
    start, so such a start is found at about 1 s (12 of 24 trials in three
    runs with the fix)."""
    import json

    path = params_file("same_instant", dict(UNLIMITED, task_file="config/tasks/painting.yaml"))
    probe = os.path.join(ROOT, "test", "same_instant_probe.py")
    after = []
    for trial in range(8):
        stem = os.path.join(ROOT, "test", "out", f"cli_same_instant_{os.getpid()}_{trial}")
        out = subprocess.run([sys.executable, probe, BINARY, path, stem], capture_output=True, text=True,
                             timeout=60, cwd=ROOT)
        assert out.returncode == 0, out.stderr[-2000:]
        got = json.loads(out.stdout.strip().splitlines()[-1])
        assert sorted(got["found"]) == ["l", "r"], f"trial {trial}: services found {got}"
        assert got["listed"] == ["/l", "/r"], f"trial {trial}: nodes in the graph {got}"
        assert got["exit"] == [0, 0], f"trial {trial}: {got}"
        after.append(max(got["found"].values()))
    print("both services found after (s):", after)


def test_each_namespace_answers_its_own_solve(ros, arms):
    for ns in ("left", "right"):
        r = call(ros, ready(ros, Solve, f"/{ns}/pmf/solve"), Solve.Request(task=task_msg(PAINTING)))
        assert r.code == 0 and r.solutions, f"/{ns}/pmf/solve: {r.message}"


def test_minus_p_beats_the_parameters_file_per_node(ros, arms):
    for ns, rate in (("left", 5.0), ("right", 7.0)):
        r = call(ros, ready(ros, GetParameters, f"/{ns}/pmf/get_parameters"),
                 GetParameters.Request(names=["status_rate_hz", "task_file"]))
        assert [v.double_value for v in r.values[:1]] == [rate], f"/{ns}/pmf status_rate_hz"
        assert r.values[1].string_value == "config/tasks/painting.yaml", f"/{ns}/pmf task_file"


def test_describe_parameters_says_what_the_table_says(ros, arms):
    """Every parameter has a description, every numeric one a range, the
    start-up ones are read-only (the table: `pmf_node --params-table`)."""
    names = call(ros, ready(ros, ListParameters, "/left/pmf/list_parameters"),
                 ListParameters.Request()).result.names
    table = subprocess.run([BINARY, "--params-table"], capture_output=True, text=True, check=True).stdout
    rows = {line.split("|")[1].strip().strip("`"): line for line in table.splitlines()[2:]}
    assert set(rows) <= set(names), set(rows) - set(names)
    mine = sorted(rows)
    described = call(ros, ready(ros, DescribeParameters, "/left/pmf/describe_parameters"),
                     DescribeParameters.Request(names=mine)).descriptors
    types = call(ros, ready(ros, GetParameterTypes, "/left/pmf/get_parameter_types"),
                 GetParameterTypes.Request(names=mine)).types
    assert [d.name for d in described] == mine
    for d, ty in zip(described, types):
        row = rows[d.name]
        assert d.description and "missing" not in d.description, d.name
        assert d.type == ty != ParameterType.PARAMETER_NOT_SET, d.name
        assert d.read_only == ("start-up only" in row), d.name
        if ty == ParameterType.PARAMETER_DOUBLE:
            assert len(d.floating_point_range) == 1, d.name
            r = d.floating_point_range[0]
            lo, hi = (float(x) for x in row.split("|")[5].strip(" []").split(","))
            assert (r.from_value, r.to_value) == (lo, hi), (d.name, r, row)
        elif ty == ParameterType.PARAMETER_INTEGER:
            assert len(d.integer_range) == 1 and d.integer_range[0].step == 1, d.name
        else:
            assert not d.floating_point_range and not d.integer_range, d.name
    by_name = {d.name: d for d in described}
    assert "enhanced" in by_name["service_mapping"].additional_constraints
    assert "Unit: Hz" in by_name["loop_rate_hz"].description


def test_diagnostics_are_named_after_the_node_at_one_hertz_with_rates(arms):
    """diagnostic_updater's conventions: every second, statuses named
    '<ns>/<node>: …' (guidance, tf, the loop's and the master input's rates
    as FrequencyStatus reports them), levels as diagnostic_msgs defines."""
    lis = Listener("pmf_diag_listener", [(DiagnosticArray, "/diagnostics", 10)])
    try:
        time.sleep(3.5)
        arrays = [a for a in lis.got["/diagnostics"] if any(s.name.startswith("left/pmf: ") for s in a.status)]
        assert 2 <= len(arrays) <= 5, f"{len(arrays)} diagnostics of /left/pmf in 3.5 s"
        last = {s.name: s for s in arrays[-1].status}
        for what in ("guidance", "tf", "loop rate", "master_pose rate"):
            assert f"left/pmf: {what}" in last, sorted(last)
        assert any(s.name.startswith("right/pmf: ") for a in lis.got["/diagnostics"] for s in a.status)
        loop = last["left/pmf: loop rate"]
        values = {kv.key: kv.value for kv in loop.values}
        assert loop.level == DiagnosticStatus.OK, (loop.message, values)
        assert abs(float(values["Actual frequency (Hz)"]) - 1000.0) < 100.0, values
        assert float(values["Target frequency (Hz)"]) == 1000.0, values
        master = last["left/pmf: master_pose rate"]
        assert master.level in (DiagnosticStatus.OK, DiagnosticStatus.WARN), master
        assert "Events since startup" in {kv.key for kv in master.values}
    finally:
        lis.close()


READER = """
import sys, rclpy
from rclpy.node import Node
from geometry_msgs.msg import PoseStamped
rclpy.init()
n = Node("pmf_stuck_reader")
n.create_subscription(PoseStamped, sys.argv[1], lambda m: None, 10)
print("ready", flush=True)
rclpy.spin(n)
"""


def test_a_reliable_reader_that_stops_does_not_hold_up_the_loop(arms):
    """A reliable default-QoS reader of the target in another process,
    frozen (SIGSTOP: it acknowledges nothing): the loop keeps its period
    and the other readers keep receiving at full rate."""
    import sys
    reader = subprocess.Popen([sys.executable, "-c", READER, "/left/target_pose"], stdout=subprocess.PIPE, text=True,
                              env=abrupt_env())
    lis = Listener("pmf_stuck_listener", [
        (PoseStamped, "/left/target_pose", qos_profile_sensor_data),
        (GuidanceStatus, "/left/guidance_status", 10),
    ])
    try:
        assert reader.stdout.readline().strip() == "ready"
        master = lis.publisher("/left/master_pose")
        assert wait_for(lambda: master.get_subscription_count() >= 1 and
                        lis.node.count_subscribers("/left/target_pose") >= 2, timeout=30)
        got = lis.got

        def stream(seconds):
            n0, t0 = len(got["/left/target_pose"]), time.monotonic()
            while time.monotonic() - t0 < seconds:
                master.publish(master_pose(lis.node, 0.7))
                time.sleep(0.002)
            time.sleep(0.2)
            return len(got["/left/target_pose"]) - n0, got["/left/guidance_status"][-1]

        live_n, live = stream(3.0)
        reader.send_signal(signal.SIGSTOP)
        frozen_n, frozen = stream(3.0)
        print(f"reliable reader live: {live_n} targets to the other reader in 3 s, loop p99 "
              f"{1e3 * live.period_p99:.3f} ms, overruns {live.overruns}; frozen: {frozen_n} targets, "
              f"p99 {1e3 * frozen.period_p99:.3f} ms, window max {1e3 * frozen.period_max:.3f} ms, "
              f"overruns {frozen.overruns}")
        # A blocked write would hold the loop for the writer's blocking
        # time (100 ms): the period and the live reader would show it.
        assert frozen.period_p99 < 0.005 and frozen.period_max < 0.05, frozen
        assert frozen_n > 0.7 * live_n, (frozen_n, live_n)
    finally:
        reader.send_signal(signal.SIGCONT)
        reader.kill()
        reader.wait()
        lis.close()


def test_each_node_guides_its_own_master_and_the_remap_moves_the_output(arms):
    """/left/master_pose → /left/target_pose only; the right node's target
    on /servo/pose_cmd, read with rclpy's default QoS (reliable, depth 10)
    beside a sensor-data reader; nothing crosses between the arms."""
    lis = Listener("pmf_cli_listener", [
        (PoseStamped, "/left/target_pose", qos_profile_sensor_data),
        (PoseStamped, "/left/target_pose_reliable", 10),
        (PoseStamped, "/right/target_pose", qos_profile_sensor_data),
        (PoseStamped, "/servo/pose_cmd", 10),
        (PoseStamped, "/target_pose", qos_profile_sensor_data),
        (WrenchStamped, "/left/guidance_wrench", 10),
        (WrenchStamped, "/left/guidance_wrench_best_effort", qos_profile_sensor_data),
    ])
    lis.node.create_subscription(WrenchStamped, "/left/guidance_wrench",
                                 lambda m: lis.got["/left/guidance_wrench_best_effort"].append(m), qos_profile_sensor_data)
    # A reliable default-QoS reader of the left target too.
    lis.node.create_subscription(PoseStamped, "/left/target_pose",
                                 lambda m: lis.got["/left/target_pose_reliable"].append(m), 10)
    try:
        left_pub, right_pub = lis.publisher("/left/master_pose"), lis.publisher("/right/master_pose")
        assert wait_for(lambda: left_pub.get_subscription_count() >= 1 and right_pub.get_subscription_count() >= 1,
                        timeout=30), "the nodes' master subscriptions were not discovered"
        assert wait_for(lambda: all(lis.node.count_publishers(t) >= 1
                                    for t in ("/left/target_pose", "/servo/pose_cmd")), timeout=30)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 2.0:
            left_pub.publish(master_pose(lis.node, 0.8))
            right_pub.publish(master_pose(lis.node, 0.5))
            time.sleep(0.002)
        time.sleep(0.3)
        got = lis.got
        for topic in ("/left/target_pose", "/left/target_pose_reliable", "/servo/pose_cmd",
                      "/left/guidance_wrench", "/left/guidance_wrench_best_effort"):
            assert len(got[topic]) > 100, f"{topic}: {len(got[topic])} targets"
        assert not got["/right/target_pose"], "the remapped target still went to /right/target_pose"
        assert not got["/target_pose"], "a target reached the root namespace"
        # Each target satisfies the task, and the two arms follow their own
        # masters: z about 0.8 on the left, 0.5 on the right (painting keeps
        # the tool free in the wall's plane, y and z).
        for topic, z in (("/left/target_pose", 0.8), ("/servo/pose_cmd", 0.5)):
            last = got[topic][-1]
            R, t = pose_to_rt(last.pose)
            assert max(residuals(PAINTING, R, t)) < 1e-9, topic
            assert abs(last.pose.position.z - z) < 0.05, f"{topic}: z {last.pose.position.z}, master {z}"
    finally:
        lis.close()


def params_file(tag, params):
    path = os.path.join(ROOT, "test", "out", f"cli_{tag}_{os.getpid()}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump({"/**": {"ros__parameters": params}}, f)
    return path


def stamp_s(header):
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def test_use_sim_time_stamps_what_the_node_writes_from_clock():
    """With use_sim_time, status says it waits for /clock; once /clock runs
    at t = 1000 s, targets and wrenches of an unstamped master and the
    status carry stamps near 1000 s, while the loop keeps its period."""
    path = params_file("sim", dict(UNLIMITED, task_file="config/tasks/painting.yaml", status_rate_hz=20.0))
    node = start(["--ros-args", "-r", "__node:=pmf", "-r", "__ns:=/sim",
                                 "--params-file", path, "-p", "use_sim_time:=true"], "sim")
    lis = Listener("pmf_sim_listener", [
        (PoseStamped, "/sim/target_pose", qos_profile_sensor_data),
        (WrenchStamped, "/sim/guidance_wrench", qos_profile_sensor_data),
        (GuidanceStatus, "/sim/guidance_status", 10),
    ])
    try:
        got = lis.got
        assert wait_for(lambda: got["/sim/guidance_status"], timeout=30), "no status"
        assert "no /clock" in got["/sim/guidance_status"][-1].state_text, got["/sim/guidance_status"][-1]
        clock = lis.node.create_publisher(Clock, "/clock", 10)
        master = lis.publisher("/sim/master_pose")
        assert wait_for(lambda: master.get_subscription_count() >= 1 and clock.get_subscription_count() >= 1,
                        timeout=30)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 2.0:
            sim = 1000.0 + (time.monotonic() - t0)
            c = Clock()
            c.clock.sec, c.clock.nanosec = int(sim), int((sim % 1) * 1e9)
            clock.publish(c)
            m = master_pose(lis.node, 0.6)
            m.header.stamp.sec, m.header.stamp.nanosec = 0, 0
            master.publish(m)
            time.sleep(0.002)
        time.sleep(0.3)
        for topic in ("/sim/target_pose", "/sim/guidance_wrench", "/sim/guidance_status"):
            assert got[topic], f"nothing on {topic}"
            t = stamp_s(got[topic][-1].header)
            assert 1000.0 < t < 1005.0, f"{topic}: stamp {t}"
        last = got["/sim/guidance_status"][-1]
        assert "no /clock" not in last.state_text, last.state_text
        assert 0 < last.period_p99 < 0.01, last
    finally:
        lis.close()
        rc = node.stop()
    out = node.output()
    assert rc == 0 and " ERROR " not in out, out[-3000:]


def test_qos_overrides_are_honoured_where_the_streams_are_made(ros):
    """rclcpp's QoS override parameters: the target made best effort, the
    master subscription reliable; shown read-only by the parameter services;
    a bad one refused by name."""
    path = params_file("qos", dict(UNLIMITED, task_file="config/tasks/painting.yaml"))
    args = ["--ros-args", "-r", "__node:=pmf", "-r", "__ns:=/qos", "--params-file", path,
            "-p", "qos_overrides./qos/target_pose.publisher.reliability:=best_effort",
            "-p", "qos_overrides./qos/master_pose.subscription.reliability:=reliable"]
    node = start(args, "qos")
    lis = Listener("pmf_qos_listener", [
        (PoseStamped, "/qos/target_pose", qos_profile_sensor_data),
        (PoseStamped, "/qos/target_pose_reliable", 10),
    ])
    lis.node.create_subscription(PoseStamped, "/qos/target_pose",
                                 lambda m: lis.got["/qos/target_pose_reliable"].append(m), 10)
    try:
        r = call(ros, ready(ros, GetParameters, "/qos/pmf/get_parameters"),
                 GetParameters.Request(names=["qos_overrides./qos/target_pose.publisher.reliability"]))
        assert r.values[0].string_value == "best_effort", r.values
        d = call(ros, ready(ros, DescribeParameters, "/qos/pmf/describe_parameters"),
                 DescribeParameters.Request(names=["qos_overrides./qos/target_pose.publisher.reliability"]))
        assert d.descriptors[0].read_only
        # A best-effort writer to a reliable reader: this reliable master
        # subscription would not match one; a reliable writer it does.
        reliable_master = lis.node.create_publisher(PoseStamped, "/qos/master_pose", 10)
        assert wait_for(lambda: reliable_master.get_subscription_count() >= 1, timeout=30)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.5:
            reliable_master.publish(master_pose(lis.node, 0.7))
            time.sleep(0.002)
        time.sleep(0.3)
        assert len(lis.got["/qos/target_pose"]) > 100, len(lis.got["/qos/target_pose"])
        assert not lis.got["/qos/target_pose_reliable"], "a reliable reader matched a best-effort writer"
    finally:
        lis.close()
        rc = node.stop()
    out = node.output()
    assert rc == 0 and " ERROR " not in out, out[-3000:]
    bad = subprocess.run([BINARY, "--ros-args", "-p", "qos_overrides./t.publisher.reliability:=sometimes"],
                         cwd=ROOT, capture_output=True, text=True, timeout=20)
    assert bad.returncode == 1 and "qos_overrides./t.publisher.reliability" in bad.stderr, bad.stderr


@pytest.mark.parametrize("log_args, expect_info, expect_any", [
    ([], True, True),
    (["--log-level", "warn"], False, True),
    (["--log-level", "pmf_log:=warn"], False, True),
    (["--disable-stdout-logs"], False, False),
])
def test_log_levels_and_outputs_follow_the_ros_arguments(log_args, expect_info, expect_any):
    """`--log-level` (global and for the node's logger) and
    `--disable-stdout-logs` as rcl takes them; a task file that does not
    exist makes a warning to look for."""
    args = ["--ros-args", "-r", "__node:=pmf_log", "-r", "__ns:=/logs", "-p", "task_file:=/nonexistent.yaml"] + log_args
    node = start(args, "log")
    time.sleep(2.0)
    rc = node.stop()
    out = node.output()
    assert rc == 0, out
    assert (" INFO " in out) == expect_info, out
    assert ("/nonexistent.yaml" in out) == expect_any, out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_sigint_and_sigterm_stop_cleanly(sig):
    node = start(["--ros-args", "-r", "__ns:=/stops"], f"stop{int(sig)}")
    time.sleep(2.0)
    rc = node.stop(sig)
    out = node.output()
    assert rc == 0 and "shutting down" in out, out
    assert " ERROR " not in out and "panicked" not in out, out


@pytest.mark.parametrize("args, named", [
    (["--ros-args", "--bogus-flag"], "--bogus-flag"),
    (["--ros-args", "-r", "__ns:=left"], "__ns:=left"),
    (["--ros-args", "-r", "no_assignment"], "no_assignment"),
    (["--ros-args", "-p", "loop_rate_hz"], "loop_rate_hz"),
    (["--ros-args", "--log-level", "loud"], "loud"),
    (["--ros-args", "--enclave", "/secure"], "--enclave"),
])
def test_a_malformed_ros_argument_exits_2_naming_it(args, named):
    r = subprocess.run([BINARY] + args, cwd=ROOT, capture_output=True, text=True, timeout=20)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert named in r.stderr, r.stderr
    assert "panicked" not in r.stderr


def test_a_bad_minus_p_value_names_the_parameter():
    r = subprocess.run([BINARY, "--ros-args", "-p", "loop_rate_hz:=-5.0"], cwd=ROOT,
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 1 and "loop_rate_hz" in r.stderr, (r.returncode, r.stderr)


# -- launch/pmf.launch.py, as launch_ros would run it ------------------------
# launch, launch_ros and ament_index_python are not installable here. These
# stand-ins record what the launch file declares; `launch_command` then
# builds the command line Jazzy's launch_ros Node action builds from it
# (launch_ros/actions/node.py): the executable, '--ros-args', '-r
# __node:=NAME', '--params-file F' for each `parameters` entry in order (a
# dict becomes a temporary file keyed '/**'), '-r from:=to' for each
# remapping, and last '-r __ns:=/NS' when a namespace is set.

LAUNCH_FILE = os.path.join(ROOT, "src", "node", "launch", "pmf.launch.py")


class _Config:
    def __init__(self, name):
        self.name = name


class _Declared:
    def __init__(self, name, default_value="", description=""):
        self.name, self.default = name, default_value


class _Node:
    def __init__(self, **kw):
        self.kw = kw


class _Value:
    def __init__(self, value, value_type=None):
        self.value, self.value_type = value, value_type


def _stand_ins(share):
    import sys
    import types
    mods = {}
    for name in ("launch", "launch.actions", "launch.substitutions", "launch_ros", "launch_ros.actions",
                 "launch_ros.parameter_descriptions", "ament_index_python", "ament_index_python.packages"):
        mods[name] = types.ModuleType(name)
    mods["launch"].LaunchDescription = lambda entities: entities
    mods["launch.actions"].DeclareLaunchArgument = _Declared
    mods["launch.substitutions"].LaunchConfiguration = _Config
    mods["launch_ros.actions"].Node = _Node
    mods["launch_ros.parameter_descriptions"].ParameterValue = _Value
    mods["ament_index_python.packages"].get_package_share_directory = lambda pkg: os.path.join(share, pkg)
    saved = {k: sys.modules.get(k) for k in mods}
    sys.modules.update(mods)
    return saved


def launch_command(share, overrides):
    """The pmf_node command line for launch/pmf.launch.py with the launch
    arguments `overrides` (the rest at their defaults)."""
    import runpy
    import sys
    saved = _stand_ins(share)
    try:
        entities = runpy.run_path(LAUNCH_FILE)["generate_launch_description"]()
    finally:
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v
    configs = {e.name: e.default for e in entities if isinstance(e, _Declared)}
    unknown = set(overrides) - set(configs)
    assert not unknown, f"not launch arguments: {unknown}"
    configs.update(overrides)

    def value(x):
        if isinstance(x, _Config):
            return configs[x.name]
        if isinstance(x, _Value):
            v = value(x.value)
            return yaml.safe_load(v) if x.value_type is bool else v
        return x

    (node,) = [e for e in entities if isinstance(e, _Node)]
    kw = node.kw
    assert (kw["package"], kw["executable"]) == ("pmf_node", "pmf_node")
    cmd = [BINARY, "--ros-args", "-r", f"__node:={value(kw['name'])}"]
    for i, p in enumerate(kw.get("parameters", [])):
        if isinstance(p, dict):
            path = os.path.join(share, f"launch_params_{os.getpid()}_{i}")
            with open(path, "w") as f:
                yaml.dump({"/**": {"ros__parameters": {k: value(v) for k, v in p.items()}}}, f)
            p = path
        cmd += ["--params-file", value(p)]
    for k, v in kw.get("remappings", []):
        cmd += ["-r", f"{value(k)}:={value(v)}"]
    ns = value(kw.get("namespace", ""))
    if ns:
        cmd += ["-r", f"__ns:={ns if ns.startswith('/') else '/' + ns}"]
    return cmd


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """share/pmf_node as colcon-ros-cargo installs it (Cargo.toml
    [package.metadata.ros]: launch/ and config/)."""
    share = tmp_path_factory.mktemp("install") / "share"
    (share / "pmf_node").mkdir(parents=True)
    for d in ("launch", "config"):
        os.symlink(os.path.realpath(os.path.join(ROOT, "src", "node", d)), share / "pmf_node" / d)
    return str(share)


def test_the_launch_files_command_line_starts_the_node(ros, installed):
    cmd = launch_command(installed, {"namespace": "arm", "name": "pmf_launched",
                                     "target_pose": "/servo/launched_cmd"})
    assert cmd[1:4] == ["--ros-args", "-r", "__node:=pmf_launched"] and cmd[-2:] == ["-r", "__ns:=/arm"], cmd
    node = start(cmd[1:], "launched")
    try:
        r = call(ros, ready(ros, GetParameters, "/arm/pmf_launched/get_parameters"),
                 GetParameters.Request(names=["task_file", "loop_rate_hz"]))
        task_file = os.path.join(installed, "pmf_node", "config", "tasks", "painting.yaml")
        assert r.values[0].string_value == task_file, r.values[0].string_value
        assert r.values[1].double_value == 1000.0
        r = call(ros, ready(ros, Solve, "/arm/pmf_launched/solve"), Solve.Request(task=task_msg(PAINTING)))
        assert r.code == 0, r.message
        topics = dict(ros.get_topic_names_and_types())
        assert wait_for(lambda: "/servo/launched_cmd" in dict(ros.get_topic_names_and_types())), topics
        assert "/arm/master_pose" in dict(ros.get_topic_names_and_types())
    finally:
        rc = node.stop()
    out = node.output()
    assert rc == 0 and " ERROR " not in out, out[-3000:]
    assert "task 'painting' active" in out, out[-3000:]
