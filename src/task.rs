//! The task file format (YAML, serde): named objects, their elements and
//! the constraints between them. Shared by the `pmf` CLI and the node.
//!
//! ```yaml
//! name: painting
//! mobile:
//!   name: nozzle
//!   elements:
//!     - { id: nozzle_plane, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
//! fixed:
//!   - name: wall
//!     pose: { position: [1.0, 0, 0], orientation: [0, 0, 0, 1] }   # x y z w
//!     elements:
//!       - { id: wall_plane, kind: plane, point: [0, 0, 0], normal: [-1, 0, 0] }
//! constraints:
//!   - { relation: distance, mobile: nozzle_plane, fixed: wall_plane, value: 0.2, side: positive, sense: opposed }
//! reference: { position: [0.5, 0, 0.5], orientation: [0, 0, 0, 1] }
//! ```
//!
//! Units: metres and radians. `sense` is `either` (default), `aligned` or
//! `opposed`; `side` is `either` (default), `positive` or `negative`.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;
use thiserror::Error;

use crate::catalogue::{Constraint, Relation, Sense, Side};
use crate::geometry::{Element, ElementKind, GeometryError, Line, Plane};
use crate::solver::{Problem, SolveError, SolveOptions, SolveReport};

/// A pose: position (metres) and orientation quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position (metres).
    #[serde(default)]
    pub position: [f64; 3],
    /// Orientation quaternion `[x, y, z, w]` (must be unit length).
    #[serde(default = "identity_quat")]
    pub orientation: [f64; 4],
}

fn identity_quat() -> [f64; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

impl Default for PoseSpec {
    fn default() -> Self {
        PoseSpec {
            position: [0.0; 3],
            orientation: identity_quat(),
        }
    }
}

/// Tolerance on the norm of a quaternion given as unit (|‖q‖ − 1|).
pub const QUATERNION_NORM_TOL: f64 = 1e-6;

impl PoseSpec {
    /// The pose as an isometry; rejects NaN and non-unit quaternions.
    pub fn to_isometry(&self) -> Result<Isometry3<f64>, String> {
        let [x, y, z, w] = self.orientation;
        if !self
            .position
            .iter()
            .chain(self.orientation.iter())
            .all(|v| v.is_finite())
        {
            return Err("pose has a non-finite component".into());
        }
        let q = Quaternion::new(w, x, y, z);
        let n = q.norm();
        if (n - 1.0).abs() > QUATERNION_NORM_TOL {
            return Err(format!("orientation quaternion has norm {n}, not 1"));
        }
        Ok(Isometry3::from_parts(
            Translation3::new(self.position[0], self.position[1], self.position[2]),
            UnitQuaternion::new_normalize(q),
        ))
    }

    /// From an isometry.
    pub fn from_isometry(x: &Isometry3<f64>) -> Self {
        let q = x.rotation.quaternion();
        PoseSpec {
            position: [x.translation.x, x.translation.y, x.translation.z],
            orientation: [q.i, q.j, q.k, q.w],
        }
    }
}

/// One element of an object, in that object's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementSpec {
    /// Unique id across the task.
    pub id: String,
    /// `point`, `line` or `plane`.
    pub kind: ElementKind,
    /// Position (metres): the point, a point on the line, a point on the plane.
    pub point: [f64; 3],
    /// Line direction (need not be unit; must be non-zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
    /// Plane normal (need not be unit; must be non-zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
}

/// An object: a name, a pose in the world (fixed objects) and elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Object name.
    pub name: String,
    /// Pose of the object frame in the world (fixed objects; ignored for
    /// the mobile object).
    #[serde(default)]
    pub pose: PoseSpec,
    /// Elements in the object's frame.
    pub elements: Vec<ElementSpec>,
}

/// One constraint, by element ids.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// The relation.
    pub relation: Relation,
    /// Mobile element id.
    pub mobile: String,
    /// Fixed element id.
    pub fixed: String,
    /// Distance (metres) or angle (radians).
    #[serde(default)]
    pub value: f64,
    /// Sense, for parallel-type relations.
    #[serde(default)]
    pub sense: Sense,
    /// Side, for distances to planes.
    #[serde(default)]
    pub side: Side,
}

/// A whole task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Task name.
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The mobile object.
    pub mobile: ObjectSpec,
    /// The fixed objects.
    pub fixed: Vec<ObjectSpec>,
    /// The constraints.
    pub constraints: Vec<ConstraintSpec>,
    /// Optional reference pose of the mobile frame: each solution's
    /// representative is its pose nearest to it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<PoseSpec>,
}

/// A task error, naming where it is.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TaskError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// File.
        file: String,
        /// OS message.
        message: String,
    },
    /// The YAML does not parse into a task.
    #[error("{file}: {message}")]
    Parse {
        /// File.
        file: String,
        /// Parser message (with line and column).
        message: String,
    },
    /// An entry is invalid. Fix: see the message; `entry` and `field` say
    /// where.
    #[error("{file}: {entry}: field '{field}': {message}")]
    Invalid {
        /// File (or "request").
        file: String,
        /// The entry, structured (so a caller can map it to its own paths).
        entry: Entry,
        /// Field name.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// Where in a task an error is.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Entry {
    /// `mobile.elements[index]`, with its id.
    MobileElement {
        /// Index in the mobile object's element list.
        index: usize,
        /// Its id.
        id: String,
    },
    /// `fixed[index]`, with its name.
    FixedObject {
        /// Index in the fixed object list.
        index: usize,
        /// Its name.
        name: String,
    },
    /// `fixed[object].elements[index]`, with its id.
    FixedElement {
        /// Index of its object.
        object: usize,
        /// Index in that object's element list.
        index: usize,
        /// Its id.
        id: String,
    },
    /// `constraints[index]`.
    Constraint(usize),
    /// The constraint list as a whole.
    Constraints,
    /// The reference pose.
    Reference,
}

impl std::fmt::Display for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Entry::MobileElement { index, id } => write!(f, "mobile.elements[{index}] ('{id}')"),
            Entry::FixedObject { index, name } => write!(f, "fixed[{index}] ('{name}')"),
            Entry::FixedElement { object, index, id } => {
                write!(f, "fixed[{object}].elements[{index}] ('{id}')")
            }
            Entry::Constraint(i) => write!(f, "constraints[{i}]"),
            Entry::Constraints => f.write_str("constraints"),
            Entry::Reference => f.write_str("reference"),
        }
    }
}

/// A task turned into a problem, with the ids for reporting.
#[derive(Debug, Clone)]
pub struct Compiled {
    /// The problem (fixed elements in the world frame).
    pub problem: Problem,
    /// Reference pose, if any.
    pub reference: Option<Isometry3<f64>>,
    /// Mobile element ids, by index.
    pub mobile_ids: Vec<String>,
    /// Fixed element ids, by index.
    pub fixed_ids: Vec<String>,
    /// Object name of each fixed element.
    pub fixed_objects: Vec<String>,
}

/// Largest task or sequence file read (bytes).
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// Reads a text file of at most [`MAX_FILE_BYTES`] that is a regular file
/// (a client may name any path: `/dev/zero` must not be read forever).
pub fn read_text(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "{} bytes, more than the limit of {MAX_FILE_BYTES}",
            meta.len()
        ));
    }
    std::fs::read_to_string(path).map_err(|e| e.to_string())
}

impl Task {
    /// Reads and parses a task file.
    pub fn load(path: &Path) -> Result<Task, TaskError> {
        let file = path.display().to_string();
        let text = read_text(path).map_err(|message| TaskError::Io {
            file: file.clone(),
            message,
        })?;
        Task::parse(&text, &file)
    }

    /// Parses task YAML; `file` names the source in errors.
    pub fn parse(text: &str, file: &str) -> Result<Task, TaskError> {
        serde_yaml::from_str(text).map_err(|e| TaskError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })
    }

    /// Validates the task and builds the problem. `file` names the source
    /// in errors. The problem is validated here, once
    /// ([`crate::solver::validate`]); [`Compiled::solve`] does not check it
    /// again.
    pub fn compile(&self, file: &str) -> Result<Compiled, TaskError> {
        let invalid = |entry: Entry, field: &'static str, message: String| TaskError::Invalid {
            file: file.to_string(),
            entry,
            field,
            message,
        };
        let mut ids = Ids::default();
        let mut mobile = Vec::new();
        for (index, e) in self.mobile.elements.iter().enumerate() {
            let entry = Entry::MobileElement {
                index,
                id: e.id.clone(),
            };
            ids.insert(&e.id, &entry)
                .map_err(|m| invalid(entry.clone(), "id", m))?;
            mobile.push(element(e).map_err(|(f, m)| invalid(entry, f, m))?);
        }
        let mobile_ids = ids.order.clone();
        let FixedElements {
            elements: fixed,
            ids: fixed_ids,
            objects: fixed_objects,
        } = self.fixed_elements(&mut ids, &invalid)?;
        let constraints = self
            .constraints
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mobile = index_of(&mobile_ids, &c.mobile, &fixed_ids, "fixed")
                    .map_err(|m| invalid(Entry::Constraint(i), "mobile", m))?;
                let fixed = index_of(&fixed_ids, &c.fixed, &mobile_ids, "mobile")
                    .map_err(|m| invalid(Entry::Constraint(i), "fixed", m))?;
                Ok(Constraint {
                    relation: c.relation,
                    mobile,
                    fixed,
                    value: c.value,
                    sense: c.sense,
                    side: c.side,
                })
            })
            .collect::<Result<Vec<_>, TaskError>>()?;
        let reference = self
            .reference
            .map(|r| r.to_isometry())
            .transpose()
            .map_err(|m| invalid(Entry::Reference, "reference", m))?;
        let problem = Problem {
            mobile,
            fixed,
            constraints,
        };
        crate::solver::validate(&problem).map_err(|e| {
            let (entry, field) = where_is(&e);
            invalid(entry, field, e.to_string())
        })?;
        Ok(Compiled {
            problem,
            reference,
            mobile_ids,
            fixed_ids,
            fixed_objects,
        })
    }

    /// The fixed elements in the world frame, their ids and the name of
    /// each one's object.
    fn fixed_elements(
        &self,
        ids: &mut Ids,
        invalid: &impl Fn(Entry, &'static str, String) -> TaskError,
    ) -> Result<FixedElements, TaskError> {
        let first = ids.order.len();
        let mut fixed = Vec::new();
        let mut objects = Vec::new();
        for (k, o) in self.fixed.iter().enumerate() {
            let pose = o.pose.to_isometry().map_err(|m| {
                let entry = Entry::FixedObject {
                    index: k,
                    name: o.name.clone(),
                };
                invalid(entry, "pose", m)
            })?;
            for (index, e) in o.elements.iter().enumerate() {
                let entry = Entry::FixedElement {
                    object: k,
                    index,
                    id: e.id.clone(),
                };
                ids.insert(&e.id, &entry)
                    .map_err(|m| invalid(entry.clone(), "id", m))?;
                let el = element(e).map_err(|(f, m)| invalid(entry, f, m))?;
                fixed.push(el.transformed(&pose));
                objects.push(o.name.clone());
            }
        }
        Ok(FixedElements {
            elements: fixed,
            ids: ids.order[first..].to_vec(),
            objects,
        })
    }
}

/// The fixed elements of a task, compiled.
struct FixedElements {
    /// In the world frame.
    elements: Vec<Element>,
    /// Their ids.
    ids: Vec<String>,
    /// The name of each one's object.
    objects: Vec<String>,
}

/// Element ids seen so far (unique across the task), in order.
#[derive(Default)]
struct Ids {
    first_use: HashMap<String, String>,
    order: Vec<String>,
}

impl Ids {
    /// Records `id` at `entry`; a duplicate is an error naming the first use.
    fn insert(&mut self, id: &str, entry: &Entry) -> Result<(), String> {
        if let Some(prev) = self.first_use.get(id) {
            return Err(format!("duplicate id, first used at {prev}"));
        }
        self.first_use.insert(id.to_string(), entry.to_string());
        self.order.push(id.to_string());
        Ok(())
    }
}

impl Compiled {
    /// Solves the compiled (already validated) problem, representatives
    /// nearest to its reference pose.
    pub fn solve(&self) -> Result<SolveReport, SolveError> {
        crate::solver::solve_validated(
            &self.problem,
            &SolveOptions {
                reference: self.reference,
            },
        )
    }
}

/// The index of element `id` among `ids` (the kind the constraint needs),
/// or a message, with a hint when it is an element of the `other` kind.
fn index_of(ids: &[String], id: &str, others: &[String], other: &str) -> Result<usize, String> {
    ids.iter().position(|x| x == id).ok_or_else(|| {
        let which = if other == "fixed" { "mobile" } else { "fixed" };
        let hint = if others.iter().any(|x| x == id) {
            format!(" (it is a {other} element)")
        } else {
            String::new()
        };
        format!("unknown {which} element id '{id}'{hint}")
    })
}

/// The entry and field a validation error of the problem is about.
fn where_is(e: &SolveError) -> (Entry, &'static str) {
    use crate::catalogue::ConstraintError as C;
    match e {
        SolveError::Constraint(c) => match c {
            C::Unsupported { index, .. } => (Entry::Constraint(*index), "relation"),
            C::BadValue { index, .. } => (Entry::Constraint(*index), "value"),
            C::ChoiceNotApplicable { index, field, .. } => (Entry::Constraint(*index), field),
            C::UnknownElement { index, which, .. } => (Entry::Constraint(*index), which),
        },
        _ => (Entry::Constraints, "constraints"),
    }
}

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn element(e: &ElementSpec) -> Result<Element, (&'static str, String)> {
    let p = Point3::from(vec3(e.point));
    let geo = |field: &'static str| move |g: GeometryError| (field, g.to_string());
    if !p.coords.iter().all(|x| x.is_finite()) {
        return Err(("point", "non-finite coordinate".into()));
    }
    match e.kind {
        ElementKind::Point => {
            if e.direction.is_some() || e.normal.is_some() {
                return Err(("kind", "a point has no direction or normal".into()));
            }
            Ok(Element::Point(p))
        }
        ElementKind::Line => {
            let d = e
                .direction
                .ok_or(("direction", "a line needs a direction".to_string()))?;
            if e.normal.is_some() {
                return Err(("normal", "a line has a direction, not a normal".into()));
            }
            Line::new(p, vec3(d))
                .map(Element::Line)
                .map_err(geo("direction"))
        }
        ElementKind::Plane => {
            let n = e
                .normal
                .ok_or(("normal", "a plane needs a normal".to_string()))?;
            if e.direction.is_some() {
                return Err(("direction", "a plane has a normal, not a direction".into()));
            }
            Plane::new(p, vec3(n))
                .map(Element::Plane)
                .map_err(geo("normal"))
        }
    }
}
