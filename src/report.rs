//! A readable and serialisable view of a solve, for the CLI and the node.

use serde::Serialize;
use std::fmt::Write;

use crate::fundamental::LocusKind;
use crate::solution::{ParamInfo, Status};
use crate::solver::{Diagnosis, SolveReport};
use crate::task::{Compiled, PoseSpec};

/// One solution, for output.
#[derive(Debug, Clone, Serialize)]
pub struct SolutionOut {
    /// Index in the report.
    pub index: usize,
    /// Well- / under-constrained / redundant.
    pub status: Status,
    /// Degrees of freedom.
    pub dof: usize,
    /// Representative pose of the mobile frame in the world.
    pub pose: PoseSpec,
    /// Largest input-constraint residual at the representative (m or rad).
    pub residual: f64,
    /// Rotational part.
    pub rotation: String,
    /// Translational part.
    pub translation: String,
    /// Kind of the translational locus.
    pub locus: LocusKind,
    /// How it was found: `symbolic` or `numeric`.
    pub method: &'static str,
    /// Free parameters.
    pub params: Vec<ParamInfo>,
    /// Parameters of the representative pose.
    pub representative_params: Vec<f64>,
    /// Input constraints found redundant.
    pub redundant: Vec<usize>,
    /// How it was found.
    pub notes: Vec<&'static str>,
}

/// A whole solve, for output.
#[derive(Debug, Clone, Serialize)]
pub struct ReportOut {
    /// Task name.
    pub task: String,
    /// Overall status.
    pub status: Status,
    /// True when every branch was decided.
    pub complete: bool,
    /// Largest DOF among the solutions.
    pub dof: usize,
    /// Conflicting input constraints (indices) when there is no solution.
    pub conflicting: Vec<usize>,
    /// The same, described by element ids.
    pub conflicting_described: Vec<String>,
    /// Redundant input constraints (indices).
    pub redundant: Vec<usize>,
    /// The solutions.
    pub solutions: Vec<SolutionOut>,
    /// Branches without solution.
    pub diagnoses: Vec<Diagnosis>,
}

/// Input constraint `i` of a compiled task as the user wrote it:
/// `#i relation mobile_id – fixed_id`.
pub fn constraint_label(c: &Compiled, i: usize) -> String {
    let k = &c.problem.constraints[i];
    format!(
        "#{i} {} {} – {}",
        k.relation, c.mobile_ids[k.mobile], c.fixed_ids[k.fixed]
    )
}

impl ReportOut {
    /// Builds the output view.
    pub fn new(name: &str, c: &Compiled, r: &SolveReport) -> Self {
        let describe = |i: usize| constraint_label(c, i);
        ReportOut {
            task: name.to_string(),
            status: r.status,
            complete: r.complete,
            dof: r.dof(),
            conflicting: r.conflicting.clone(),
            conflicting_described: r.conflicting.iter().map(|&i| describe(i)).collect(),
            redundant: r.redundant.clone(),
            solutions: r
                .solutions
                .iter()
                .enumerate()
                .map(|(index, s)| {
                    let (rotation, translation) = s.describe();
                    SolutionOut {
                        index,
                        status: s.status(),
                        dof: s.dof(),
                        pose: PoseSpec::from_isometry(&s.representative),
                        residual: s.residual,
                        rotation,
                        translation,
                        locus: s.locus_kind,
                        method: s.method(),
                        params: s.params(),
                        representative_params: s.representative_params.to_vec(),
                        redundant: s.redundant.clone(),
                        notes: s.notes.to_vec(),
                    }
                })
                .collect(),
            diagnoses: r.diagnoses.clone(),
        }
    }

    /// A table for people.
    pub fn table(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(o, "task: {}", self.task);
        let _ = writeln!(
            o,
            "status: {}   solutions: {}   max DOF: {}   complete: {}",
            self.status,
            self.solutions.len(),
            self.dof,
            if self.complete {
                "yes"
            } else {
                "no (some branches not decoupled)"
            }
        );
        if !self.conflicting.is_empty() {
            let _ = writeln!(
                o,
                "conflicting constraints: {}",
                self.conflicting_described.join("; ")
            );
        }
        if !self.redundant.is_empty() {
            let _ = writeln!(o, "redundant constraints: {:?}", self.redundant);
        }
        if !self.solutions.is_empty() {
            let _ = writeln!(
                o,
                "\n{:>3}  {:<17} {:>3}  {:>30}  {:>40}  {:>9}  {:<8}",
                "#",
                "status",
                "DOF",
                "position x y z (m)",
                "orientation x y z w",
                "residual",
                "method"
            );
        }
        for s in &self.solutions {
            let p = s.pose.position;
            let q = s.pose.orientation;
            let _ = writeln!(
                o,
                "{:>3}  {:<17} {:>3}  {:>9.5} {:>9.5} {:>9.5}  {:>9.6} {:>9.6} {:>9.6} {:>9.6}  {:>9.1e}  {:<8}",
                s.index,
                s.status.to_string(),
                s.dof,
                p[0],
                p[1],
                p[2],
                q[0],
                q[1],
                q[2],
                q[3],
                s.residual,
                s.method
            );
            if s.dof > 0 {
                let _ = writeln!(o, "       rotation:    {}", s.rotation);
                let _ = writeln!(o, "       translation: {}", s.translation);
                let ps: Vec<String> = s
                    .params
                    .iter()
                    .map(|p| format!("{} [{}]", p.name, p.unit))
                    .collect();
                let _ = writeln!(o, "       parameters:  {}", ps.join(", "));
            }
        }
        for d in &self.diagnoses {
            let _ = writeln!(
                o,
                "branch {}: constraints {:?}: {}",
                d.status, d.constraints, d.reason
            );
        }
        o
    }
}

/// The output view of a multi-object solve: the order, and the tree of
/// choices (each object's report under the choices before it).
#[derive(Debug, Clone, Serialize)]
pub struct MultiOut {
    /// Task name.
    pub task: String,
    /// Mobile objects in the order they are positioned.
    pub order: Vec<String>,
    /// The first object's level.
    pub tree: LevelOut,
}

/// One object's report and, for each of its solutions, the next object's.
#[derive(Debug, Clone, Serialize)]
pub struct LevelOut {
    /// The object.
    pub object: String,
    /// Its report (the earlier objects placed as chosen).
    pub report: ReportOut,
    /// For each solution, the next object's level (`null` for the last).
    pub next: Vec<Option<LevelOut>>,
}

impl LevelOut {
    /// The view of a solved level.
    pub fn new(l: &crate::multi::Level) -> Self {
        LevelOut {
            object: l.object.clone(),
            report: ReportOut::new(&l.task.name, &l.compiled, &l.report),
            next: l
                .next
                .iter()
                .map(|n| n.as_ref().map(LevelOut::new))
                .collect(),
        }
    }

    fn table_into(&self, o: &mut String, depth: usize, path: &str) {
        let pad = "    ".repeat(depth);
        let head = if path.is_empty() {
            format!("object '{}'", self.object)
        } else {
            format!("object '{}' with {path}", self.object)
        };
        let _ = writeln!(o, "{pad}== {head}");
        for line in self.report.table().lines() {
            let _ = writeln!(o, "{pad}{line}");
        }
        for (i, n) in self.next.iter().enumerate() {
            if let Some(n) = n {
                let here = format!("'{}' solution {i}", self.object);
                let path = if path.is_empty() {
                    here
                } else {
                    format!("{path}, {here}")
                };
                n.table_into(o, depth + 1, &path);
            }
        }
    }
}

impl MultiOut {
    /// The view of a multi-object solve.
    pub fn new(name: &str, order: &[String], tree: &crate::multi::Level) -> Self {
        MultiOut {
            task: name.to_string(),
            order: order.to_vec(),
            tree: LevelOut::new(tree),
        }
    }

    /// A table for people: each object's table, indented under the choice
    /// it depends on.
    pub fn table(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "task: {}   objects in order: {}",
            self.task,
            self.order.join(" → ")
        );
        self.tree.table_into(&mut o, 0, "");
        o
    }
}
