//! Task sequences (no ROS): an ordered list of steps, each a task over the
//! same mobile object (the paper's assembly a → d), and how a step is
//! completed: automatically once the operator's commanded pose has stayed
//! within a tolerance of the step's subspace for a dwell time, or on an
//! explicit request.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

use crate::task::{Task, TaskError};

/// How a step is completed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Advance {
    /// Once the commanded pose stays within the tolerances for the dwell
    /// time.
    #[default]
    Dwell,
    /// On an explicit request (the node's `next_step` service).
    Manual,
}

/// Default translational tolerance of a dwell step (m).
pub const DEFAULT_TOLERANCE_M: f64 = 0.002;
/// Default rotational tolerance of a dwell step (rad).
pub const DEFAULT_TOLERANCE_RAD: f64 = 0.02;
/// Default dwell time (s).
pub const DEFAULT_DWELL_S: f64 = 0.5;
/// Most steps in a sequence.
pub const MAX_STEPS: usize = 256;

fn default_tolerance_m() -> f64 {
    DEFAULT_TOLERANCE_M
}
fn default_tolerance_rad() -> f64 {
    DEFAULT_TOLERANCE_RAD
}
fn default_dwell_s() -> f64 {
    DEFAULT_DWELL_S
}

/// One step: a task and how it completes.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The task of the step.
    pub task: Task,
    /// How it completes.
    pub advance: Advance,
    /// Translational tolerance (m) of the commanded pose to the subspace.
    pub tolerance_m: f64,
    /// Rotational tolerance (rad).
    pub tolerance_rad: f64,
    /// Time the commanded pose must stay within both (s).
    pub dwell_s: f64,
}

/// A step as a sequence file writes it: the task by file name (relative to
/// the sequence file) or inline.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepSpec {
    #[serde(default)]
    task_file: Option<String>,
    #[serde(default)]
    task: Option<Task>,
    #[serde(default)]
    advance: Advance,
    #[serde(default = "default_tolerance_m")]
    tolerance_m: f64,
    #[serde(default = "default_tolerance_rad")]
    tolerance_rad: f64,
    #[serde(default = "default_dwell_s")]
    dwell_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SequenceSpec {
    #[serde(default)]
    name: String,
    #[serde(default)]
    description: String,
    steps: Vec<StepSpec>,
}

/// A sequence of steps over one mobile object.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The steps, in order.
    pub steps: Vec<Step>,
}

/// Why a sequence is refused, naming where.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SequenceError {
    /// The file cannot be read or parsed.
    #[error("{file}: {message}")]
    File {
        /// The sequence file.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// A step's task is wrong.
    #[error("steps[{step}]: {source}")]
    Task {
        /// Index of the step.
        step: usize,
        /// The task's error.
        source: TaskError,
    },
    /// A step's field is wrong.
    #[error("steps[{step}].{field}: {message}")]
    Field {
        /// Index of the step.
        step: usize,
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// No steps, or too many.
    #[error("steps: {0}")]
    Steps(String),
}

impl Step {
    /// Checks the numbers; `step` names it in errors.
    pub fn check(&self, step: usize) -> Result<(), SequenceError> {
        let field = |field, message: String| SequenceError::Field {
            step,
            field,
            message,
        };
        for (name, v, hi) in [
            ("tolerance_m", self.tolerance_m, 10.0),
            ("tolerance_rad", self.tolerance_rad, std::f64::consts::PI),
            ("dwell_s", self.dwell_s, 3600.0),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return Err(field(name, format!("{v} is not in [0, {hi}]")));
            }
        }
        if self.advance == Advance::Dwell && (self.tolerance_m == 0.0 || self.tolerance_rad == 0.0)
        {
            return Err(field(
                "tolerance_m",
                "a dwell step needs tolerances above 0 (or advance: manual)".into(),
            ));
        }
        Ok(())
    }
}

impl Sequence {
    /// Checks the steps: at least one, at most [`MAX_STEPS`], every task
    /// compiling, all over the same mobile object, numbers in range.
    pub fn check(&self) -> Result<(), SequenceError> {
        if self.steps.is_empty() || self.steps.len() > MAX_STEPS {
            return Err(SequenceError::Steps(format!(
                "{} steps: a sequence has 1 to {MAX_STEPS}",
                self.steps.len()
            )));
        }
        let mobile = &self.steps[0].task.mobile.name;
        for (i, s) in self.steps.iter().enumerate() {
            s.check(i)?;
            s.task
                .compile(&format!("steps[{i}]"))
                .map_err(|source| SequenceError::Task { step: i, source })?;
            if &s.task.mobile.name != mobile {
                return Err(SequenceError::Field {
                    step: i,
                    field: "task.mobile",
                    message: format!(
                        "mobile object '{}' is not the sequence's '{mobile}' (every step positions the same object)",
                        s.task.mobile.name
                    ),
                });
            }
        }
        Ok(())
    }

    /// Parses a sequence file's text; tasks named by file are read relative
    /// to `dir`; `file` names it in errors.
    pub fn parse(text: &str, dir: &Path, file: &str) -> Result<Self, SequenceError> {
        let err = |message: String| SequenceError::File {
            file: file.to_string(),
            message,
        };
        let spec: SequenceSpec = serde_yaml::from_str(text).map_err(|e| err(e.to_string()))?;
        let mut steps = Vec::with_capacity(spec.steps.len());
        for (i, s) in spec.steps.into_iter().enumerate() {
            let task = match (s.task_file, s.task) {
                (Some(f), None) => {
                    let path: PathBuf = dir.join(&f);
                    Task::load(&path).map_err(|source| SequenceError::Task { step: i, source })?
                }
                (None, Some(t)) => t,
                _ => {
                    return Err(SequenceError::Field {
                        step: i,
                        field: "task_file",
                        message: "give exactly one of task_file and task".into(),
                    })
                }
            };
            steps.push(Step {
                task,
                advance: s.advance,
                tolerance_m: s.tolerance_m,
                tolerance_rad: s.tolerance_rad,
                dwell_s: s.dwell_s,
            });
        }
        let seq = Sequence {
            name: spec.name,
            description: spec.description,
            steps,
        };
        seq.check()?;
        Ok(seq)
    }

    /// Loads a sequence file.
    pub fn load(path: &Path) -> Result<Self, SequenceError> {
        let file = path.display().to_string();
        let text = crate::task::read_text(path).map_err(|message| SequenceError::File {
            file: file.clone(),
            message,
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, dir, &file)
    }
}

/// Tracks whether the step's completion condition holds.
#[derive(Debug, Clone, Default)]
pub struct Dwell {
    /// Time (s) the commanded pose has been within the tolerances.
    pub held: f64,
}

impl Dwell {
    /// One observation `dt` seconds after the previous: whether the step is
    /// complete. Leaving the tolerance restarts the dwell; a manual step
    /// never completes here.
    pub fn update(&mut self, step: &Step, distance: f64, angle: f64, dt: f64) -> bool {
        let within = distance <= step.tolerance_m && angle <= step.tolerance_rad;
        if !within || !dt.is_finite() || dt < 0.0 {
            self.held = 0.0;
            return false;
        }
        self.held += dt;
        step.advance == Advance::Dwell && self.held >= step.dwell_s
    }

    /// One look at the guidance `dt` seconds after the previous: `guiding`
    /// is the commanded pose's distance and angle to the step's subspace
    /// while guidance follows it (`None` otherwise: the dwell restarts),
    /// `next` whether `next_step` was asked for this step. Whether the step
    /// is complete: by dwell ([`Self::update`]), or a manual step on
    /// request.
    pub fn observe(
        &mut self,
        step: &Step,
        guiding: Option<(f64, f64)>,
        next: bool,
        dt: f64,
    ) -> bool {
        let done = match guiding {
            Some((distance, angle)) => self.update(step, distance, angle, dt),
            None => {
                self.held = 0.0;
                false
            }
        };
        done || (next && step.advance == Advance::Manual)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn the_shipped_assembly_sequence_loads() {
        let s = Sequence::load(&root().join("config/sequences/assembly.yaml")).unwrap();
        assert_eq!(s.steps.len(), 4);
        assert!(s
            .steps
            .iter()
            .all(|st| st.task.mobile.name == s.steps[0].task.mobile.name));
    }

    #[test]
    fn bad_sequences_name_the_step_and_field() {
        let dir = root().join("config/tasks");
        let e = Sequence::parse("steps: []", &dir, "x").unwrap_err();
        assert!(e.to_string().contains("steps: 0 steps"), "{e}");
        let e = Sequence::parse("steps: [ { task_file: nope.yaml } ]", &dir, "x").unwrap_err();
        assert!(e.to_string().starts_with("steps[0]:"), "{e}");
        let e = Sequence::parse(
            "steps: [ { task_file: painting.yaml, dwell_s: -1 } ]",
            &dir,
            "x",
        )
        .unwrap_err();
        assert!(e.to_string().contains("steps[0].dwell_s"), "{e}");
        let e = Sequence::parse(
            "steps: [ { task_file: painting.yaml }, { task_file: assembly_a.yaml } ]",
            &dir,
            "x",
        )
        .unwrap_err();
        assert!(e.to_string().contains("steps[1].task.mobile"), "{e}");
        let e = Sequence::parse("steps: [ { } ]", &dir, "x").unwrap_err();
        assert!(e.to_string().contains("exactly one"), "{e}");
        // A client may name any path: a device is not read.
        let e = Sequence::load(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = Sequence::parse("steps: [ { task_file: /dev/zero } ]", &dir, "x").unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }

    #[test]
    fn the_dwell_restarts_when_the_pose_leaves_the_tolerance() {
        let t = Sequence::load(&root().join("config/sequences/assembly.yaml")).unwrap();
        let mut step = t.steps[0].clone();
        step.dwell_s = 0.3;
        let mut d = Dwell::default();
        assert!(!d.update(&step, 0.001, 0.0, 0.2));
        assert!(!d.update(&step, 0.01, 0.0, 0.2), "outside: restarts");
        assert!(!d.update(&step, 0.001, 0.001, 0.2));
        assert!(d.update(&step, 0.001, 0.001, 0.2));
        step.advance = Advance::Manual;
        let mut d = Dwell::default();
        assert!(
            !d.update(&step, 0.0, 0.0, 10.0),
            "manual steps wait for the request"
        );
        assert_eq!(d.held, 10.0);
    }

    #[test]
    fn a_step_completes_by_dwell_while_guided_or_on_request_when_manual() {
        let dir = root().join("config/sequences/assembly.yaml");
        let seq = Sequence::load(&dir).unwrap();
        let mut step = seq.steps[0].clone();
        step.advance = Advance::Dwell;
        step.dwell_s = 0.05;
        let near = Some((0.5 * step.tolerance_m, 0.0));
        let mut d = Dwell::default();
        for _ in 0..4 {
            assert!(!d.observe(&step, near, false, 0.01));
        }
        // Guidance left the step (another state): the dwell restarts.
        assert!(!d.observe(&step, None, false, 0.01));
        assert_eq!(d.held, 0.0);
        let done = (0..6).map(|_| d.observe(&step, near, true, 0.01)).last();
        assert_eq!(
            done,
            Some(true),
            "held 0.06 s >= 0.05 s; next_step is for manual steps"
        );
        step.advance = Advance::Manual;
        let mut d = Dwell::default();
        assert!(
            !d.observe(&step, near, false, 10.0),
            "a manual step never completes by dwell"
        );
        assert!(d.observe(&step, None, true, 0.01), "next_step completes it");
    }
}
