//! The task session (no ROS): the active task, its solve, the selected
//! solution, selection (nearest a pose, nearest the reference, by index)
//! and re-solving when a fixed object moves. The node only locks, swaps
//! and publishes.
//!
//! "Branch" in the solver means a rewriting branch; here a task has
//! *solutions* (one branch can yield several), and one of them is selected.

use nalgebra::Isometry3;
use thiserror::Error;

use crate::solution::Solution;
use crate::solver::{SolveError, SolveReport};
use crate::task::{Compiled, PoseSpec, Task, TaskError};

/// Which solution of a solved task guidance follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Selection {
    /// The solution nearest to this pose of the mobile object (task frame).
    Nearest(Isometry3<f64>),
    /// The solution nearest to the task's reference pose.
    NearestReference,
    /// The solution with this index.
    Index(usize),
}

/// Why a task could not be made active. The previous one, if any, stays.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SessionError {
    /// The task does not compile. Fix: see the inner error.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The solver refused the problem. Fix: see the inner error.
    #[error("task: {0}")]
    Solve(#[from] SolveError),
    /// The selected index does not exist. Fix: choose an index below
    /// `count`.
    #[error("solution index {index} out of range ({count} solutions)")]
    IndexOutOfRange {
        /// The index asked for.
        index: usize,
        /// How many solutions the task has.
        count: usize,
    },
    /// Nearest-reference selection on a task without a reference pose.
    /// Fix: give the task a reference, or select otherwise.
    #[error("nearest-reference selection needs a task with a reference pose")]
    NoReference {
        /// How many solutions the task has.
        count: usize,
    },
    /// A pose for a fixed object the task does not have. Fix: name one of
    /// the task's fixed objects.
    #[error("the task has no fixed object '{name}'")]
    UnknownObject {
        /// The name given.
        name: String,
    },
}

/// A solved task and the solution guidance follows.
#[derive(Debug, Clone)]
pub struct Active {
    /// The task as given (kept for re-solving when fixed objects move).
    pub task: Task,
    /// Its compiled problem.
    pub compiled: Compiled,
    /// The solve.
    pub report: SolveReport,
    /// Index of the selected solution (0 when there is none).
    pub solution: usize,
}

impl Active {
    /// Solves a compiled task and selects a solution. A task without
    /// solution is still returned (guidance then reports it); a selection
    /// that cannot be honoured is an error.
    pub fn solve(
        task: Task,
        compiled: Compiled,
        selection: Selection,
    ) -> Result<Self, SessionError> {
        let report = compiled.solve()?;
        let count = report.solutions.len();
        let solution = if count == 0 {
            0
        } else {
            match selection {
                Selection::Index(index) if index < count => index,
                Selection::Index(index) => {
                    return Err(SessionError::IndexOutOfRange { index, count })
                }
                Selection::NearestReference => {
                    let r = compiled
                        .reference
                        .ok_or(SessionError::NoReference { count })?;
                    report.nearest(&r).unwrap_or(0)
                }
                Selection::Nearest(x) => report.nearest(&x).unwrap_or(0),
            }
        };
        Ok(Active {
            task,
            compiled,
            report,
            solution,
        })
    }

    /// Compiles and solves a task (a task file, say): `file` names it in
    /// errors.
    pub fn from_task(task: Task, file: &str, selection: Selection) -> Result<Self, SessionError> {
        let compiled = task.compile(file)?;
        Active::solve(task, compiled, selection)
    }

    /// The selected solution, if the task has any.
    pub fn selected(&self) -> Option<&Solution> {
        self.report.solutions.get(self.solution)
    }

    /// The default selection for a task: nearest its reference when it has
    /// one, else nearest `current` (the master's pose, or the identity).
    pub fn default_selection(task: &Task, current: Option<Isometry3<f64>>) -> Selection {
        if task.reference.is_some() {
            Selection::NearestReference
        } else {
            Selection::Nearest(current.unwrap_or_else(Isometry3::identity))
        }
    }
}

/// A task with fixed object `name` moved to `pose`, re-solved, keeping the
/// solution nearest to `previous` (the pose guidance was on): `None` when
/// the object is already there.
pub fn with_object_pose(
    task: &Task,
    previous: Option<Isometry3<f64>>,
    name: &str,
    pose: &Isometry3<f64>,
) -> Result<Option<Active>, SessionError> {
    with_object_poses(task, previous, &[(name, *pose)])
}

/// [`with_object_pose`] for several objects at once (one re-solve): `None`
/// when every one is already where it is said to be.
pub fn with_object_poses(
    task: &Task,
    previous: Option<Isometry3<f64>>,
    moves: &[(&str, Isometry3<f64>)],
) -> Result<Option<Active>, SessionError> {
    let Some(moved) = moved_task(task, moves)? else {
        return Ok(None);
    };
    let compiled = moved.compile("fixed pose update")?;
    let selection = previous.map_or(Selection::Index(0), Selection::Nearest);
    Active::solve(moved, compiled, selection).map(Some)
}

/// `task` with its fixed objects moved to the poses given: `None` when
/// every one is already there.
pub fn moved_task(
    task: &Task,
    moves: &[(&str, Isometry3<f64>)],
) -> Result<Option<Task>, SessionError> {
    let mut moved = task.clone();
    let mut changed = false;
    for (name, pose) in moves {
        let Some(object) = moved.fixed.iter_mut().find(|o| o.name == *name) else {
            return Err(SessionError::UnknownObject {
                name: name.to_string(),
            });
        };
        let new_pose = PoseSpec::from_isometry(pose);
        if object.pose != new_pose {
            object.pose = new_pose;
            changed = true;
        }
    }
    Ok(changed.then_some(moved))
}

/// The active task and its bookkeeping, as the node shares it.
#[derive(Debug, Clone)]
pub struct Session {
    /// The active task (possibly without solution), if any.
    pub active: Option<Active>,
    /// Why guidance is not active (empty while it is).
    pub inactive_reason: String,
    /// Bumped on every change, so readers can tell a new task (and reset
    /// their warm start).
    pub generation: u64,
    /// The operator asked for this change (a sequence's next step): the
    /// target joins the new subspace within the motion limits however far
    /// it is, instead of waiting for re-engagement.
    pub joinable: bool,
}

impl Default for Session {
    fn default() -> Self {
        Session {
            active: None,
            inactive_reason: "no task".into(),
            generation: 0,
            joinable: false,
        }
    }
}

impl Session {
    /// Makes `active` the task; `reason` says why guidance is inactive when
    /// it has no solution.
    pub fn install(&mut self, active: Active, reason: impl Into<String>) {
        self.generation += 1;
        self.joinable = false;
        self.inactive_reason = if active.report.solutions.is_empty() {
            reason.into()
        } else {
            String::new()
        };
        self.active = Some(active);
    }

    /// [`Self::install`], only if nothing changed since `generation` (a
    /// re-solve computed outside the lock): whether it was installed.
    pub fn install_if_current(&mut self, generation: u64, active: Active, reason: String) -> bool {
        if self.active.is_none() || self.generation != generation {
            return false;
        }
        self.install(active, reason);
        true
    }

    /// No active task; returns whether there was one.
    pub fn clear(&mut self, reason: &str) -> bool {
        self.generation += 1;
        self.joinable = false;
        self.inactive_reason = reason.into();
        self.active.take().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point on a plane and a point at a distance: a task with two
    /// solution branches of the distance's side.
    fn painting() -> Task {
        Task::parse(
            r#"
name: t
mobile: { name: m, elements: [ { id: p, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] } ] }
fixed:
  - name: wall
    pose: { position: [1, 0, 0] }
    elements: [ { id: w, kind: plane, point: [0, 0, 0], normal: [-1, 0, 0] } ]
constraints: [ { relation: distance, mobile: p, fixed: w, value: 0.2 } ]
"#,
            "t",
        )
        .unwrap()
    }

    #[test]
    fn selection_by_index_and_out_of_range() {
        let t = painting();
        let a = Active::from_task(t.clone(), "t", Selection::Index(1)).unwrap();
        assert!(a.report.solutions.len() >= 2);
        assert_eq!(a.solution, 1);
        let n = a.report.solutions.len();
        let e = Active::from_task(t, "t", Selection::Index(n)).unwrap_err();
        assert_eq!(e, SessionError::IndexOutOfRange { index: n, count: n });
    }

    #[test]
    fn nearest_selection_picks_the_solution_through_the_pose() {
        let t = painting();
        let a = Active::from_task(t.clone(), "t", Selection::Index(0)).unwrap();
        for (i, s) in a.report.solutions.iter().enumerate() {
            let x = s.representative;
            let b = Active::from_task(t.clone(), "t", Selection::Nearest(x)).unwrap();
            assert_eq!(b.solution, i);
        }
        let e = Active::from_task(t, "t", Selection::NearestReference).unwrap_err();
        assert!(matches!(e, SessionError::NoReference { .. }));
    }

    #[test]
    fn moving_a_fixed_object_resolves_onto_the_nearest_solution() {
        let t = painting();
        let a = Active::from_task(t.clone(), "t", Selection::Index(1)).unwrap();
        let before = a.selected().unwrap().representative;
        let moved = Isometry3::translation(1.5, 0.0, 0.0);
        let b = with_object_pose(&t, Some(before), "wall", &moved)
            .unwrap()
            .unwrap();
        // The wall plane moved 0.5 m along x: the selected solution keeps
        // its side and moves with it.
        let after = b.selected().unwrap().representative;
        let shift = after.translation.vector - before.translation.vector;
        assert!((shift.x - 0.5).abs() < 1e-9, "{shift:?}");
        assert!(with_object_pose(&b.task, Some(after), "wall", &moved)
            .unwrap()
            .is_none());
        assert!(matches!(
            with_object_pose(&t, None, "nope", &moved),
            Err(SessionError::UnknownObject { .. })
        ));
    }

    #[test]
    fn a_stale_resolve_is_not_installed() {
        let t = painting();
        let mut s = Session::default();
        let a = Active::from_task(t, "t", Selection::Index(0)).unwrap();
        s.install(a.clone(), "");
        let g = s.generation;
        assert!(s.inactive_reason.is_empty());
        s.clear("cleared");
        assert!(!s.install_if_current(g, a, String::new()));
        assert_eq!(s.inactive_reason, "cleared");
    }
}
