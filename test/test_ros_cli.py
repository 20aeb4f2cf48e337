"""pmf_node started the ROS way: the command line launch_ros and `ros2 run`
build (`--ros-args -r __ns:= -r __node:= --params-file F -p k:=v`), two
nodes side by side in their own namespaces with no cross talk, a remapped
output read by a reliable default-QoS subscriber (as MoveIt Servo and
Cartesian controllers subscribe), a malformed argument refused, and a
clean SIGTERM.

Open: started in the same instant, one of two nodes is sometimes (about
one run in two) never discovered by rclpy within 30 s; started one after
the other they always are. The fixture starts them one after the other
until that is understood."""

import os
import signal
import subprocess
import threading
import time

import pytest
import rclpy
import yaml
from conftest import call, client
from geometry_msgs.msg import PoseStamped
from pmf_helpers import ROOT, UNLIMITED, load_yaml, pose_to_rt, residuals, task_msg
from pmf_msgs.srv import Solve
from rcl_interfaces.srv import GetParameters
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

BINARY = os.path.join(ROOT, "target", "release", "pmf_node")
PAINTING = load_yaml("painting.yaml")


def start(args, tag):
    """pmf_node with `args`, its output in test/out/<tag>.log."""
    out_dir = os.path.join(ROOT, "test", "out")
    os.makedirs(out_dir, exist_ok=True)
    log_path = os.path.join(out_dir, f"cli_{tag}_{os.getpid()}.log")
    log = open(log_path, "w")
    proc = subprocess.Popen([BINARY] + args, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    return proc, log, log_path


def stop(proc, log):
    proc.send_signal(signal.SIGTERM)
    try:
        rc = proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = proc.wait()
    log.close()
    return rc


@pytest.fixture(scope="module")
def arms(ros):
    """Two nodes, /left/pmf and /right/pmf, from one parameters file keyed
    `/**` (status at 20 Hz) with `-p` overriding it per node; the right
    one's target remapped to /servo/pose_cmd."""
    params = {"/**": {"ros__parameters": dict(UNLIMITED, task_file="config/tasks/painting.yaml",
                                               status_rate_hz=20.0)}}
    path = os.path.join(ROOT, "test", "out", f"cli_params_{os.getpid()}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    common = ["--ros-args", "-r", "__node:=pmf", "--params-file", path]
    left = start(common + ["-r", "__ns:=/left", "-p", "status_rate_hz:=5.0"], "left")
    # One after the other: two RustDDS participants started in the same
    # instant are sometimes not both discovered by Fast DDS (open, see the
    # module doc).
    ready(ros, Solve, "/left/pmf/solve")
    right = start(common + ["-r", "__ns:=/right", "-r", "target_pose:=/servo/pose_cmd",
                            "-p", "status_rate_hz:=7.0", "--"], "right")
    time.sleep(0.5)
    yield {"left": left, "right": right}
    for name, (proc, log, log_path) in (("left", left), ("right", right)):
        rc = stop(proc, log)
        out = open(log_path).read()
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
    ])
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
        for topic in ("/left/target_pose", "/left/target_pose_reliable", "/servo/pose_cmd"):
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
