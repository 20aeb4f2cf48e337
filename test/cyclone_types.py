"""ROS 2 interface types for a raw Cyclone DDS participant (the `cyclonedds`
Python binding, no rclpy), made from the .msg/.srv definitions themselves:
ours in msg/, the standard ones in the venv's share directory, tf2_msgs in
test/interfaces. Each type is a final IDL struct named as ROS 2 names it on
the wire (`pkg::msg::dds_::Type_`), fields in definition order, so its CDR
is what rmw_cyclonedds would write.

A service request or reply carries rmw_cyclonedds's request header first
(`uint64 guid; int64 seq`, serdata.hpp `cdds_request_header_t`): the
`client_guid` and `sequence` fields of `request_type` / `reply_type`.
"""
import dataclasses
import os
import types as pytypes

import cyclonedds.idl.annotations as annotate
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as t

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SEARCH = [os.path.join(ROOT, "test", "interfaces"), os.path.join(ROOT, ".venv", "share")]

PRIMITIVES = {
    "bool": (bool, False), "byte": (t.uint8, 0), "char": (t.uint8, 0), "uint8": (t.uint8, 0),
    "int8": (t.int8, 0), "int16": (t.int16, 0), "uint16": (t.uint16, 0), "int32": (t.int32, 0),
    "uint32": (t.uint32, 0), "int64": (t.int64, 0), "uint64": (t.uint64, 0),
    "float32": (t.float32, 0.0), "float64": (t.float64, 0.0), "string": (str, ""),
}
_made = {}


def _definition(package, kind, name):
    if package == "pmf_msgs":
        path = os.path.join(ROOT, "msg", kind, f"{name}.{kind}")
    else:
        path = next((os.path.join(d, package, kind, f"{name}.{kind}") for d in SEARCH
                     if os.path.exists(os.path.join(d, package, kind, f"{name}.{kind}"))), None)
    if path is None or not os.path.exists(path):
        raise FileNotFoundError(f"no definition of {package}/{name} ({kind})")
    with open(path) as f:
        return f.read()


def _fields(text, package):
    """(name, ROS type) of a section, constants skipped."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        ty, rest = line.split(None, 1)
        if "=" in rest:
            # `TYPE NAME=VALUE`: a constant, not on the wire.
            continue
        name = rest.split()[0]
        base = ty.split("[")[0]
        if "/" not in base and base not in PRIMITIVES:
            base = "std_msgs/Header" if base == "Header" else f"{package}/{base}"
        out.append((name, base, ty[len(ty.split("[")[0]):]))
    return out


def _field_type(base, suffix):
    if base in PRIMITIVES:
        inner, default = PRIMITIVES[base]
        factory = (lambda d=default: d)
    else:
        inner = msg_type(base)
        factory = inner
    if suffix == "":
        return inner, factory
    if suffix == "[]" or suffix.startswith("[<="):
        return t.sequence[inner], list
    n = int(suffix.strip("[]"))
    return t.array[inner, n], (lambda: [factory() for _ in range(n)])


def _struct(typename, fields, extra=()):
    spec = [(n, ty, dataclasses.field(default_factory=f)) for n, ty, f in extra]
    for name, base, suffix in fields:
        ty, factory = _field_type(base, suffix)
        spec.append((name, ty, dataclasses.field(default_factory=factory)))
    if not fields:
        # An empty ROS type still has one byte on the wire.
        spec.append(("structure_needs_at_least_one_member", t.uint8, dataclasses.field(default=0)))
    cls_name = typename.replace("::", "_")
    cls = pytypes.new_class(cls_name, (IdlStruct,), {"typename": typename},
                            lambda ns: ns.update({"__annotations__": {n: ty for n, ty, _ in spec}}))
    for n, _, f in spec:
        setattr(cls, n, f)
    cls = dataclasses.dataclass(cls)
    return annotate.final(cls)


def msg_type(ros_type):
    """The IDL struct of message `pkg/Type`."""
    if ros_type not in _made:
        package, name = ros_type.split("/")
        text = _definition(package, "msg", name)
        _made[ros_type] = _struct(f"{package}::msg::dds_::{name}_", _fields(text, package))
    return _made[ros_type]


HEADER = [("client_guid", t.uint64, int), ("sequence", t.int64, int)]


def _service(ros_type, part):
    key = (ros_type, part)
    if key not in _made:
        package, name = ros_type.split("/")
        sections = [sec for sec in _definition(package, "srv", name).split("---")]
        suffix = "Request" if part == 0 else "Response"
        _made[key] = _struct(f"{package}::srv::dds_::{name}_{suffix}_", _fields(sections[part], package), HEADER)
    return _made[key]


def request_type(ros_type):
    """The request struct of service `pkg/Type`, with the Cyclone header."""
    return _service(ros_type, 0)


def reply_type(ros_type):
    """The reply struct of service `pkg/Type`, with the Cyclone header."""
    return _service(ros_type, 1)
