//! The PMF solver: decompose, combine, synthesise (paper §2), then verify
//! every returned pose against every input constraint.
//!
//! The pipeline, one file a stage:
//! 1. [`validate`] (here) checks the problem once;
//! 2. `enumerate.rs` decomposes each input constraint
//!    ([`crate::catalogue::decompose`]) and walks the product of their
//!    alternatives, one rewriting branch at a time;
//! 3. [`crate::combine`] rewrites each branch (paper §2.2);
//! 4. `branch.rs` synthesises its solutions: rotation first
//!    ([`crate::rotation`]), then translation ([`crate::translation`]);
//! 5. `verify.rs` checks every solution against every input constraint as it
//!    is built, into the solve's one result holder, [`Sink`](sink::Sink)
//!    (`sink.rs`);
//! 6. `report.rs` removes duplicates and states the overall status;
//! 7. `numeric/` searches what the symbolic stage handed over (undecided
//!    branches, incompatibilities found with a tolerance, and every branch of
//!    a near-degenerate problem: `numeric/degenerate.rs`), once every branch
//!    is done (DESIGN.md 3.9, 3.10): the multi-start descent
//!    (`numeric/descent.rs`), the certified search (`numeric/certified.rs`,
//!    its exclusion test's least squares in `numeric/least_squares.rs`, its
//!    first-order test in `numeric/unique.rs` on the equations of
//!    `numeric/jacobian.rs`) and
//!    its driver over a branch's rotational family (`numeric/roots.rs`), and
//!    the roots of the equations a family leaves over (`numeric/excess.rs`).

mod branch;
mod enumerate;
mod numeric;
mod report;
mod sink;
mod verify;

use nalgebra::{Isometry3, Rotation3, Vector3};
use serde::Serialize;
use thiserror::Error;

use crate::catalogue::{self, Constraint, ConstraintError};
use crate::combine::{combine, Branch};
use crate::fundamental::Sources;
use crate::geometry::Element;
use crate::solution::{Solution, Status};

/// Most branches the decomposition may open (product of every input
/// constraint's alternatives). Beyond it the solve is refused.
pub const MAX_BRANCHES: usize = 4096;

/// Most input constraints in one problem: as many as a provenance bit set
/// can name.
pub const MAX_CONSTRAINTS: usize = Sources::CAPACITY;

/// A positioning problem: one mobile object, fixed elements, constraints.
#[derive(Debug, Clone, Default)]
pub struct Problem {
    /// Mobile elements, in the mobile object's frame.
    pub mobile: Vec<Element>,
    /// Fixed elements, in the world frame.
    pub fixed: Vec<Element>,
    /// Input constraints.
    pub constraints: Vec<Constraint>,
}

impl Problem {
    /// The problem with every length multiplied by `s`: its elements'
    /// points and its distance values (directions, normals and angles
    /// kept). A similarity keeps every solution, its translation scaled by
    /// `s`.
    pub fn scaled(&self, s: f64) -> Problem {
        Problem {
            mobile: self.mobile.iter().map(|e| e.scaled(s)).collect(),
            fixed: self.fixed.iter().map(|e| e.scaled(s)).collect(),
            constraints: self
                .constraints
                .iter()
                .map(|c| match c.relation {
                    catalogue::Relation::Distance => Constraint {
                        value: c.value * s,
                        ..*c
                    },
                    _ => *c,
                })
                .collect(),
        }
    }
}

/// Why a problem could not be solved at all.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SolveError {
    /// An input constraint is invalid. Fix: see the inner error.
    #[error(transparent)]
    Constraint(#[from] ConstraintError),
    /// No constraints were given. Fix: give at least one.
    #[error("the problem has no constraints")]
    Empty,
    /// Too many constraints. Fix: split the task.
    #[error("{count} constraints exceed the limit of {limit}")]
    TooManyConstraints {
        /// Given.
        count: usize,
        /// Limit ([`MAX_CONSTRAINTS`]).
        limit: usize,
    },
    /// The sense/side alternatives open too many branches. Fix: pin
    /// `sense` or `side` on some constraints.
    #[error("the constraints open {count} branches, more than the limit of {limit}; pin 'sense' or 'side' on some of them")]
    TooManyBranches {
        /// Branches that would be opened.
        count: usize,
        /// Limit ([`MAX_BRANCHES`]).
        limit: usize,
    },
}

/// A branch without solutions, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    /// `incompatible` or `not_decoupled`.
    pub status: Status,
    /// Input constraints involved (indices).
    pub constraints: Vec<usize>,
    /// What happened.
    pub reason: String,
}

/// The answer to a problem.
#[derive(Debug, Clone)]
pub struct SolveReport {
    /// Overall status.
    pub status: Status,
    /// Every solution found, deduplicated.
    pub solutions: Vec<Solution>,
    /// Branches without solutions.
    pub diagnoses: Vec<Diagnosis>,
    /// True when no branch was left undecided (`not_decoupled`): then the
    /// solutions are all the solutions.
    pub complete: bool,
    /// When there is no solution: the input constraints in conflict.
    pub conflicting: Vec<usize>,
    /// Input constraints found redundant in some solution.
    pub redundant: Vec<usize>,
}

impl SolveReport {
    /// Largest DOF among the solutions.
    pub fn dof(&self) -> usize {
        self.solutions.iter().map(Solution::dof).max().unwrap_or(0)
    }
}

/// Options of a solve.
#[derive(Debug, Clone, Default)]
pub struct SolveOptions {
    /// Each solution's representative is its pose nearest to this one
    /// (default: the identity).
    pub reference: Option<Isometry3<f64>>,
}

/// Validates the problem's indices and constraints.
pub fn validate(problem: &Problem) -> Result<(), SolveError> {
    if problem.constraints.is_empty() {
        return Err(SolveError::Empty);
    }
    if problem.constraints.len() > MAX_CONSTRAINTS {
        return Err(SolveError::TooManyConstraints {
            count: problem.constraints.len(),
            limit: MAX_CONSTRAINTS,
        });
    }
    for (i, c) in problem.constraints.iter().enumerate() {
        let m = problem
            .mobile
            .get(c.mobile)
            .ok_or(ConstraintError::UnknownElement {
                index: i,
                which: "mobile",
                element: c.mobile,
                count: problem.mobile.len(),
            })?;
        let f = problem
            .fixed
            .get(c.fixed)
            .ok_or(ConstraintError::UnknownElement {
                index: i,
                which: "fixed",
                element: c.fixed,
                count: problem.fixed.len(),
            })?;
        catalogue::validate(i, c, m, f)?;
    }
    Ok(())
}

/// The task's characteristic length (metres): the largest of the
/// diagonals of the boxes around its fixed points and around its mobile
/// points (the points of lines and planes included) and of its distance
/// values.
pub fn extent(problem: &Problem) -> f64 {
    fn diagonal<'a>(elements: impl Iterator<Item = &'a Element>) -> f64 {
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for e in elements {
            let p = e.anchor().coords;
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        (hi - lo).norm()
    }
    let values = problem
        .constraints
        .iter()
        .filter(|c| c.relation == catalogue::Relation::Distance)
        .map(|c| c.value.abs());
    values
        .fold(diagonal(problem.fixed.iter()), f64::max)
        .max(diagonal(problem.mobile.iter()))
}

/// The task's smallest lever (metres): the shortest distance above
/// [`crate::tol::LINEAR_EPS`] between two points of one side (mobile or
/// fixed); infinite when there is none. The rules derive directions
/// between points of one side (two pinned points, a pin and a fixed point
/// a mobile line passes through), so a moved derived point turns a
/// derived direction over a lever of at least this; distances to lines
/// and planes, and distance values, enter the derived angles' sines and
/// cosines, not as levers.
pub(crate) fn smallest_feature(problem: &Problem) -> f64 {
    let zero = crate::tol::LINEAR_EPS * crate::tol::LINEAR_EPS;
    let mut least = f64::INFINITY;
    for side in [&problem.mobile, &problem.fixed] {
        for (i, a) in side.iter().enumerate() {
            let Element::Point(p) = a else { continue };
            for b in &side[i + 1..] {
                let Element::Point(q) = b else { continue };
                let d = (q - p).norm_squared();
                if d > zero {
                    least = least.min(d);
                }
            }
        }
    }
    least.sqrt()
}

/// Largest residual of any input constraint at `pose`.
pub fn max_residual(problem: &Problem, pose: &Isometry3<f64>) -> f64 {
    largest(problem, |c, m, f| catalogue::residual(c, m, f, pose))
}

/// [`max_residual`] at the pose `(r, t)`.
pub fn max_residual_at(problem: &Problem, r: &Rotation3<f64>, t: &Vector3<f64>) -> f64 {
    largest(problem, |c, m, f| catalogue::residual_at(c, m, f, r, t))
}

/// The largest of `residual` over the input constraints.
fn largest(problem: &Problem, residual: impl Fn(&Constraint, &Element, &Element) -> f64) -> f64 {
    problem
        .constraints
        .iter()
        .map(|c| residual(c, &problem.mobile[c.mobile], &problem.fixed[c.fixed]))
        .fold(0.0, f64::max)
}

/// Solves `problem` with default options.
pub fn solve(problem: &Problem) -> Result<SolveReport, SolveError> {
    solve_with(problem, &SolveOptions::default())
}

/// Solves `problem`: every solution, each verified against every input
/// constraint, and a diagnosis for each branch without one.
///
/// A point of the mobile object on a fixed plane leaves 5 DOF:
/// ```
/// use nalgebra::{Point3, Vector3};
/// use pmf::{solve_with, Constraint, Element, Plane, Problem, Relation, SolveOptions, Status};
///
/// let table = Plane::new(Point3::origin(), Vector3::z()).unwrap();
/// let problem = Problem {
///     mobile: vec![Element::Point(Point3::new(0.0, 0.0, -0.1))],
///     fixed: vec![Element::Plane(table)],
///     constraints: vec![Constraint::new(Relation::Coincident, 0, 0, 0.0)],
/// };
/// let report = solve_with(&problem, &SolveOptions::default()).unwrap();
/// assert_eq!(report.status, Status::UnderConstrained);
/// assert_eq!(report.dof(), 5);
/// let pose = report.solutions[0].representative;
/// assert!((pose * Point3::new(0.0, 0.0, -0.1)).z.abs() < 1e-9);
/// ```
pub fn solve_with(problem: &Problem, opts: &SolveOptions) -> Result<SolveReport, SolveError> {
    validate(problem)?;
    solve_validated(problem, opts)
}

/// [`solve_with`] on a problem that [`validate`] accepted (a
/// compiled task's problem): not checked again.
pub(crate) fn solve_validated(
    problem: &Problem,
    opts: &SolveOptions,
) -> Result<SolveReport, SolveError> {
    let mut alts = enumerate::Decomposition::new();
    enumerate::decompose_into(problem, &mut alts);
    let count = enumerate::branch_count(&alts)?;
    let reference = opts.reference.unwrap_or_else(Isometry3::identity);
    let mut sink = sink::Sink::with_capacity(2 * count.min(64));
    let mut ws = enumerate::Workspace::new(count > 1);
    let mut b = Branch {
        length: extent(problem),
        ..Branch::default()
    };
    let mut split = Vec::new();
    let degenerate = if problem.constraints.len() > 1 {
        numeric::degenerate::near_degenerate(problem)
    } else {
        None
    };
    sink.spread_always = degenerate.is_some();
    sink.unit = sink::Unit::new(problem, b.length);
    b.near_degenerate = degenerate.is_some();
    for k in 0..count {
        enumerate::fill_branch(&alts, k, &mut b);
        combine(&mut b, &mut split, |outcome, b| {
            let origin = (&alts[..], k);
            let ctx = branch::BranchCtx::new(problem, b, &reference, origin, degenerate.is_none());
            ctx.conclude(outcome, &mut ws, &mut sink);
        });
    }
    if let Some(offset) = degenerate {
        // The rules' decisions were approximate: every branch goes through
        // the numeric stage too, and the answer is not claimed complete.
        numeric::near_degenerate(offset, count, &mut sink);
    }
    if !sink.pending.is_empty() {
        numeric::run(problem, &alts, &reference, b.length, &mut sink);
    }
    Ok(report::finish(sink))
}
