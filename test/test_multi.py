"""Several mobile objects through the `solve` service (Task.mobile_objects):
the tray on the table, then the cup on the tray (config/tasks/multi/
tray_cup.yaml); the tree of choices checked geometrically object by object
(each solution against its own constraints, with the objects before it
where the tree placed them); cycles, unknown objects, an incompatible later
object; set_task guides the first object and the later ones follow it
live on /tf."""
import copy
import math
import os
import threading
import time

import rclpy
import yaml
from conftest import call, client
from pmf_helpers import TASKS, load_yaml, multi_task_msg, object_task, pose_to_rt, residuals, task_msg
from geometry_msgs.msg import Pose
from pmf_msgs.srv import SetTask, Solve
from pmf_operator import Operator
from tf2_msgs.msg import TFMessage

OK, INVALID, INCOMPATIBLE = 0, 1, 2
with open(os.path.join(TASKS, "multi", "tray_cup.yaml")) as f:
    TRAY_CUP = yaml.safe_load(f)


def solve(ros, t):
    return call(ros, client(ros, Solve, "/pmf_node/solve"), Solve.Request(task=multi_task_msg(t)))


def as_pose(p):
    return ((p.position.x, p.position.y, p.position.z), (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w))


def check_tree(t, r):
    """Every choice satisfies its object's constraints with its parents
    placed as the tree says: the number of complete paths."""
    choices = list(r.choices)
    placed_of = {}
    for i, c in enumerate(choices):
        placed = dict(placed_of[c.parent]) if c.parent >= 0 else {}
        task = object_task(t, c.object, placed)
        R, tr = pose_to_rt(c.solution.pose)
        assert max(residuals(task, R, tr)) < 1e-9, (c.object, i)
        placed[c.object] = as_pose(c.solution.pose)
        placed_of[i] = placed
    return sum(1 for p in placed_of.values() if len(p) == len(r.order))


def test_tray_then_cup(ros, pmf_node):
    r = solve(ros, TRAY_CUP)
    assert r.code == OK, r.message
    assert list(r.order) == ["tray", "cup"], r.order
    assert [c.object for c in r.choices if c.parent == -1] == ["tray"]
    cups = [c for c in r.choices if c.object == "cup"]
    assert cups and all(c.parent == 0 and c.solution.dof == 1 for c in cups)
    assert check_tree(TRAY_CUP, r) == len(cups)
    # The tray's corner 0.05 m in from the table's left edge, 0.1 m behind
    # its front, on its top (the table at x = 1).
    p = r.choices[0].solution.pose.position
    assert abs(p.x - 1.05) < 1e-9 and abs(p.y - 0.1) < 1e-9 and abs(p.z - 0.75) < 1e-9
    # The usual fields are the first object's.
    assert len(r.solutions) == 1 and r.solutions[0].dof == 0


def test_the_later_object_follows_each_choice_of_the_earlier(ros, pmf_node):
    t = copy.deepcopy(TRAY_CUP)
    # The tray's front may face either way: two trays, a cup on each.
    t["constraints"][1]["sense"] = "either"
    t["constraints"][1]["side"] = "either"
    r = solve(ros, t)
    assert r.code == OK, r.message
    trays = [i for i, c in enumerate(r.choices) if c.object == "tray"]
    assert len(trays) >= 2, r.message
    paths = check_tree(t, r)
    assert paths == sum(1 for c in r.choices if c.object == "cup") and paths >= len(trays)
    assert {c.parent for c in r.choices if c.object == "cup"} == set(trays)


def test_a_cycle_an_unknown_object_and_an_impossible_cup_are_named(ros, pmf_node):
    t = copy.deepcopy(TRAY_CUP)
    t["constraints"].append({"relation": "distance", "mobile": "tray_corner", "fixed": "cup_bottom", "value": 0.1})
    r = solve(ros, t)
    assert r.code == INVALID and "cycle" in r.message and "cup" in r.message and "tray" in r.message, r.message
    msg = multi_task_msg(TRAY_CUP)
    msg.mobile_elements[0].object_id = "saucer"
    r = call(ros, client(ros, Solve, "/pmf_node/solve"), Solve.Request(task=msg))
    assert r.code == INVALID and "task.mobile_elements[0].object_id" in r.message, r.message
    t = copy.deepcopy(TRAY_CUP)
    t["constraints"].append({"relation": "distance", "mobile": "cup_centre", "fixed": "tray_top", "value": 0.3,
                             "side": "positive"})
    r = solve(ros, t)
    assert r.code == INCOMPATIBLE and "'cup' has no solution" in r.message, r.message


def test_set_task_guides_the_first_object_and_the_later_ones_follow_it_live(ros, pmf_node):
    """The tray free to slide and turn on the table (3 DOF): set_task guides
    it, and as the operator moves it the cup is re-solved on it and both
    go out on /tf (pmf/tray, pmf/cup) in one message."""
    t = copy.deepcopy(TRAY_CUP)
    del t["constraints"][1:3]
    r = call(ros, client(ros, SetTask, "/pmf_node/set_task"), SetTask.Request(task=multi_task_msg(t)))
    assert r.code == OK, r.message
    assert "tray" in r.message and "cup" in r.message and "/tf" in r.message, r.message
    frames = []
    sub = ros.create_subscription(TFMessage, "/tf", frames.append, 100)
    op = Operator()
    try:
        op.wait_ready()
        t0 = time.monotonic()

        def tray_pose(s):
            # Sliding on the table top (z = 0.75) and turning about z.
            a = 0.5 * s
            return (1.2 + 0.1 * s, 0.2 * s, 0.75), (0.0, 0.0, math.sin(a / 2), math.cos(a / 2))

        streamer = threading.Thread(target=op.stream, args=(1.5, tray_pose), kwargs={"rate": 200.0})
        streamer.start()
        while streamer.is_alive() or time.monotonic() - t0 < 2.0:
            rclpy.spin_once(ros, timeout_sec=0.02)
        streamer.join()
    finally:
        op.close()
        ros.destroy_subscription(sub)
    pairs = []
    for m in frames:
        by = {f.child_frame_id: f for f in m.transforms}
        if "pmf/tray" in by and "pmf/cup" in by:
            pairs.append((by["pmf/tray"], by["pmf/cup"]))
    assert len(pairs) > 10, f"{len(pairs)} tray/cup frame pairs"
    trays = set()
    for tray, cup in pairs:
        assert tray.header.frame_id == "world" and cup.header.frame_id == "world"
        tp = ((tray.transform.translation.x, tray.transform.translation.y, tray.transform.translation.z),
              (tray.transform.rotation.x, tray.transform.rotation.y, tray.transform.rotation.z, tray.transform.rotation.w))
        R, tr = pose_to_rt(_as_pose_msg(tray))
        assert max(residuals(object_task(t, "tray", {}), R, tr)) < 1e-9
        R, tr = pose_to_rt(_as_pose_msg(cup))
        assert max(residuals(object_task(t, "cup", {"tray": tp}), R, tr)) < 1e-9
        trays.add(round(tp[0][0], 4))
    assert len(trays) > 5, "the tray did not move"
    call(ros, client(ros, SetTask, "/pmf_node/set_task"), SetTask.Request(task=task_msg(load_yaml("painting.yaml"))))


def _as_pose_msg(f):
    p = Pose()
    p.position.x, p.position.y, p.position.z = f.transform.translation.x, f.transform.translation.y, f.transform.translation.z
    p.orientation = f.transform.rotation
    return p
