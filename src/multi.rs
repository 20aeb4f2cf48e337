//! Several mobile objects, positioned one after another (no ROS): a task
//! declares `mobiles:` instead of `mobile:`, and a constraint may tie an
//! object's element to a fixed object's or to an earlier mobile object's.
//! The order comes from those dependencies (a cycle is an error naming the
//! objects); each object is solved as a single-object [`Task`] whose fixed
//! objects are the task's plus the earlier mobile objects it refers to,
//! placed at the pose chosen for them. The answer is the tree of choices:
//! for each solution of the first object, the solutions of the second, and
//! so on. An under-constrained earlier object is placed at its
//! representative.

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use thiserror::Error;

use crate::solver::SolveReport;
use crate::task::{Compiled, ConstraintSpec, ObjectSpec, PoseSpec, Task, TaskError};

/// Most nodes (object solutions) a tree may have.
pub const MAX_TREE: usize = 4096;
/// Most mobile objects in a task.
pub const MAX_MOBILES: usize = 16;

/// A task with several mobile objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultiTask {
    /// Task name.
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The mobile objects (any order: the dependencies decide it).
    pub mobiles: Vec<ObjectSpec>,
    /// The fixed objects.
    pub fixed: Vec<ObjectSpec>,
    /// The constraints: `mobile` names an element of the object it
    /// positions; `fixed` one of a fixed object or of another mobile object,
    /// which is then positioned first.
    pub constraints: Vec<ConstraintSpec>,
    /// Reference poses by mobile object name (optional each).
    #[serde(default, skip_serializing_if = "HashMap::is_empty")]
    pub references: HashMap<String, PoseSpec>,
}

/// Why a multi-object task is refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MultiError {
    /// The file cannot be read or parsed.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// A constraint names an element no object has, or ties an object to
    /// itself.
    #[error("constraints[{index}].{field}: {message}")]
    Constraint {
        /// Index of the constraint.
        index: usize,
        /// `mobile` or `fixed`.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The objects depend on each other in a cycle.
    #[error("mobile objects {0:?} depend on each other in a cycle: each is positioned relative to the next")]
    Cycle(Vec<String>),
    /// An object's own task is wrong.
    #[error("mobile object '{object}': {source}")]
    Object {
        /// The object.
        object: String,
        /// Its task's error.
        source: Box<TaskError>,
    },
    /// The solver refused an object's task.
    #[error("mobile object '{object}': {message}")]
    Solve {
        /// The object.
        object: String,
        /// The solver's error.
        message: String,
    },
    /// Too many objects or combinations.
    #[error("{0}")]
    TooLarge(String),
}

/// One object's solve under the choices made for the objects before it.
#[derive(Debug, Clone)]
pub struct Level {
    /// The object.
    pub object: String,
    /// Its task, with the earlier objects placed.
    pub task: Task,
    /// Its compiled task.
    pub compiled: Compiled,
    /// The solve.
    pub report: SolveReport,
    /// For each solution, in order: the next object's level (`None` for
    /// the last object).
    pub next: Vec<Option<Level>>,
}

impl Level {
    /// How many object solutions the tree holds from here.
    pub fn size(&self) -> usize {
        self.report.solutions.len() + self.next.iter().flatten().map(|l| l.size()).sum::<usize>()
    }

    /// Every complete choice from here: one solution index per object, and
    /// the poses (representatives) chosen.
    pub fn paths(&self) -> Vec<Vec<(usize, Isometry3<f64>)>> {
        let mut out = Vec::new();
        for (i, s) in self.report.solutions.iter().enumerate() {
            let here = (i, s.representative);
            match &self.next[i] {
                None => out.push(vec![here]),
                Some(l) => {
                    for mut p in l.paths() {
                        p.insert(0, here);
                        out.push(p);
                    }
                }
            }
        }
        out
    }
}

/// The order the objects are positioned in.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Mobile object names in the order they are positioned.
    pub order: Vec<String>,
}

impl MultiTask {
    /// Reads and parses a file with `mobiles:`.
    pub fn load(path: &Path) -> Result<Self, MultiError> {
        let file = path.display().to_string();
        let text = crate::task::read_text(path).map_err(|message| MultiError::File {
            file: file.clone(),
            message,
        })?;
        Self::parse(&text, &file)
    }

    /// Parses task YAML with `mobiles:`.
    pub fn parse(text: &str, file: &str) -> Result<Self, MultiError> {
        serde_yaml::from_str(text).map_err(|e| MultiError::File {
            file: file.to_string(),
            message: e.to_string(),
        })
    }

    /// Whether a task file's text declares several mobile objects.
    pub fn is_multi(text: &str) -> bool {
        serde_yaml::from_str::<serde_yaml::Value>(text)
            .ok()
            .and_then(|v| v.get("mobiles").cloned())
            .is_some()
    }

    /// The object each element id belongs to, and whether it is mobile.
    fn owners(&self) -> HashMap<&str, (&str, bool)> {
        let mut m = HashMap::new();
        for o in &self.mobiles {
            for e in &o.elements {
                m.insert(e.id.as_str(), (o.name.as_str(), true));
            }
        }
        for o in &self.fixed {
            for e in &o.elements {
                m.insert(e.id.as_str(), (o.name.as_str(), false));
            }
        }
        m
    }

    /// The order the objects are positioned in: each after every mobile
    /// object its constraints refer to (declaration order among equals).
    pub fn plan(&self) -> Result<Plan, MultiError> {
        if self.mobiles.is_empty() || self.mobiles.len() > MAX_MOBILES {
            return Err(MultiError::TooLarge(format!(
                "mobiles: {} objects, a task has 1 to {MAX_MOBILES}",
                self.mobiles.len()
            )));
        }
        let owners = self.owners();
        let mut after: HashMap<&str, HashSet<&str>> = HashMap::new();
        for (index, c) in self.constraints.iter().enumerate() {
            let bad = |field, message: String| MultiError::Constraint {
                index,
                field,
                message,
            };
            let (m, is_mobile) = *owners
                .get(c.mobile.as_str())
                .ok_or_else(|| bad("mobile", format!("unknown element id '{}'", c.mobile)))?;
            if !is_mobile {
                return Err(bad(
                    "mobile",
                    format!("'{}' is an element of fixed object '{m}': name the positioned object's element here", c.mobile),
                ));
            }
            let (f, f_mobile) = *owners
                .get(c.fixed.as_str())
                .ok_or_else(|| bad("fixed", format!("unknown element id '{}'", c.fixed)))?;
            if f == m {
                return Err(bad(
                    "fixed",
                    format!("'{}' is an element of '{m}' itself", c.fixed),
                ));
            }
            if f_mobile {
                after.entry(m).or_default().insert(f);
            }
        }
        // Kahn's algorithm, declaration order first.
        let mut order: Vec<String> = Vec::new();
        let mut left: Vec<&str> = self.mobiles.iter().map(|o| o.name.as_str()).collect();
        while !left.is_empty() {
            let ready = left.iter().position(|o| {
                after
                    .get(o)
                    .is_none_or(|deps| deps.iter().all(|d| order.iter().any(|x| x == d)))
            });
            match ready {
                Some(i) => order.push(left.remove(i).to_string()),
                None => {
                    return Err(MultiError::Cycle(
                        left.iter().map(|s| s.to_string()).collect(),
                    ))
                }
            }
        }
        Ok(Plan { order })
    }

    /// Object `name`'s own task, with the earlier mobile objects in
    /// `placed` as fixed objects at their chosen poses.
    pub fn object_task(&self, name: &str, placed: &HashMap<String, Isometry3<f64>>) -> Task {
        let owners = self.owners();
        let mobile = self
            .mobiles
            .iter()
            .find(|o| o.name == name)
            .cloned()
            .expect("object_task of a planned object");
        let constraints: Vec<ConstraintSpec> = self
            .constraints
            .iter()
            .filter(|c| {
                owners
                    .get(c.mobile.as_str())
                    .is_some_and(|(o, _)| *o == name)
            })
            .cloned()
            .collect();
        let used: HashSet<&str> = constraints
            .iter()
            .filter_map(|c| owners.get(c.fixed.as_str()).map(|(o, _)| *o))
            .collect();
        let mut fixed = self.fixed.clone();
        for o in &self.mobiles {
            if used.contains(o.name.as_str()) {
                let pose = placed
                    .get(&o.name)
                    .copied()
                    .unwrap_or_else(Isometry3::identity);
                fixed.push(ObjectSpec {
                    name: o.name.clone(),
                    pose: PoseSpec::from_isometry(&pose),
                    elements: o.elements.clone(),
                });
            }
        }
        Task {
            name: format!("{}/{name}", self.name),
            description: String::new(),
            mobile,
            fixed,
            constraints,
            reference: self.references.get(name).copied(),
        }
    }

    /// Solves every object in order, for every choice before it: the tree.
    pub fn solve(&self) -> Result<(Plan, Level), MultiError> {
        let plan = self.plan()?;
        for name in self.references.keys() {
            if !self.mobiles.iter().any(|o| &o.name == name) {
                return Err(MultiError::TooLarge(format!(
                    "references: '{name}' is not a mobile object"
                )));
            }
        }
        let mut budget = MAX_TREE;
        let level = self.solve_level(&plan.order, 0, &HashMap::new(), &mut budget)?;
        Ok((plan, level))
    }

    fn solve_level(
        &self,
        order: &[String],
        k: usize,
        placed: &HashMap<String, Isometry3<f64>>,
        budget: &mut usize,
    ) -> Result<Level, MultiError> {
        let name = &order[k];
        let task = self.object_task(name, placed);
        let object = |source| MultiError::Object {
            object: name.clone(),
            source: Box::new(source),
        };
        let compiled = task.compile(&task.name).map_err(object)?;
        let report = compiled.solve().map_err(|e| MultiError::Solve {
            object: name.clone(),
            message: e.to_string(),
        })?;
        let n = report.solutions.len();
        *budget = budget.checked_sub(n).ok_or_else(|| {
            MultiError::TooLarge(format!(
                "the tree of choices has more than {MAX_TREE} object solutions"
            ))
        })?;
        let mut next = Vec::with_capacity(n);
        for s in &report.solutions {
            next.push(if k + 1 < order.len() {
                let mut p = placed.clone();
                p.insert(name.clone(), s.representative);
                Some(self.solve_level(order, k + 1, &p, budget)?)
            } else {
                None
            });
        }
        Ok(Level {
            object: name.clone(),
            task,
            compiled,
            report,
            next,
        })
    }
}

/// A multi-object task guided on its first object: each later object is
/// re-solved wherever the guided one is (as for a moving fixed object),
/// each on its solution nearest where it was.
#[derive(Debug, Clone)]
pub struct Following {
    /// The task.
    pub multi: MultiTask,
    /// Its objects in order ([`MultiTask::plan`]); the first is guided.
    pub order: Vec<String>,
}

impl Following {
    /// The task, guided on the first object of its plan; that object's own
    /// task.
    pub fn new(multi: MultiTask) -> Result<(Self, Task), MultiError> {
        let order = multi.plan()?.order;
        let first = multi.object_task(&order[0], &HashMap::new());
        Ok((Following { multi, order }, first))
    }

    /// The guided object at `target` and every later one solved after it,
    /// each on its solution nearest its pose in `last` (or its first): the
    /// poses, in order, as far as they go, and why the next one has none.
    pub fn place(
        &self,
        target: &Isometry3<f64>,
        last: &HashMap<String, Isometry3<f64>>,
    ) -> (Vec<(String, Isometry3<f64>)>, Option<String>) {
        let first = &self.order[0];
        let mut placed = HashMap::new();
        placed.insert(first.clone(), *target);
        let mut poses = vec![(first.clone(), *target)];
        for name in &self.order[1..] {
            let task = self.multi.object_task(name, &placed);
            let why = |e: &dyn std::fmt::Display| format!("multi-object task: '{name}': {e}");
            let report = match task.compile(&task.name).map(|c| c.solve()) {
                Ok(Ok(r)) => r,
                Ok(Err(e)) => return (poses, Some(why(&e))),
                Err(e) => return (poses, Some(why(&e))),
            };
            let pick = last.get(name).and_then(|x| report.nearest(x)).unwrap_or(0);
            let Some(s) = report.solutions.get(pick) else {
                let none = format!(
                    "multi-object task: '{name}' has no solution with '{first}' at the target"
                );
                return (poses, Some(none));
            };
            placed.insert(name.clone(), s.representative);
            poses.push((name.clone(), s.representative));
        }
        (poses, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};

    fn tray_cup() -> MultiTask {
        let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        MultiTask::load(&root.join("config/tasks/multi/tray_cup.yaml")).unwrap()
    }

    #[test]
    fn the_tray_is_placed_first_and_the_cup_stands_on_its_spot() {
        let t = tray_cup();
        let (plan, tree) = t.solve().unwrap();
        assert_eq!(plan.order, ["tray", "cup"]);
        assert_eq!(tree.object, "tray");
        assert_eq!(tree.report.solutions.len(), 1);
        let tray = tree.report.solutions[0].representative;
        // By construction: 0.05 m in from x = 1, 0.1 m behind y = 0, on z = 0.75.
        let corner = tray * Point3::origin();
        assert!(
            (corner - Point3::new(1.05, 0.1, 0.75)).norm() < 1e-9,
            "{corner}"
        );
        assert!((tray.rotation * Vector3::z() - Vector3::z()).norm() < 1e-9);
        let cups = tree.next[0].as_ref().unwrap();
        assert_eq!(cups.object, "cup");
        assert!(!cups.report.solutions.is_empty());
        let spot = tray * Point3::new(0.3, 0.15, 0.02);
        for s in &cups.report.solutions {
            assert_eq!(s.dof(), 1, "the cup turns about its axis");
            for theta in [-3.0, -1.0, 0.0, 0.5, 2.5] {
                let Some(p) = s.instance(&[theta]) else {
                    continue;
                };
                assert!((p * Point3::origin() - spot).norm() < 1e-9);
                assert!((p.rotation * Vector3::z() - Vector3::z()).norm() < 1e-9);
            }
        }
        assert_eq!(tree.size(), 1 + cups.report.solutions.len());
        assert_eq!(tree.paths().len(), cups.report.solutions.len());
    }

    #[test]
    fn the_later_object_follows_the_earlier_ones_choice() {
        let mut t = tray_cup();
        // Move the table: both follow.
        t.fixed[0].pose.position = [2.0, 1.0, 0.0];
        let (_, tree) = t.solve().unwrap();
        let tray = tree.report.solutions[0].representative;
        let spot = tray * Point3::new(0.3, 0.15, 0.02);
        assert!(
            (spot - Point3::new(2.35, 1.25, 0.77)).norm() < 1e-9,
            "{spot}"
        );
        let cup = tree.next[0].as_ref().unwrap().report.solutions[0].representative;
        assert!((cup * Point3::origin() - spot).norm() < 1e-9);
    }

    #[test]
    fn cycles_unknown_ids_and_self_references_are_named() {
        let mut t = tray_cup();
        t.constraints.push(ConstraintSpec {
            mobile: "tray_front".into(),
            fixed: "cup_centre".into(),
            ..t.constraints[4].clone()
        });
        let e = t.plan().unwrap_err();
        assert!(
            matches!(&e, MultiError::Cycle(objs) if objs.len() == 2),
            "{e}"
        );
        assert!(
            e.to_string().contains("\"cup\"") && e.to_string().contains("\"tray\""),
            "{e}"
        );
        let mut t = tray_cup();
        t.constraints[0].fixed = "nowhere".into();
        let e = t.plan().unwrap_err();
        assert!(
            e.to_string()
                .starts_with("constraints[0].fixed: unknown element id 'nowhere'"),
            "{e}"
        );
        let mut t = tray_cup();
        t.constraints[4].fixed = "cup_bottom".into();
        let e = t.plan().unwrap_err();
        assert!(e.to_string().contains("itself"), "{e}");
        let mut t = tray_cup();
        t.constraints[0].mobile = "table_top".into();
        let e = t.plan().unwrap_err();
        assert!(e.to_string().contains("fixed object 'table'"), "{e}");
    }

    #[test]
    fn the_later_objects_are_placed_where_the_guided_one_is() {
        let (following, first) = Following::new(tray_cup()).unwrap();
        assert_eq!(following.order, ["tray", "cup"]);
        assert_eq!(first.mobile.name, "tray");
        // The tray guided somewhere else than its solution: moved along x.
        let tray = tray_cup().solve().unwrap().1.report.solutions[0].representative;
        let moved = Isometry3::translation(0.2, -0.1, 0.0) * tray;
        let (poses, problem) = following.place(&moved, &HashMap::new());
        assert_eq!(problem, None);
        assert_eq!(poses.len(), 2);
        assert_eq!(poses[0], ("tray".to_string(), moved));
        let (name, cup) = &poses[1];
        assert_eq!(name, "cup");
        // On its spot of the moved tray, upright.
        let spot = moved * Point3::new(0.3, 0.15, 0.02);
        assert!((cup * Point3::origin() - spot).norm() < 1e-9, "{cup}");
        assert!((cup.rotation * Vector3::z() - Vector3::z()).norm() < 1e-9);
        // Nearest its last pose: the same pose again.
        let last = HashMap::from([("cup".to_string(), *cup)]);
        let (again, _) = following.place(&moved, &last);
        assert!((again[1].1.translation.vector - cup.translation.vector).norm() < 1e-9);
    }
}
