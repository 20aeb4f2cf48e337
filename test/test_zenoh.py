"""The node over Zenoh (RMW_IMPLEMENTATION=rmw_zenoh_cpp), against a raw
rmw_zenoh peer (zenoh_peer.py: eclipse-zenoh, the key expressions,
attachments and liveliness tokens of rmw_zenoh's design document, CDR from
rclpy.serialization, type hashes from rosidl's type descriptions) through a
router-mode session on rmw_zenoh's default endpoint, tcp/localhost:7447,
which the node reaches with its default configuration. Checked like the DDS
tests: the graph, solve and set_task answers pose by pose, master poses at
1 kHz in and targets on the task's subspace, wrenches, status and TF out,
/rosout, parameters, and the follow_sequence action's goal protocol.
Figures go to test/out/zenoh.json."""
import copy
import json
import os
import shutil
import subprocess
import sys
import threading
import time
import uuid

import pytest
import zenoh_peer
from action_msgs.msg import GoalInfo, GoalStatusArray
from action_msgs.srv import CancelGoal
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, WrenchStamped
from pmf_helpers import (ROOT, UNLIMITED, Figures, NodeProcess, load_yaml, pose_to_rt, residuals, task_msg,
                         transform_to_rt)
from pmf_msgs.action import FollowSequence
from pmf_msgs.msg import GuidanceStatus
from pmf_msgs.srv import SetTask, Solve
from pmf_operator import stream_wobbly
from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from test_tf import BASE, PLACED, WALL, transform
from tf2_msgs.msg import TFMessage
from unique_identifier_msgs.msg import UUID
from zenoh_peer import dds_type, mangle, type_hash

record = Figures("zenoh.json").record
PAINT = load_yaml("painting.yaml")
TOL = 1e-9
MAX_TICK_GAP_S = 0.25
ACTION = "/pmf_node/follow_sequence/_action"
# action_msgs/GoalStatus
STATUS_EXECUTING, STATUS_SUCCEEDED, STATUS_CANCELED, STATUS_ABORTED = 2, 4, 5, 6
# pmf_msgs/FollowSequence result codes
CANCELED, INVALID = 1, 3


@pytest.fixture(scope="module")
def router():
    r = zenoh_peer.router()
    yield r
    r.close()


@pytest.fixture(scope="module")
def static_base(router):
    """world -> base on /tf_static, put once before the node starts: the
    node, a late subscriber, must still get it (transient local)."""
    p = zenoh_peer.Peer()
    try:
        put = p.publisher("/tf_static", "tf2_msgs/msg/TFMessage", stream=False, transient_local=True)
        put(transform("world", "base", BASE, Time(sec=1)))
        yield p
    finally:
        p.close()


@pytest.fixture(scope="module")
def pmf_node(router, static_base):
    proc = NodeProcess(UNLIMITED, env={"RMW_IMPLEMENTATION": "rmw_zenoh_cpp"})
    yield proc
    rc = proc.stop()
    assert rc == 0, f"pmf_node exited with {rc}:\n{proc.output()[-3000:]}"


@pytest.fixture(scope="module")
def peer(pmf_node):
    p = zenoh_peer.Peer()
    t0 = time.monotonic()
    while not any(e["kind"] == "SS" and e.get("name") == "%pmf_node%solve" for e in p.graph()):
        assert pmf_node.alive(), pmf_node.output()[-3000:]
        assert time.monotonic() - t0 < 20, "the node's solve service never appeared in the graph"
        time.sleep(0.05)
    yield p
    p.close()


# The node's endpoints as rmw_zenoh names them: (kind, name, ROS type).
ENDPOINTS = [("SS", f"/pmf_node/{s}", t) for s, t in [
    ("solve", "pmf_msgs/srv/Solve"), ("set_task", "pmf_msgs/srv/SetTask"),
    ("clear_task", "std_srvs/srv/Trigger"), ("enable_guidance", "std_srvs/srv/SetBool"),
    ("operator_present", "std_srvs/srv/SetBool"), ("instance", "pmf_msgs/srv/Instance"),
    ("project", "pmf_msgs/srv/Project"), ("next_step", "std_srvs/srv/Trigger"),
    ("get_parameters", "rcl_interfaces/srv/GetParameters"),
    ("set_parameters", "rcl_interfaces/srv/SetParameters"),
    ("list_parameters", "rcl_interfaces/srv/ListParameters"),
    ("describe_parameters", "rcl_interfaces/srv/DescribeParameters"),
    ("follow_sequence/_action/send_goal", "pmf_msgs/action/FollowSequence_SendGoal"),
    ("follow_sequence/_action/get_result", "pmf_msgs/action/FollowSequence_GetResult"),
    ("follow_sequence/_action/cancel_goal", "action_msgs/srv/CancelGoal")]] + [
    ("MP", "/target_pose", "geometry_msgs/msg/PoseStamped"),
    ("MP", "/guidance_wrench", "geometry_msgs/msg/WrenchStamped"),
    ("MP", "/guidance_status", "pmf_msgs/msg/GuidanceStatus"),
    ("MP", "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
    ("MP", "/subspace_markers", "visualization_msgs/msg/MarkerArray"),
    ("MP", "/tf", "tf2_msgs/msg/TFMessage"),
    ("MP", "/rosout", "rcl_interfaces/msg/Log"),
    ("MP", "/parameter_events", "rcl_interfaces/msg/ParameterEvent"),
    ("MP", f"{ACTION}/feedback", "pmf_msgs/action/FollowSequence_FeedbackMessage"),
    ("MP", f"{ACTION}/status", "action_msgs/msg/GoalStatusArray"),
    ("MS", "/master_pose", "geometry_msgs/msg/PoseStamped"),
    ("MS", "/fixed_object_poses", "geometry_msgs/msg/PoseStamped"),
    ("MS", "/operator_present", "std_msgs/msg/Bool"),
    ("MS", "/tf", "tf2_msgs/msg/TFMessage"),
    ("MS", "/tf_static", "tf2_msgs/msg/TFMessage"),
    ("MS", "/clock", "rosgraph_msgs/msg/Clock"),
]


def test_the_nodes_type_hash_table_is_what_rosidl_computed():
    """src/node/zenoh_types.rs, which the node registers, against the type
    descriptions rosidl wrote for msg/ and the pinned wheels."""
    p = subprocess.run([sys.executable, os.path.join(ROOT, "launch_scripts", "zenoh_type_hashes.py"), "--check"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def wanted(kind, name, ros_type):
    return kind, mangle(name), dds_type(ros_type), type_hash(ros_type)


def test_the_graph_shows_the_node_and_every_endpoint_as_rmw_zenoh_names_them(peer):
    t0 = time.monotonic()
    while time.monotonic() - t0 < 10:
        graph = peer.graph()
        have = {(e["kind"], e.get("name"), e.get("type"), e.get("hash")) for e in graph}
        if all(wanted(*e) in have for e in ENDPOINTS):
            break
        time.sleep(0.05)
    nodes = [e for e in graph if e["kind"] == "NN"]
    assert [(e["namespace"], e["node"], e["enclave"]) for e in nodes] == [("%", "pmf_node", "%")], nodes
    session, node_id = nodes[0]["session"], nodes[0]["node_id"]
    mine = [e for e in graph if e["session"] == session and e["node_id"] == node_id and e["kind"] != "NN"]
    assert all(e["node"] == "pmf_node" and e["namespace"] == "%" for e in mine)
    have = {(e["kind"], e["name"], e["type"], e["hash"]) for e in mine}
    for kind, name, ros_type in ENDPOINTS:
        assert wanted(kind, name, ros_type) in have, f"no {kind} token for {name} ({ros_type}) with rosidl's hash"
    assert len({e["entity_id"] for e in mine}) == len(mine), "entity ids repeat"
    record("graph", {"entities": len(mine), "checked": len(ENDPOINTS)})


def test_solve_and_set_task_answer_pose_by_pose(peer):
    t0 = time.monotonic()
    r = peer.call("/pmf_node/solve", "pmf_msgs/srv/Solve",
                  Solve.Request(task=task_msg(PAINT), samples=20, sample_span=0.5), Solve.Response)
    took = time.monotonic() - t0
    assert r.code == 0, r.message
    assert r.complete and r.dof == 3 and len(r.solutions) == 1, r.message
    poses = [r.solutions[0].pose] + list(r.solutions[0].samples)
    assert len(poses) == 21
    for pose in poses:
        R, t = pose_to_rt(pose)
        assert max(residuals(PAINT, R, t)) < TOL
    # A bad request: an error code and a message naming the field.
    bad = copy.deepcopy(PAINT)
    bad["constraints"][0]["mobile"] = "no_such_element"
    r = peer.call("/pmf_node/solve", "pmf_msgs/srv/Solve", Solve.Request(task=task_msg(bad)), Solve.Response)
    assert r.code != 0 and "no_such_element" in r.message, r.message
    r = peer.call("/pmf_node/set_task", "pmf_msgs/srv/SetTask",
                  SetTask.Request(task=task_msg(PAINT)), SetTask.Response)
    assert r.code == 0, r.message
    R, t = pose_to_rt(r.solution.pose)
    assert max(residuals(PAINT, R, t)) < TOL
    record("first_solve_round_trip_ms", round(took * 1e3, 2))


def test_master_poses_at_1_khz_in_targets_wrenches_status_and_tf_out(peer):
    subs = {name: peer.subscribe(name, ty, cls) for name, ty, cls in [
        ("/target_pose", "geometry_msgs/msg/PoseStamped", PoseStamped),
        ("/guidance_wrench", "geometry_msgs/msg/WrenchStamped", WrenchStamped),
        ("/guidance_status", "pmf_msgs/msg/GuidanceStatus", GuidanceStatus),
        ("/tf", "tf2_msgs/msg/TFMessage", TFMessage)]}
    put = peer.publisher("/master_pose", "geometry_msgs/msg/PoseStamped")
    time.sleep(0.5)
    sent = stream_wobbly(put, 3.0)
    time.sleep(0.3)
    targets, wrenches, statuses, tfs = (list(subs[n][1]) for n in
                                        ("/target_pose", "/guidance_wrench", "/guidance_status", "/tf"))
    assert len(sent) > 2000, len(sent)
    lat, first, answered = [], set(), []
    for arrived, m, _ in targets:
        R, t = pose_to_rt(m.pose)
        assert max(residuals(PAINT, R, t)) < TOL
        assert m.header.frame_id == "world"
        key = (m.header.stamp.sec, m.header.stamp.nanosec)
        if key in sent:
            at, pos = sent[key]
            # The projection onto the wall keeps the in-plane position.
            assert abs(t[1] - pos[1]) < TOL and abs(t[2] - pos[2]) < TOL
            if key not in first:
                # Latency to the first target of each sample (the loop's
                # ticks publish the held target again with its stamp).
                first.add(key)
                lat.append(arrived - at)
                answered.append(at)
    # The newest sample wins: the answered samples come in the order they
    # were sent, and the last one is answered. How many a sample newer
    # still supersedes before the loop's next tick is the machine's timing
    # (this publisher catches up in bursts after a stall; one loaded CI
    # run answered 2466 of 2996): recorded, and only a stream that answers
    # under half of them fails.
    assert answered == sorted(answered), "a target answers an older sample after a newer one"
    assert max(sent, key=lambda k: sent[k][0]) in first, "the last master sample is not answered"
    assert len(lat) > 0.5 * len(sent), f"{len(lat)} targets answer {len(sent)} master samples"
    pulls = [w for _, w, _ in wrenches if w.header.frame_id == "master"]
    assert len(pulls) > 0.5 * len(sent), f"{len(pulls)} wrenches for {len(sent)} master samples"
    toward = sum(w.wrench.force.x > 0 and abs(w.wrench.force.y) < 1e-6 and abs(w.wrench.force.z) < 1e-6
                 for w in pulls[len(pulls) // 2:])
    assert toward > 0.9 * (len(pulls) - len(pulls) // 2), "the wrenches do not pull toward the wall"
    guiding = [s for _, s, _ in statuses if s.state == GuidanceStatus.GUIDING]
    assert guiding and guiding[-1].dof == 3 and guiding[-1].task_name == "painting"
    gaps = [s.period_max for _, s, _ in statuses]
    assert max(gaps) < MAX_TICK_GAP_S, f"a tick gap of {max(gaps)} s"
    frames = [tr for _, m, _ in tfs for tr in m.transforms if tr.child_frame_id == "pmf_target"]
    assert frames and all(tr.header.frame_id == "world" for tr in frames)
    for tr in frames:
        R, t = transform_to_rt(tr.transform)
        assert max(residuals(PAINT, R, t)) < TOL
    lat_ms = sorted(x * 1e3 for x in lat)
    last = guiding[-1]
    record("stream_1khz", {
        "sent": len(sent), "answered": len(lat), "targets": len(targets), "wrenches": len(wrenches),
        "latency_p50_ms": round(lat_ms[len(lat_ms) // 2], 3),
        "latency_p99_ms": round(lat_ms[int(0.99 * (len(lat_ms) - 1))], 3),
        "loop_period_p50_us": round(last.period_p50 * 1e6, 1), "loop_period_p99_us": round(last.period_p99 * 1e6, 1),
        "loop_overruns": last.overruns, "tf_frames": len(frames)})
    for sub, _ in subs.values():
        sub.undeclare()


def test_rosout_carries_the_nodes_log(peer):
    sub, logs = peer.subscribe("/rosout", "rcl_interfaces/msg/Log", Log)
    time.sleep(0.3)
    peer.call("/pmf_node/solve", "pmf_msgs/srv/Solve", Solve.Request(task=task_msg(PAINT)), Solve.Response)
    t0 = time.monotonic()
    while not any("solve: 'painting'" in m.msg for _, m, _ in logs) and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    mine = [m for _, m, _ in logs if "solve: 'painting'" in m.msg]
    assert mine and mine[0].name == "pmf_node" and mine[0].level == Log.INFO, [m.msg for _, m, _ in logs]
    sub.undeclare()


def double(name, v):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v))


def test_parameters_are_read_and_set_and_a_bad_value_is_refused(peer):
    get = lambda: peer.call("/pmf_node/get_parameters", "rcl_interfaces/srv/GetParameters",  # noqa: E731
                            GetParameters.Request(names=["max_force"]), GetParameters.Response).values[0]
    before = get().double_value
    r = peer.call("/pmf_node/set_parameters", "rcl_interfaces/srv/SetParameters",
                  SetParameters.Request(parameters=[double("max_force", 4.5)]), SetParameters.Response)
    assert r.results[0].successful, r.results[0].reason
    assert get().double_value == 4.5
    r = peer.call("/pmf_node/set_parameters", "rcl_interfaces/srv/SetParameters",
                  SetParameters.Request(parameters=[double("max_force", -1.0)]), SetParameters.Response)
    assert not r.results[0].successful and "max_force" in r.results[0].reason, r.results[0].reason
    assert get().double_value == 4.5
    r = peer.call("/pmf_node/set_parameters", "rcl_interfaces/srv/SetParameters",
                  SetParameters.Request(parameters=[double("max_force", before)]), SetParameters.Response)
    assert r.results[0].successful


def test_tf_static_from_before_the_start_and_tf_place_a_mapped_object(peer):
    status_sub, statuses = peer.subscribe("/guidance_status", "pmf_msgs/msg/GuidanceStatus", GuidanceStatus)
    frames = Parameter(name="fixed_object_frames", value=ParameterValue(
        type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=["wall=wall_link"]))
    r = peer.call("/pmf_node/set_parameters", "rcl_interfaces/srv/SetParameters",
                  SetParameters.Request(parameters=[frames]), SetParameters.Response)
    assert r.results[0].successful, r.results[0].reason
    r = peer.call("/pmf_node/set_task", "pmf_msgs/srv/SetTask", SetTask.Request(task=task_msg(PAINT)),
                  SetTask.Response)
    assert r.code == 0, r.message
    tf = peer.publisher("/tf", "tf2_msgs/msg/TFMessage", stream=False)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 10:
        tf(transform("base", "wall_link", WALL, Time(sec=2)))
        time.sleep(0.1)
        if statuses and not statuses[-1][1].tf_problems and statuses[-1][0] > t0 + 0.2:
            break
    assert statuses and not statuses[-1][1].tf_problems, statuses[-1][1].tf_problems if statuses else "no status"
    sub, got = peer.subscribe("/target_pose", "geometry_msgs/msg/PoseStamped", PoseStamped)
    put = peer.publisher("/master_pose", "geometry_msgs/msg/PoseStamped")
    time.sleep(0.3)
    stream_wobbly(put, 1.0)
    targets = [m for _, m, _ in got][-200:]
    assert len(targets) > 100
    for m in targets:
        R, t = pose_to_rt(m.pose)
        assert max(residuals(PLACED, R, t)) < TOL, "the target is not on the wall TF placed"
        assert max(residuals(PAINT, R, t)) > 1e-3, "the wall did not move"
    empty = Parameter(name="fixed_object_frames", value=ParameterValue(
        type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=[]))
    r = peer.call("/pmf_node/set_parameters", "rcl_interfaces/srv/SetParameters",
                  SetParameters.Request(parameters=[empty]), SetParameters.Response)
    assert r.results[0].successful, r.results[0].reason
    for s in (sub, status_sub):
        s.undeclare()


class Goal:
    """One follow_sequence goal over the action's services and topics."""

    def __init__(self, peer, goal):
        self.peer, self.id = peer, UUID(uuid=list(uuid.uuid4().bytes))
        self.response = peer.call(f"{ACTION}/send_goal", "pmf_msgs/action/FollowSequence_SendGoal",
                                  FollowSequence.Impl.SendGoalService.Request(goal_id=self.id, goal=goal),
                                  FollowSequence.Impl.SendGoalService.Response)

    def result(self, timeout=30.0):
        return self.peer.call(f"{ACTION}/get_result", "pmf_msgs/action/FollowSequence_GetResult",
                              FollowSequence.Impl.GetResultService.Request(goal_id=self.id),
                              FollowSequence.Impl.GetResultService.Response, timeout=timeout)

    def cancel(self):
        return self.peer.call(f"{ACTION}/cancel_goal", "action_msgs/srv/CancelGoal",
                              CancelGoal.Request(goal_info=GoalInfo(goal_id=self.id)), CancelGoal.Response)


def test_follow_sequence_goals_feedback_cancel_and_results(peer):
    status_sub, statuses = peer.subscribe(f"{ACTION}/status", "action_msgs/msg/GoalStatusArray", GoalStatusArray)
    fb_sub, feedback = peer.subscribe(f"{ACTION}/feedback", "pmf_msgs/action/FollowSequence_FeedbackMessage",
                                      FollowSequence.Impl.FeedbackMessage)
    time.sleep(0.3)
    # A malformed goal is accepted and ends naming the field.
    g = Goal(peer, FollowSequence.Goal(sequence_file="config/sequences/nope.yaml"))
    assert g.response.accepted
    r = g.result()
    assert r.status == STATUS_ABORTED and r.result.code == INVALID and "sequence_file" in r.result.message, r
    # A real sequence runs (feedback on step 0); a second goal is refused.
    g = Goal(peer, FollowSequence.Goal(sequence_file="config/sequences/assembly.yaml"))
    assert g.response.accepted
    assert not Goal(peer, FollowSequence.Goal(sequence_file="config/sequences/assembly.yaml")).response.accepted
    t0 = time.monotonic()
    while not any(bytes(m.goal_id.uuid) == bytes(g.id.uuid) for _, m, _ in feedback) and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    mine = [m.feedback for _, m, _ in feedback if bytes(m.goal_id.uuid) == bytes(g.id.uuid)]
    assert mine and mine[0].step == 0 and mine[0].step_count == 4, mine[:1]
    # The result request waits for the end; cancel ends it.
    got = {}
    waiter = threading.Thread(target=lambda: got.update(r=g.result()))
    waiter.start()
    time.sleep(0.2)
    c = g.cancel()
    assert len(c.goals_canceling) == 1 and bytes(c.goals_canceling[0].goal_id.uuid) == bytes(g.id.uuid), c
    waiter.join(timeout=30)
    r = got["r"]
    assert r.status == STATUS_CANCELED and r.result.code == CANCELED, r
    time.sleep(0.2)
    seen = [s.status for _, m, _ in statuses for s in m.status_list if bytes(s.goal_info.goal_id.uuid) == bytes(g.id.uuid)]
    assert STATUS_EXECUTING in seen and seen[-1] == STATUS_CANCELED, seen
    status_sub.undeclare()
    fb_sub.undeclare()


def test_the_rust_probe_over_zenoh_times_master_to_target(peer):
    """The Rust (ros2-client) peer over Zenoh: its master → target latency
    (reported, not asserted)."""
    r = peer.call("/pmf_node/set_task", "pmf_msgs/srv/SetTask",
                  SetTask.Request(task=task_msg(PAINT)), SetTask.Response)
    assert r.code == 0, r.message
    probe = [f"{ROOT}/target/release/examples/latency_probe", "probe", "3", "1000"]
    p = subprocess.run(probe, cwd=ROOT, capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, RMW_IMPLEMENTATION="rmw_zenoh_cpp"))
    assert p.returncode == 0, p.stderr[-2000:]
    figures = json.loads(p.stdout.strip().splitlines()[-1])
    record("rust_probe_1khz", figures)
    assert figures["sent"] > 2000 and figures["answered"] > 0.5 * figures["sent"], figures


def lossy(loss, udp=False, timeout=600):
    """zenoh_scenario.py at `loss` % in a namespace of its own (with `udp`,
    a UDP link beside TCP): its figures."""
    if shutil.which("nft") is None:
        pytest.fail("nft (Debian package nftables) is missing: launch_scripts/setup.sh installs it")
    cmd = ["unshare", "-n", "--", "bash", "-c", 'ip link set lo up && exec "$@"', "bash",
           sys.executable, os.path.join(ROOT, "test", "zenoh_scenario.py"), str(loss)] + (["udp"] if udp else [])
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"scenario at {loss} % failed:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    figures = json.loads(p.stdout.strip().splitlines()[-1])
    record(f"lossy link at {loss} %" + (", UDP link beside TCP" if udp else ", TCP"), figures)
    assert figures["node_exit"] == 0
    return figures


@pytest.mark.parametrize("loss,udp", [(5, False), (20, False), (20, True)])
def test_over_a_lossy_link_services_are_all_answered_and_targets_stay_on_the_task(loss, udp):
    f = lossy(loss, udp)
    for name in ("solve", "set_task", "parameter_round_trips"):
        assert f[name]["lost"] == 0 and f[name]["wrong"] == 0, (name, f[name])
    g = f["guide"]
    assert g["targets"] > 0 and g["worst_residual"] < TOL, g
    assert g["guiding"] > 0 and g["tick_gap_max_s"] < MAX_TICK_GAP_S, g
