//! Wire ↔ core conversion, in one place. Incoming messages are checked
//! field by field; every error names the offending field as a path into
//! the request (`task.fixed_elements[3].direction`). The enum codes of the
//! `.msg` files are one table each, read both ways. The checks here are the
//! wire's own (codes, limits, finite numbers); the task itself is validated
//! once, by [`Task::compile`].

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use super::wire;
use pmf::catalogue::{Relation, Sense, Side};
use pmf::geometry::ElementKind;
use pmf::multi::MultiTask;
use pmf::solution::{Solution, Status};
use pmf::stamp::Stamp;
use pmf::task::{
    Compiled, ConstraintSpec, ElementSpec, Entry, ObjectSpec, PoseSpec, Task, TaskError,
    QUATERNION_NORM_TOL,
};

/// `Element.kind` codes.
const KIND_CODES: [(u8, ElementKind); 3] = [
    (0, ElementKind::Point),
    (1, ElementKind::Line),
    (2, ElementKind::Plane),
];
/// `Constraint.relation` codes.
const RELATION_CODES: [(u8, Relation); 5] = [
    (0, Relation::Coincident),
    (1, Relation::Distance),
    (2, Relation::Parallel),
    (3, Relation::Perpendicular),
    (4, Relation::Angle),
];
/// `Constraint.sense` codes.
const SENSE_CODES: [(u8, Sense); 3] =
    [(0, Sense::Either), (1, Sense::Aligned), (2, Sense::Opposed)];
/// `Constraint.side` codes.
const SIDE_CODES: [(u8, Side); 3] = [(0, Side::Either), (1, Side::Positive), (2, Side::Negative)];
/// `Solution.status` codes (and `Solve.Response.status`).
const STATUS_CODES: [(u8, Status); 5] = [
    (0, Status::WellConstrained),
    (1, Status::UnderConstrained),
    (2, Status::Redundant),
    (3, Status::Incompatible),
    (4, Status::NotDecoupled),
];

/// The value of wire code `code` in `table`, or an error naming `field`,
/// the code and the valid ones.
fn decode<T: Copy>(
    table: &[(u8, T)],
    field: String,
    what: &str,
    code: u8,
) -> Result<T, FieldError> {
    table
        .iter()
        .find(|(c, _)| *c == code)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names = table.iter().map(|(c, _)| c.to_string()).collect::<Vec<_>>();
            err(
                field,
                format!("unknown {what} {code} ({})", names.join(", ")),
            )
        })
}

/// The wire code of `value` in `table`.
fn encode<T: PartialEq>(table: &[(u8, T)], value: T) -> u8 {
    table
        .iter()
        .find(|(_, v)| *v == value)
        .map_or(u8::MAX, |(c, _)| *c)
}

/// Most elements (mobile + fixed) one request may carry.
pub const MAX_ELEMENTS: usize = 256;
/// Most fixed objects one request may carry.
pub const MAX_OBJECTS: usize = 64;
/// Longest id, name or frame id accepted (bytes), in requests and topic
/// messages: a longer one is refused (or the message dropped and counted),
/// never echoed into the status and the log.
pub const MAX_NAME_BYTES: usize = 256;

/// `name` (the field `field`) within [`MAX_NAME_BYTES`].
pub fn check_name(field: &str, name: &str) -> Result<(), FieldError> {
    if name.len() > MAX_NAME_BYTES {
        return Err(err(
            field,
            format!("{} bytes exceed the limit of {MAX_NAME_BYTES}", name.len()),
        ));
    }
    Ok(())
}

/// A rejected request: the field path and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Path of the field, e.g. `task.constraints[2].mobile_element`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

fn err(field: impl Into<String>, message: impl Into<String>) -> FieldError {
    FieldError {
        field: field.into(),
        message: message.into(),
    }
}

fn finite3(field: &str, v: [f64; 3]) -> Result<[f64; 3], FieldError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(err(field, format!("non-finite value {v:?}")))
    }
}

/// A wire pose as an isometry: finite, unit quaternion (within
/// [`QUATERNION_NORM_TOL`]).
pub fn pose_from_wire(field: &str, p: &wire::Pose) -> Result<Isometry3<f64>, FieldError> {
    let t = finite3(
        &format!("{field}.position"),
        [p.position.x, p.position.y, p.position.z],
    )?;
    let o = &p.orientation;
    let q = [o.x, o.y, o.z, o.w];
    if !q.iter().all(|x| x.is_finite()) {
        return Err(err(
            format!("{field}.orientation"),
            format!("non-finite value {q:?}"),
        ));
    }
    let quat = Quaternion::new(o.w, o.x, o.y, o.z);
    let n = quat.norm();
    if (n - 1.0).abs() > QUATERNION_NORM_TOL {
        return Err(err(
            format!("{field}.orientation"),
            format!("quaternion norm {n} is not 1"),
        ));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::new_normalize(quat),
    ))
}

/// An isometry as a wire pose.
pub fn pose_to_wire(x: &Isometry3<f64>) -> wire::Pose {
    let q = x.rotation.quaternion();
    wire::Pose {
        position: wire::Point {
            x: x.translation.x,
            y: x.translation.y,
            z: x.translation.z,
        },
        orientation: wire::Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

fn spec_pose(x: &Isometry3<f64>) -> PoseSpec {
    PoseSpec::from_isometry(x)
}

fn element(field: &str, e: &wire::Element) -> Result<ElementSpec, FieldError> {
    if e.id.is_empty() {
        return Err(err(format!("{field}.id"), "empty id"));
    }
    check_name(&format!("{field}.id"), &e.id)?;
    check_name(&format!("{field}.object_id"), &e.object_id)?;
    let kind = decode(&KIND_CODES, format!("{field}.kind"), "kind", e.kind)?;
    let point = finite3(
        &format!("{field}.position"),
        [e.position.x, e.position.y, e.position.z],
    )?;
    let d = [e.direction.x, e.direction.y, e.direction.z];
    let (direction, normal) = match kind {
        ElementKind::Point => (None, None),
        _ => {
            let d = finite3(&format!("{field}.direction"), d)?;
            let n2: f64 = d.iter().map(|x| x * x).sum();
            if n2 < pmf::tol::ZERO_NORM_SQ {
                return Err(err(
                    format!("{field}.direction"),
                    "zero-length direction/normal",
                ));
            }
            if kind == ElementKind::Line {
                (Some(d), None)
            } else {
                (None, Some(d))
            }
        }
    };
    Ok(ElementSpec {
        id: e.id.clone(),
        kind,
        point,
        direction,
        normal,
    })
}

/// Converts and compiles a wire task. Every error names a field of the
/// request.
pub fn task_from_wire(t: &wire::Task) -> Result<(Task, Compiled), FieldError> {
    check_limits(t)?;
    if !t.mobile_objects.is_empty() {
        return Err(err(
            "task.mobile_objects",
            format!(
                "{} mobile objects: this positions one (leave mobile_objects empty); solve takes several",
                t.mobile_objects.len()
            ),
        ));
    }
    check_name("task.name", &t.name)?;
    check_name("task.mobile_object", &t.mobile_object)?;
    let mobile = t
        .mobile_elements
        .iter()
        .enumerate()
        .map(|(i, e)| element(&format!("task.mobile_elements[{i}]"), e))
        .collect::<Result<Vec<_>, _>>()?;
    let (objects, origin) = fixed_objects(t)?;
    let constraints = constraints_from_wire(t)?;
    let reference = if t.has_reference {
        Some(spec_pose(&pose_from_wire("task.reference", &t.reference)?))
    } else {
        None
    };
    let task = Task {
        name: t.name.clone(),
        description: String::new(),
        mobile: ObjectSpec {
            name: t.mobile_object.clone(),
            pose: PoseSpec::default(),
            elements: mobile,
        },
        fixed: objects,
        constraints,
        reference,
    };
    let compiled = task.compile("request").map_err(|e| match e {
        TaskError::Invalid {
            entry,
            field,
            message,
            ..
        } => err(wire_path(&entry, field, &origin), message),
        other => err("task", other.to_string()),
    })?;
    Ok((task, compiled))
}

/// Converts a wire task with several mobile objects (`mobile_objects`).
/// Every error names a field of the request; the solve's own errors
/// ([`pmf::multi::MultiError`]) come later.
pub fn multi_from_wire(t: &wire::Task) -> Result<MultiTask, FieldError> {
    check_limits(t)?;
    check_name("task.name", &t.name)?;
    if t.mobile_objects.len() > pmf::multi::MAX_MOBILES {
        return Err(err(
            "task.mobile_objects",
            format!(
                "{} objects exceed the limit of {}",
                t.mobile_objects.len(),
                pmf::multi::MAX_MOBILES
            ),
        ));
    }
    let mut mobiles: Vec<ObjectSpec> = Vec::new();
    for (k, id) in t.mobile_objects.iter().enumerate() {
        check_name(&format!("task.mobile_objects[{k}]"), id)?;
        if id.is_empty() || mobiles.iter().any(|o| &o.name == id) {
            return Err(err(
                format!("task.mobile_objects[{k}]"),
                format!("'{id}' is empty or given twice"),
            ));
        }
        mobiles.push(ObjectSpec {
            name: id.clone(),
            pose: PoseSpec::default(),
            elements: Vec::new(),
        });
    }
    for (i, e) in t.mobile_elements.iter().enumerate() {
        let f = format!("task.mobile_elements[{i}]");
        let spec = element(&f, e)?;
        let Some(o) = mobiles.iter_mut().find(|o| o.name == e.object_id) else {
            return Err(err(
                format!("{f}.object_id"),
                format!("'{}' is not one of mobile_objects", e.object_id),
            ));
        };
        o.elements.push(spec);
    }
    let (fixed, _) = fixed_objects(t)?;
    let constraints = constraints_from_wire(t)?;
    let mut references = std::collections::HashMap::new();
    if !t.mobile_references.is_empty() {
        if t.mobile_references.len() != mobiles.len() {
            return Err(err(
                "task.mobile_references",
                format!(
                    "{} poses for {} mobile objects (give one each, or none)",
                    t.mobile_references.len(),
                    mobiles.len()
                ),
            ));
        }
        for (k, (o, p)) in mobiles.iter().zip(&t.mobile_references).enumerate() {
            let pose = pose_from_wire(&format!("task.mobile_references[{k}]"), p)?;
            references.insert(o.name.clone(), spec_pose(&pose));
        }
    }
    Ok(MultiTask {
        name: t.name.clone(),
        description: String::new(),
        mobiles,
        fixed,
        constraints,
        references,
    })
}

/// The task's constraints, each error naming `task.constraints[i]`.
fn constraints_from_wire(t: &wire::Task) -> Result<Vec<ConstraintSpec>, FieldError> {
    t.constraints
        .iter()
        .enumerate()
        .map(|(i, c)| constraint(&format!("task.constraints[{i}]"), c))
        .collect()
}

/// The request's sizes against the wire limits, before any conversion work.
fn check_limits(t: &wire::Task) -> Result<(), FieldError> {
    let n_el = t.mobile_elements.len() + t.fixed_elements.len();
    if n_el > MAX_ELEMENTS {
        return Err(err(
            "task.fixed_elements",
            format!("{n_el} elements exceed the limit of {MAX_ELEMENTS}"),
        ));
    }
    let n_obj = t.fixed_objects.len();
    if n_obj > MAX_OBJECTS {
        return Err(err(
            "task.fixed_objects",
            format!("{n_obj} objects exceed the limit of {MAX_OBJECTS}"),
        ));
    }
    let (n_c, limit) = (t.constraints.len(), pmf::solver::MAX_CONSTRAINTS);
    if n_c > limit {
        return Err(err(
            "task.constraints",
            format!("{n_c} constraints exceed the limit of {limit}"),
        ));
    }
    Ok(())
}

/// The fixed objects with their elements (the wire lists elements apart,
/// each naming its object; with at most one object the name may be empty).
/// Also the wire index of each object's elements, for error paths.
fn fixed_objects(t: &wire::Task) -> Result<(Vec<ObjectSpec>, Vec<Vec<usize>>), FieldError> {
    let mut objects: Vec<ObjectSpec> = Vec::new();
    for (k, o) in t.fixed_objects.iter().enumerate() {
        let f = format!("task.fixed_objects[{k}]");
        check_name(&format!("{f}.id"), &o.id)?;
        if objects.iter().any(|x| x.name == o.id) {
            return Err(err(
                format!("{f}.id"),
                format!("duplicate object id '{}'", o.id),
            ));
        }
        let pose = pose_from_wire(&format!("{f}.pose"), &o.pose)?;
        objects.push(ObjectSpec {
            name: o.id.clone(),
            pose: spec_pose(&pose),
            elements: vec![],
        });
    }
    let mut origin: Vec<Vec<usize>> = vec![Vec::new(); objects.len().max(1)];
    for (i, e) in t.fixed_elements.iter().enumerate() {
        let f = format!("task.fixed_elements[{i}]");
        let spec = element(&f, e)?;
        let k = if e.object_id.is_empty() && objects.len() <= 1 {
            if objects.is_empty() {
                objects.push(ObjectSpec {
                    name: "world".into(),
                    pose: PoseSpec::default(),
                    elements: vec![],
                });
            }
            0
        } else {
            let unknown = || {
                let message = format!("unknown fixed object '{}'", e.object_id);
                err(format!("{f}.object_id"), message)
            };
            objects
                .iter()
                .position(|o| o.name == e.object_id)
                .ok_or_else(unknown)?
        };
        objects[k].elements.push(spec);
        origin[k].push(i);
    }
    Ok((objects, origin))
}

/// One constraint: its codes decoded, its value finite.
fn constraint(f: &str, c: &wire::Constraint) -> Result<ConstraintSpec, FieldError> {
    check_name(&format!("{f}.mobile_element"), &c.mobile_element)?;
    check_name(&format!("{f}.fixed_element"), &c.fixed_element)?;
    let relation = decode(
        &RELATION_CODES,
        format!("{f}.relation"),
        "relation",
        c.relation,
    )?;
    let sense = decode(&SENSE_CODES, format!("{f}.sense"), "sense", c.sense)?;
    let side = decode(&SIDE_CODES, format!("{f}.side"), "side", c.side)?;
    if !c.value.is_finite() {
        return Err(err(
            format!("{f}.value"),
            format!("non-finite value {}", c.value),
        ));
    }
    Ok(ConstraintSpec {
        relation,
        mobile: c.mobile_element.clone(),
        fixed: c.fixed_element.clone(),
        value: c.value,
        sense,
        side,
    })
}

/// The request path of field `field` of a task entry (`origin[k][i]`: the
/// wire index of element `i` of fixed object `k`).
fn wire_path(entry: &Entry, field: &str, origin: &[Vec<usize>]) -> String {
    match entry {
        Entry::MobileElement { index, .. } => format!("task.mobile_elements[{index}].{field}"),
        Entry::FixedObject { index, .. } => format!("task.fixed_objects[{index}].{field}"),
        Entry::FixedElement { object, index, .. } => {
            match origin.get(*object).and_then(|o| o.get(*index)) {
                Some(i) => format!("task.fixed_elements[{i}].{field}"),
                None => format!("task ({entry}).{field}"),
            }
        }
        // The wire names a constraint's elements `mobile_element` and
        // `fixed_element`.
        Entry::Constraint(i) => match field {
            "mobile" | "fixed" => format!("task.constraints[{i}].{field}_element"),
            _ => format!("task.constraints[{i}].{field}"),
        },
        _ => format!("task.{field}"),
    }
}

/// Wire code of a status.
pub fn status_code(s: Status) -> u8 {
    encode(&STATUS_CODES, s)
}

/// A vector as a wire vector.
pub fn vector_to_wire(v: &nalgebra::Vector3<f64>) -> wire::Vector3 {
    wire::Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// A point (as a vector) as a wire point.
pub fn point_to_wire(v: &nalgebra::Vector3<f64>) -> wire::Point {
    wire::Point {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// A master pose message, checked: its frame must be `expected` (unless
/// that is empty) and its pose valid. Errors name the field.
pub fn master_from_wire(
    expected: &str,
    msg: &wire::PoseStamped,
) -> Result<Isometry3<f64>, FieldError> {
    check_name("master_pose.header.frame_id", &msg.header.frame_id)?;
    if !expected.is_empty() && msg.header.frame_id != expected {
        return Err(err(
            "master_pose.header.frame_id",
            format!(
                "'{}' is not the master frame '{expected}'",
                msg.header.frame_id
            ),
        ));
    }
    pose_from_wire("master_pose.pose", &msg.pose)
}

/// A solution's free parameters (names, units, valid ranges).
pub fn free_parameters_to_wire(s: &Solution) -> Vec<wire::FreeParameter> {
    s.params()
        .into_iter()
        .map(|p| wire::FreeParameter {
            name: p.name.to_string(),
            unit: p.unit.to_string(),
            lower: p.ranges.iter().map(|r| r.0).collect(),
            upper: p.ranges.iter().map(|r| r.1).collect(),
        })
        .collect()
}

/// A solution as a wire message.
pub fn solution_to_wire(s: &Solution) -> wire::Solution {
    let (rotation, translation) = s.describe();
    wire::Solution {
        status: status_code(s.status()),
        dof: s.dof() as u32,
        pose: pose_to_wire(&s.representative),
        rotation,
        translation,
        locus: s.locus_kind.to_string(),
        method: s.method().to_string(),
        parameters: free_parameters_to_wire(s),
        representative_parameters: s.representative_params.to_vec(),
        residual: s.residual,
        redundant: s.redundant.iter().map(|&i| i as u32).collect(),
        samples: Vec::new(),
    }
}
impl From<&wire::Time> for Stamp {
    fn from(t: &wire::Time) -> Self {
        Stamp {
            sec: t.sec,
            nanosec: t.nanosec,
        }
    }
}

impl From<&Stamp> for wire::Time {
    fn from(s: &Stamp) -> Self {
        wire::Time {
            sec: s.sec,
            nanosec: s.nanosec,
        }
    }
}
