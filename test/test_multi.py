"""Several mobile objects through the `solve` service (Task.mobile_objects):
the tray on the table, then the cup on the tray (config/tasks/multi/
tray_cup.yaml); the tree of choices checked geometrically object by object
(each solution against its own constraints, with the objects before it
where the tree placed them); cycles, unknown objects, an incompatible later
object; set_task refuses several objects naming the field."""
import copy
import os

import pytest
import yaml
from conftest import call, client
from pmf_helpers import TASKS, multi_task_msg, object_task, pose_to_rt, residuals
from pmf_msgs.srv import SetTask, Solve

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


def test_set_task_guides_one_object(ros, pmf_node):
    r = call(ros, client(ros, SetTask, "/pmf_node/set_task"), SetTask.Request(task=multi_task_msg(TRAY_CUP)))
    assert r.code == INVALID and "task.mobile_objects" in r.message, r.message
