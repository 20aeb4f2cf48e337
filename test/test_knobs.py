"""The knobs on the active subspace through ROS: `~/instance` (parameter
values → pose) and `~/project` (pose → nearest pose and its parameters);
driving each parameter over its whole valid range traces poses that all
satisfy the task (shipped tasks, and each with one constraint dropped, so
axis, cone, two-angle and free rotations meet planes, lines, circles,
cylinders and spheres); bad values are refused naming the parameter; the
status carries the projected target's parameters."""
import copy
import math
import os
import time

import numpy as np
import pytest
from conftest import call, client, running_node
from geometry_msgs.msg import Pose
from pmf_helpers import TASKS, UNLIMITED, load_yaml, pose_msg, pose_to_rt, residuals, task_msg
from pmf_msgs.srv import Instance, Project, SetTask
from pmf_operator import wobbly
from std_srvs.srv import Trigger

PAINT = load_yaml("painting.yaml")
OK, INVALID, NO_SUBSPACE = 0, 1, 5
STEPS = 9
# Unbounded lengths are swept this far (m) either side of the representative.
SPAN = 0.5


def variants():
    """(label, task): every shipped task with a solution, and each of those
    with one constraint dropped (an under-constrained subspace)."""
    out = []
    # Single-object tasks (config/tasks/multi holds the multi-object ones);
    # incompatible.yaml has no subspace to drive.
    for name in sorted(os.listdir(TASKS)):
        if not name.endswith(".yaml") or name == "incompatible.yaml":
            continue
        t = load_yaml(name)
        out.append((name, t))
        for i in range(len(t["constraints"])):
            v = copy.deepcopy(t)
            del v["constraints"][i]
            if v["constraints"]:
                out.append((f"{name} without constraint {i}", v))
    return out


VARIANTS = variants()


@pytest.fixture(scope="module")
def pmf_node():
    yield from running_node(UNLIMITED)


def srv(ros, ty, name):
    return client(ros, ty, f"/pmf_node/{name}")


def set_task(ros, task, index):
    req = SetTask.Request(task=task_msg(task), selection=SetTask.Request.SELECT_INDEX, branch_index=index)
    return call(ros, srv(ros, SetTask, "set_task"), req)


def instance(ros, params):
    return call(ros, srv(ros, Instance, "instance"), Instance.Request(parameters=[float(x) for x in params]))


def sweep_values(lo, hi, rep):
    lo = rep - SPAN if math.isinf(lo) else lo
    hi = rep + SPAN if math.isinf(hi) else hi
    return np.linspace(lo, hi, STEPS)


def test_driving_every_parameter_over_its_range_stays_on_the_task(ros, pmf_node):
    swept = subspaces = ends = 0
    refused, short = [], []
    for label, task in VARIANTS:
        r = set_task(ros, task, 0)
        if r.code != OK:
            continue
        for index in range(min(r.solution_count, 2)):
            r = set_task(ros, task, index)
            assert r.code == OK, (label, r.message)
            base = instance(ros, [])
            assert base.code == OK, (label, base.message)
            rep = list(base.parameters)
            R, t = pose_to_rt(base.pose)
            assert max(residuals(task, R, t)) < 1e-8, label
            if not rep:
                continue
            subspaces += 1
            for i, fp in enumerate(base.free_parameters):
                # The knob's travel from the representative, the others held.
                lo, hi = base.knob_lower[i], base.knob_upper[i]
                assert lo <= rep[i] <= hi, (label, fp.name, lo, rep[i], hi)
                assert any(a - 1e-9 <= lo and hi <= b + 1e-9 for a, b in zip(fp.lower, fp.upper)), (label, fp.name)
                for x in sweep_values(lo, hi, rep[i]):
                    p = list(rep)
                    p[i] = x
                    a = instance(ros, p)
                    if a.code != OK:
                        refused.append((label, index, fp.name, x, a.message))
                        continue
                    R, t = pose_to_rt(a.pose)
                    worst = max(residuals(task, R, t))
                    assert worst < 1e-8, (label, index, fp.name, x, worst)
                    swept += 1
                # Where the travel ends inside the listed range, the next
                # step has no pose: the travel is not reported short.
                for end, out in ((hi, hi + 1e-6), (lo, lo - 1e-6)):
                    inside = any(a < out < b for a, b in zip(fp.lower, fp.upper))
                    if inside and not math.isinf(end):
                        p = list(rep)
                        p[i] = out
                        if instance(ros, p).code == OK:
                            short.append((label, index, fp.name, end))
                        ends += 1
    print(f"{subspaces} subspaces, {swept} poses on them checked, {len(refused)} refused, {ends} travel ends, {len(short)} short")
    groups = {}
    for label, index, name, x, m in refused:
        groups.setdefault((label, index, name), []).append(round(float(x), 3))
    for k, v in groups.items():
        print("refused", k, v)
    assert subspaces > 20 and swept > 500, (subspaces, swept)
    assert not refused, refused[:5]
    assert not short, short[:5]


def test_project_and_instance_agree(ros, pmf_node):
    assert set_task(ros, PAINT, 0).code == OK
    far = pose_msg((0.3, -0.4, 1.2), (0.2, 0.3, -0.1, math.sqrt(1 - 0.14)))
    p = call(ros, srv(ros, Project, "project"), Project.Request(pose=far))
    assert p.code == OK, p.message
    assert [f.name for f in p.free_parameters] and len(p.parameters) == 3
    R, t = pose_to_rt(p.pose)
    assert max(residuals(PAINT, R, t)) < 1e-9
    # The wall plane is x = 1 facing -x: the nozzle plane lands at x = 0.8.
    assert abs(t[0] - 0.8) < 1e-9 and abs(p.distance - 0.5) < 1e-9, (t, p.distance)
    back = instance(ros, p.parameters)
    assert back.code == OK
    Rb, tb = pose_to_rt(back.pose)
    assert np.allclose(tb, t, atol=1e-9) and np.allclose(Rb, R, atol=1e-9)
    again = call(ros, srv(ros, Project, "project"), Project.Request(pose=back.pose))
    assert again.distance < 1e-9 and again.angle < 1e-9
    assert np.allclose(again.parameters, p.parameters, atol=1e-9)


def test_bad_values_are_refused_naming_the_parameter(ros, pmf_node):
    assert set_task(ros, PAINT, 0).code == OK
    names = [f.name for f in instance(ros, []).free_parameters]
    r = instance(ros, [0.0])
    assert r.code == INVALID and "parameters" in r.message and "3-DOF" in r.message, r.message
    r = instance(ros, [math.nan, 0.0, 0.0])
    assert r.code == INVALID and "parameters[0]" in r.message and names[0] in r.message, r.message
    angular = next(i for i, f in enumerate(instance(ros, []).free_parameters) if f.unit == "rad")
    p = [0.0, 0.0, 0.0]
    p[angular] = 4.0
    r = instance(ros, p)
    assert r.code == INVALID and f"parameters[{angular}]" in r.message and "outside" in r.message, r.message
    bad = Pose()
    bad.orientation.w = 2.0
    r = call(ros, srv(ros, Project, "project"), Project.Request(pose=bad))
    assert r.code == INVALID and "pose.orientation" in r.message, r.message
    assert instance(ros, []).code == OK


def test_without_a_subspace_the_knobs_say_so(ros, pmf_node):
    call(ros, srv(ros, Trigger, "clear_task"), Trigger.Request())
    r = instance(ros, [])
    assert r.code == NO_SUBSPACE and "set_task" in r.message, r.message
    r = call(ros, srv(ros, Project, "project"), Project.Request(pose=pose_msg((0, 0, 0), (0, 0, 0, 1))))
    assert r.code == NO_SUBSPACE
    assert set_task(ros, PAINT, 0).code == OK


def test_the_status_carries_the_projected_targets_parameters(ros, op):
    assert set_task(ros, PAINT, 0).code == OK
    time.sleep(0.2)
    op.clear()
    op.stream(1.0, wobbly)
    s = op.last_status()
    with op.lock:
        statuses = [m for _, m in op.statuses if len(m.parameters) == 3]
        targets = {(m.header.stamp.sec, m.header.stamp.nanosec): m for _, m in op.targets}
    assert statuses, "no status with parameters"
    s = statuses[-1]
    assert list(s.parameter_names) == [f.name for f in instance(ros, []).free_parameters], s.parameter_names
    # The parameters are those of the projected target: instance() of them
    # is a pose on the subspace, and the targets (following at once) pass
    # through those poses.
    a = instance(ros, s.parameters)
    assert a.code == OK
    R, t = pose_to_rt(a.pose)
    assert max(residuals(PAINT, R, t)) < 1e-9
    nearest = min(np.linalg.norm(pose_to_rt(m.pose)[1] - t) for m in targets.values())
    assert nearest < 0.02, nearest
