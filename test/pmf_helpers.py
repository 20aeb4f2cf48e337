"""Helpers for the rclpy tests: task files to pmf_msgs, and an independent
numpy checker of every constraint at a pose (written from the constraint
definitions, not from the solver)."""
import json
import math
import os
import signal
import subprocess
import time

import numpy as np
import yaml
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from pmf_msgs.msg import Constraint, Element, FixedObject, Task

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TASKS = os.path.join(ROOT, "config", "tasks")
KINDS = {"point": 0, "line": 1, "plane": 2}
RELATIONS = {"coincident": 0, "distance": 1, "parallel": 2, "perpendicular": 3, "angle": 4}
SENSES = {"either": 0, "aligned": 1, "opposed": 2}
SIDES = {"either": 0, "positive": 1, "negative": 2}


def abrupt_env():
    """The environment for an rclpy process a test ends without its goodbye
    (os._exit, SIGKILL): Fast DDS over UDP only. Such a process can die
    holding a shared-memory port's mutex in /dev/shm, and the next Fast DDS
    participant that writes to that port waits on it for good
    (eProsima/Fast-DDS#1144; once in CI a vanishing client hung for 120 s).
    Over UDP it leaves nothing behind, as a client on another machine would;
    the node (rustdds) speaks only UDP, so what it sees is the same."""
    return dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="UDPv4")


# Node parameters for tests of the guidance law itself: the published
# target is the projection (no motion limits) and joins any new subspace.
UNLIMITED = {
    "target_max_linear_speed": 0.0,
    "target_max_angular_speed": 0.0,
    "target_max_linear_accel": 0.0,
    "target_max_angular_accel": 0.0,
    "target_max_linear_jerk": 0.0,
    "target_max_angular_jerk": 0.0,
    "join_distance_m": 10.0,
    "join_angle_rad": 3.15,
}


def load_yaml(name):
    with open(os.path.join(TASKS, name)) as f:
        return yaml.safe_load(f)


def pose_msg(position, quat_xyzw):
    return Pose(position=Point(x=float(position[0]), y=float(position[1]), z=float(position[2])),
                orientation=Quaternion(x=float(quat_xyzw[0]), y=float(quat_xyzw[1]),
                                       z=float(quat_xyzw[2]), w=float(quat_xyzw[3])))


def _element(e, object_id):
    d = e.get("direction") or e.get("normal") or [0.0, 0.0, 0.0]
    return Element(id=e["id"], object_id=object_id, kind=KINDS[e["kind"]],
                   position=Point(x=float(e["point"][0]), y=float(e["point"][1]), z=float(e["point"][2])),
                   direction=Vector3(x=float(d[0]), y=float(d[1]), z=float(d[2])))


def task_msg(t):
    """A task dict (YAML format) as a pmf_msgs/Task."""
    msg = Task(name=t.get("name", ""), mobile_object=t["mobile"]["name"])
    msg.mobile_elements = [_element(e, t["mobile"]["name"]) for e in t["mobile"]["elements"]]
    for o in t["fixed"]:
        p = o.get("pose", {})
        msg.fixed_objects.append(FixedObject(id=o["name"], pose=pose_msg(p.get("position", [0, 0, 0]),
                                                                          p.get("orientation", [0, 0, 0, 1]))))
        msg.fixed_elements.extend(_element(e, o["name"]) for e in o["elements"])
    for c in t["constraints"]:
        msg.constraints.append(Constraint(relation=RELATIONS[c["relation"]], mobile_element=c["mobile"],
                                          fixed_element=c["fixed"], value=float(c.get("value", 0.0)),
                                          sense=SENSES[c.get("sense", "either")], side=SIDES[c.get("side", "either")]))
    if t.get("reference"):
        r = t["reference"]
        msg.has_reference = True
        msg.reference = pose_msg(r.get("position", [0, 0, 0]), r.get("orientation", [0, 0, 0, 1]))
    return msg


# ---------- independent geometry ----------

def quat_to_matrix(q):
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def pose_to_rt(pose):
    """geometry_msgs/Pose → (R, t)."""
    q = pose.orientation
    return quat_to_matrix([q.x, q.y, q.z, q.w]), np.array([pose.position.x, pose.position.y, pose.position.z])


def transform_to_rt(transform):
    """geometry_msgs/Transform → (R, t)."""
    q, v = transform.rotation, transform.translation
    return quat_to_matrix([q.x, q.y, q.z, q.w]), np.array([v.x, v.y, v.z])


def _world_elements(t):
    """Fixed elements in the world frame: id → (kind, point, unit dir)."""
    out = {}
    for o in t["fixed"]:
        p = o.get("pose", {})
        R = quat_to_matrix(p.get("orientation", [0, 0, 0, 1]))
        tr = np.array(p.get("position", [0, 0, 0]), dtype=float)
        for e in o["elements"]:
            d = e.get("direction") or e.get("normal")
            d = None if d is None else R @ (np.array(d, float) / np.linalg.norm(d))
            out[e["id"]] = (e["kind"], R @ np.array(e["point"], float) + tr, d)
    return out


def _angle(a, b):
    return math.atan2(np.linalg.norm(np.cross(a, b)), float(np.dot(a, b)))


def residuals(t, R, tr):
    """Residual (m or rad) of every constraint of task dict `t` at pose (R, tr)."""
    fixed = _world_elements(t)
    mobile = {}
    for e in t["mobile"]["elements"]:
        d = e.get("direction") or e.get("normal")
        d = None if d is None else R @ (np.array(d, float) / np.linalg.norm(d))
        mobile[e["id"]] = (e["kind"], R @ np.array(e["point"], float) + tr, d)
    out = []
    for c in t["constraints"]:
        mk, mp, md = mobile[c["mobile"]]
        fk, fp, fd = fixed[c["fixed"]]
        rel = c["relation"]
        d = 0.0 if rel == "coincident" else float(c.get("value", 0.0))
        sense, side = c.get("sense", "either"), c.get("side", "either")

        def par(a, b):
            th = _angle(a, b)
            return {"aligned": th, "opposed": math.pi - th}.get(sense, min(th, math.pi - th))

        def sided(s):
            return {"positive": abs(s - d), "negative": abs(s + d)}.get(side, abs(abs(s) - d))

        def line_dist(p, lp, ld):
            return np.linalg.norm(np.cross(p - lp, ld))

        if fk == "plane":
            lin = sided(float(np.dot(mp - fp, fd)))
        elif mk == "plane":
            lin = sided(float(np.dot(fp - mp, md)))
        elif mk == "point" and fk == "point":
            lin = abs(np.linalg.norm(mp - fp) - d)
        elif fk == "line":
            lin = abs(line_dist(mp, fp, fd) - d)
        else:
            lin = abs(line_dist(fp, mp, md) - d)
        if mk == "point" or fk == "point":
            out.append(lin)
            continue
        th = _angle(md, fd)
        same = mk == fk
        if rel in ("coincident", "distance"):
            out.append(max(par(md, fd) if same else abs(th - math.pi / 2), lin))
        elif rel == "parallel":
            out.append(par(md, fd) if same else abs(th - math.pi / 2))
        elif rel == "perpendicular":
            out.append(abs(th - math.pi / 2) if same else par(md, fd))
        else:
            out.append(abs(th - float(c["value"])))
    return out


# ---------- figures a test module reports ----------

class Figures:
    """Figures a test module reports (not asserts): each printed, and all of
    this run's written to test/out/`name` as they come."""

    def __init__(self, name):
        self.path = os.path.join(ROOT, "test", "out", name)
        self.figures = {}

    def record(self, key, value):
        self.figures[key] = value
        os.makedirs(os.path.dirname(self.path), exist_ok=True)
        with open(self.path, "w") as f:
            json.dump(self.figures, f, indent=2)
        print(f"{key}: {json.dumps(value)}")


# ---------- the node as a process ----------

class NodeProcess:
    """pmf_node started as a real process (before the clients), stopped by PID:
    with `params` over config/pmf_node.yaml as node `name`, or with the
    command line `args` as given (`tag` names its log in test/out), with
    `env` over the environment."""

    def __init__(self, params=None, name="pmf_node", args=None, tag="cli", env=None):
        out_dir = os.path.join(ROOT, "test", "out")
        os.makedirs(out_dir, exist_ok=True)
        stem = os.path.join(out_dir, f"{'params' if args is None else tag}_{os.getpid()}_{time.monotonic_ns()}")
        if args is None:
            base = yaml.safe_load(open(os.path.join(ROOT, "config", "pmf_node.yaml")))["/**"]
            base["ros__parameters"].update(params or {})
            self.params_file = stem + ".yaml"
            with open(self.params_file, "w") as f:
                yaml.safe_dump({name: base}, f)
            args = ["--params-file", self.params_file, "--name", name]
        self.log_path = stem + ".log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen([os.path.join(ROOT, "target", "release", "pmf_node")] + args,
                                     cwd=ROOT, stdout=self.log, stderr=subprocess.STDOUT,
                                     env=dict(os.environ, **(env or {})))

    def alive(self):
        return self.proc.poll() is None

    def output(self):
        if not self.log.closed:
            self.log.flush()
        return open(self.log_path).read()

    def stop(self, sig=signal.SIGTERM, timeout=10.0):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode


def multi_task_msg(t):
    """A multi-object task dict (`mobiles:`) as a pmf_msgs/Task with
    mobile_objects."""
    single = dict(t, mobile={"name": "", "elements": []})
    single.pop("mobiles")
    single.pop("references", None)
    msg = task_msg(single)
    msg.mobile_object = ""
    msg.mobile_objects = [o["name"] for o in t["mobiles"]]
    msg.mobile_elements = [_element(e, o["name"]) for o in t["mobiles"] for e in o["elements"]]
    refs = t.get("references", {})
    if refs:
        msg.mobile_references = [pose_msg(refs[o["name"]].get("position", [0, 0, 0]),
                                          refs[o["name"]].get("orientation", [0, 0, 0, 1]))
                                 if o["name"] in refs else pose_msg((0, 0, 0), (0, 0, 0, 1))
                                 for o in t["mobiles"]]
    return msg


def object_task(t, name, placed):
    """Object `name`'s own task dict from a multi-object task dict: its
    constraints, the fixed objects and the mobile objects in `placed`
    (name → (position, quaternion xyzw)) as fixed ones. Built here from the
    dict, independently of the node."""
    owner = {e["id"]: o["name"] for o in t["mobiles"] for e in o["elements"]}
    mobile = next(o for o in t["mobiles"] if o["name"] == name)
    fixed = list(t["fixed"]) + [
        {"name": o["name"], "pose": {"position": list(placed[o["name"]][0]), "orientation": list(placed[o["name"]][1])},
         "elements": o["elements"]} for o in t["mobiles"] if o["name"] in placed]
    return {"name": name, "mobile": mobile, "fixed": fixed,
            "constraints": [c for c in t["constraints"] if owner.get(c["mobile"]) == name]}
