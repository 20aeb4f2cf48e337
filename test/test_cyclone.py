"""Interoperability with a second DDS vendor: a raw Cyclone DDS participant
(the `cyclonedds` Python binding, no rclpy, no rmw) talks to the node on
the ROS 2 topic names (`rt/…`, `rq/…Request`, `rr/…Reply`) and type names
(`pkg::msg::dds_::Type_`) in plain CDR, checked like the rclpy tests:
master poses in, targets on the task's subspace, wrenches pulling back,
status; with `service_mapping: cyclone`, the node's services (solve,
enable_guidance) and its parameter services answer rmw_cyclonedds-framed
requests. Types come from the interface definitions (cyclone_types.py)."""
import dataclasses
import os
import random
import threading
import time

import numpy as np
import pytest
from conftest import running_node
from cyclone_types import msg_type, reply_type, request_type
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from pmf_helpers import UNLIMITED, load_yaml, pose_to_rt, residuals, task_msg
from pmf_operator import stream_wobbly

PAINT = load_yaml("painting.yaml")
PoseStamped = msg_type("geometry_msgs/PoseStamped")
WrenchStamped = msg_type("geometry_msgs/WrenchStamped")
GuidanceStatus = msg_type("pmf_msgs/GuidanceStatus")
BEST_EFFORT = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))
RELIABLE = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(200))
DEEP = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5000))
STATUS_GUIDING, STATUS_DISABLED = 1, 3


@pytest.fixture(scope="module")
def pmf_node():
    yield from running_node(dict(UNLIMITED, service_mapping="cyclone"))


@pytest.fixture(scope="module")
def dp(pmf_node):
    participant = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    yield participant


@pytest.fixture(scope="module")
def streams(dp):
    """Master writer; target, wrench and status readers (as the node's QoS)."""
    w = DataWriter(dp, Topic(dp, "rt/master_pose", PoseStamped), qos=BEST_EFFORT)
    targets = DataReader(dp, Topic(dp, "rt/target_pose", PoseStamped), qos=DEEP)
    wrenches = DataReader(dp, Topic(dp, "rt/guidance_wrench", WrenchStamped), qos=DEEP)
    status = DataReader(dp, Topic(dp, "rt/guidance_status", GuidanceStatus), qos=RELIABLE)
    t0 = time.monotonic()
    while not (w.get_matched_subscriptions() and targets.get_matched_publications()):
        assert time.monotonic() - t0 < 20, "the node's topics did not match the Cyclone participant's"
        time.sleep(0.05)
    return w, targets, wrenches, status


def latest_status(reader, pred, timeout=5.0):
    t0, last = time.monotonic(), None
    while time.monotonic() - t0 < timeout:
        for s in reader.take(N=100):
            last = s
        if last is not None and pred(last):
            return last
        time.sleep(0.02)
    return last


def test_master_poses_in_targets_wrenches_and_status_out(streams):
    w, targets, wrenches, status = streams
    targets.take(N=5000)
    wrenches.take(N=5000)
    status.take(N=200)
    sent = stream_wobbly(w.write, 2.0, rate=500.0, cls=PoseStamped)
    # The wrenches received while the master streamed: 0.1 s after it
    # stops the node says stale and ramps the wrench down to zero.
    pulls = wrenches.take(N=5000)
    time.sleep(0.2)
    got = targets.take(N=5000)
    assert len(sent) > 500 and len(got) > 0.5 * len(sent), (len(sent), len(got))
    matched = 0
    for m in got:
        R, t = pose_to_rt(m.pose)
        assert max(residuals(PAINT, R, t)) < 1e-9
        assert m.header.frame_id == "world"
        key = (m.header.stamp.sec, m.header.stamp.nanosec)
        if key in sent:
            # The projection onto the wall's plane keeps the in-plane position.
            pos = sent[key][1]
            assert abs(t[1] - pos[1]) < 1e-9 and abs(t[2] - pos[2]) < 1e-9
            matched += 1
    assert matched > 0.5 * len(got), f"{matched} of {len(got)} targets carry a master sample's stamp"
    assert len(pulls) > 0.5 * len(sent)
    toward = 0
    for p in pulls[len(pulls) // 2:]:
        f = np.array([p.wrench.force.x, p.wrench.force.y, p.wrench.force.z])
        assert p.header.frame_id == "master"
        assert np.linalg.norm(f) <= 10.0 + 1e-9 and f[0] >= 0, f
        assert abs(f[1]) < 1e-6 and abs(f[2]) < 1e-6, f
        toward += f[0] > 0
    # Toward the wall; a gap of over 0.1 s in this Python stream (under
    # load) is a stale master, whose wrench ramps to zero (one loaded run:
    # 433 of 851 pulled, every other one zero).
    half = len(pulls) - len(pulls) // 2
    assert toward > 0.5 * half, f"{toward} of {half} wrenches pull toward the wall"
    seen = status.take(N=200)
    assert any(s.state == STATUS_GUIDING and s.dof == 3 and s.task_name == "painting" for s in seen), seen[-3:]


class CycloneClient:
    """A service client framed as rmw_cyclonedds frames it: the request
    header (`client_guid`, `sequence`) first, the reply matched on it."""

    def __init__(self, dp, name, ros_type):
        self.req_t, self.rep_t = request_type(ros_type), reply_type(ros_type)
        q = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100))
        self.writer = DataWriter(dp, Topic(dp, f"rq{name}Request", self.req_t), qos=q)
        self.reader = DataReader(dp, Topic(dp, f"rr{name}Reply", self.rep_t), qos=q)
        self.guid = random.getrandbits(63)
        self.seq = 0
        t0 = time.monotonic()
        while not (self.writer.get_matched_subscriptions() and self.reader.get_matched_publications()):
            assert time.monotonic() - t0 < 20, f"service {name} not matched"
            time.sleep(0.05)

    def call(self, timeout=10.0, **fields):
        self.seq += 1
        req = self.req_t(client_guid=self.guid, sequence=self.seq, **fields)
        t0 = time.monotonic()
        resend = t0
        while time.monotonic() - t0 < timeout:
            if time.monotonic() >= resend:
                # As rclpy's tests do: a request can be lost while a new
                # writer is being matched; the node answers each it gets.
                self.writer.write(req)
                resend = time.monotonic() + timeout / 3
            for r in self.reader.take(N=10):
                if r.client_guid == self.guid and r.sequence == self.seq:
                    return r
            time.sleep(0.005)
        raise AssertionError("no reply")


def to_cyclone(msg, cls):
    """An rclpy message as the Cyclone struct `cls`, field by field."""
    out = cls()
    for f in dataclasses.fields(cls):
        if not hasattr(msg, f.name):
            continue
        v = getattr(msg, f.name)
        default = getattr(out, f.name)
        if dataclasses.is_dataclass(default):
            setattr(out, f.name, to_cyclone(v, type(default)))
        elif isinstance(default, list) and len(v) and hasattr(v[0], "get_fields_and_field_types"):
            inner = msg_type(f"{type(v[0]).__module__.split('.')[0]}/{type(v[0]).__name__}")
            setattr(out, f.name, [to_cyclone(x, inner) for x in v])
        else:
            setattr(out, f.name, list(v) if isinstance(default, list) else v)
    return out


def test_solve_through_the_cyclone_service_mapping(dp):
    solve = CycloneClient(dp, "/pmf_node/solve", "pmf_msgs/Solve")
    task_t = type(request_type("pmf_msgs/Solve")().task)
    r = solve.call(task=to_cyclone(task_msg(PAINT), task_t), samples=20, sample_span=0.5)
    assert r.code == 0, r.message
    assert r.complete and r.dof == 3 and len(r.solutions) == 1, r
    s = r.solutions[0]
    for pose in [s.pose] + list(s.samples):
        R, t = pose_to_rt(pose)
        assert max(residuals(PAINT, R, t)) < 1e-9
    assert len(s.samples) == 20
    # A bad request gets a clear error, not silence.
    bad = to_cyclone(task_msg(PAINT), task_t)
    bad.constraints[0].fixed_element = "nowhere"
    r = solve.call(task=bad)
    assert r.code == 1 and "nowhere" in r.message, r.message


def test_enable_guidance_through_the_cyclone_service_mapping(dp, streams):
    w, _, _, status = streams
    enable = CycloneClient(dp, "/pmf_node/enable_guidance", "std_srvs/SetBool")
    r = enable.call(data=False)
    assert r.success and r.message == "guidance disabled", r
    feeder = threading.Thread(target=stream_wobbly, args=(w.write, 1.0, 500.0, PoseStamped))
    feeder.start()
    s = latest_status(status, lambda s: s.state == STATUS_DISABLED)
    feeder.join()
    assert s.state == STATUS_DISABLED, s
    assert enable.call(data=True).message == "guidance enabled"


def test_parameters_through_the_cyclone_service_mapping(dp):
    get = CycloneClient(dp, "/pmf_node/get_parameters", "rcl_interfaces/GetParameters")
    r = get.call(names=["max_force", "service_mapping", "fixed_object_frames"])
    assert [v.type for v in r.values] == [3, 4, 9], r.values
    assert r.values[0].double_value == 10.0 and r.values[1].string_value == "cyclone"
    set_ = CycloneClient(dp, "/pmf_node/set_parameters", "rcl_interfaces/SetParameters")
    param_t = msg_type("rcl_interfaces/Parameter")
    p = param_t(name="max_force")
    p.value.type, p.value.double_value = 3, 7.5
    bad = param_t(name="max_force")
    bad.value.type, bad.value.double_value = 3, -1.0
    r = set_.call(parameters=[p, bad])
    assert r.results[0].successful, r.results[0].reason
    assert not r.results[1].successful and "max_force" in r.results[1].reason, r.results[1]
    assert get.call(names=["max_force"]).values[0].double_value == 7.5
    p.value.double_value = 10.0
    assert set_.call(parameters=[p]).results[0].successful
    assert get.call(names=["max_force"]).values[0].double_value == 10.0
