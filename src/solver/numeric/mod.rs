//! The numeric stage (DESIGN.md 3.10), behind the symbolic one, in one
//! home (the submodules are listed in [`crate::solver`]): the
//! branches the rules leave undecided, or find incompatible only with a
//! tolerance, or decide near a degenerate configuration, are searched by a
//! multi-start damped Gauss–Newton descent on their equations as
//! decomposed (before any rewriting), from spread poses (never the
//! reference, which may only choose representatives).
//!
//! It runs once every branch is synthesised, so that what it finds is
//! compared with every solution the symbolic stage returned: a pose one of
//! them holds is not new (the decomposed equations of a branch also hold
//! where its rewritten sub-branches' solutions are). A new isolated pose is
//! returned as a single pose, a new pose where the equations leave freedom
//! as a subspace in a local chart ([`Manifold`]); both are verified like
//! any other solution and marked numeric, and the branch is reported
//! `not_decoupled` (the list may be incomplete: the search has no
//! exclusion proof). An incompatibility stands only when the search found
//! nothing new and the branch's own equations came no nearer than
//! [`descent::NEARLY_SATISFIED`].

pub(super) mod certified;
pub(super) mod degenerate;
pub(super) mod descent;
pub(super) mod excess;
mod jacobian;
mod least_squares;
pub(super) mod roots;
mod unique;

use nalgebra::Isometry3;

use crate::catalogue::Alternatives;
use crate::combine::{Branch, Notes};
use crate::fundamental::Sources;
use crate::manifold::{twist_between, Manifold};
use crate::solution::{Solution, Status};
use crate::solver::enumerate::fill_branch;
use crate::solver::sink::{Claim, Pending, Sink};
use crate::solver::Problem;

/// Starts of the descent on each branch.
const NUMERIC_STARTS: usize = 12;

/// Branches one solve searches (the budget: each costs up to
/// [`NUMERIC_STARTS`] descents of a few hundred iterations); the others
/// handed over are reported unsearched.
const NUMERIC_BRANCHES: usize = 16;

/// A pose this near (twist norm) to a solution's projection of it is on
/// that solution.
const SAME_POSE: f64 = 1e-7;

/// The note of a solution found by the numeric stage.
const NUMERIC: &str = "found by the numeric stage: a multi-start damped Gauss–Newton descent on the branch's equations";

/// Every one of `count` branches handed over: the problem is `offset` rad
/// from a degenerate configuration ([`degenerate`]).
pub(in crate::solver) fn near_degenerate(offset: f64, count: usize, sink: &mut Sink) {
    let reason = format!("near a degenerate configuration ({offset:.1e} rad from parallel or perpendicular): the rewriting rules decided with a tolerance, so this list is not proven complete; the numeric stage searched the branch too");
    for branch in 0..count {
        sink.pending.push(Pending {
            branch,
            claim: Claim::Undecided,
            src: Sources::default(),
            reason: reason.clone(),
            near: None,
        });
    }
}

/// Runs the numeric stage on the branches handed to it (`length`: the
/// task's extent, [`super::extent`], the unit of its equations).
#[cold]
pub(in crate::solver) fn run(
    problem: &Problem,
    alts: &[Alternatives],
    reference: &Isometry3<f64>,
    length: f64,
    sink: &mut Sink,
) {
    let pending = std::mem::take(&mut sink.pending);
    let mut branches: Vec<usize> = pending.iter().map(|p| p.branch).collect();
    branches.sort_unstable();
    branches.dedup();
    let mut original = Branch {
        length,
        ..Branch::default()
    };
    for (searched, k) in branches.into_iter().enumerate() {
        let group = || pending.iter().filter(|p| p.branch == k);
        let (new, reached, found) = if searched < NUMERIC_BRANCHES {
            fill_branch(alts, k, &mut original);
            let near = group().find_map(|p| p.near);
            search(problem, &original, near.as_ref(), reference, sink)
        } else {
            let why = format!("; not searched numerically (the budget of {NUMERIC_BRANCHES} branches a solve was spent)");
            (0, f64::INFINITY, why)
        };
        for p in group() {
            let why = match p.claim {
                Claim::Incompatible { nearly } if new == 0 && nearly.min(reached) >= descent::NEARLY_SATISFIED => {
                    sink.reject(Status::Incompatible, p.src, p.reason.clone());
                    continue;
                }
                Claim::Incompatible { nearly } if new == 0 => format!(
                    "{}, but a pose satisfies this branch's equations within {:.1e}: the incompatibility is not proven",
                    p.reason,
                    nearly.min(reached)
                ),
                Claim::Incompatible { .. } => format!(
                    "{}, but the numeric stage found poses of this branch that no other solution holds: near a degenerate configuration this is not proven",
                    p.reason
                ),
                Claim::Undecided => p.reason.clone(),
            };
            sink.reject(Status::NotDecoupled, p.src, why + &found);
        }
    }
}

/// Searches branch `original` (from `near`, if given), adding to `sink`
/// every new pose it finds (isolated, or a subspace in its chart, with its
/// representative nearest `reference`), verified: how many it kept, the
/// smallest largest residual of the branch's equations it reached away
/// from every solution (infinite when it came no nearer than
/// [`descent::NEARLY_SATISFIED`]), and what to add to the branch's
/// diagnosis.
fn search(
    problem: &Problem,
    original: &Branch,
    near: Option<&Isometry3<f64>>,
    reference: &Isometry3<f64>,
    sink: &mut Sink,
) -> (usize, f64, String) {
    let roots = descent::branch_roots(original, near, NUMERIC_STARTS, true);
    let (mut isolated, mut subspaces) = (0, 0);
    // Near poses that no solution holds: a root withheld by verification,
    // or a descent that stopped short of one.
    let mut reached = roots
        .nearly
        .iter()
        .filter(|(_, x)| !covered(&sink.solutions, x))
        .map(|&(r, _)| r)
        .fold(f64::INFINITY, f64::min);
    for x in &roots.poses {
        if covered(&sink.solutions, x) {
            continue;
        }
        reached = reached.min(descent::POLISHED_RESIDUAL);
        let notes = Notes::from_slice(&[NUMERIC]);
        let before = sink.solutions.len() + 1;
        match Manifold::at(original.clone(), *x) {
            None => {
                sink.push(Solution::pinned(x, Vec::new(), notes));
                sink.accept_last(problem);
                isolated += usize::from(sink.solutions.len() == before);
            }
            Some(m) => {
                let sol = sink.push(Solution::numeric(m, notes));
                if let Some((p, y)) = sol.project(reference, None) {
                    sol.representative = y;
                    sol.representative_params = p;
                }
                sink.accept_last(problem);
                subspaces += usize::from(sink.solutions.len() == before);
            }
        }
    }
    let mut found = String::new();
    if isolated > 0 {
        found += &format!("; the numeric stage found {isolated} isolated pose(s) from {NUMERIC_STARTS} starts, others may be missing");
    }
    if subspaces > 0 {
        found += &format!("; the numeric stage described {subspaces} subspace(s) in local charts, others may be missing");
    }
    (isolated + subspaces, reached, found)
}

/// Whether pose `x` is one of `sols` or on one of their subspaces.
fn covered(sols: &[Solution], x: &Isometry3<f64>) -> bool {
    sols.iter().any(|s| {
        let y = if s.dof() == 0 {
            Some(s.representative)
        } else {
            s.project(x, None).map(|(_, y)| y)
        };
        y.is_some_and(|y| twist_between(&y, x).norm() < SAME_POSE)
    })
}

/// Random draws the numeric stage's tests share.
#[cfg(test)]
pub(super) mod draws {
    use nalgebra::{Unit, Vector3};
    use rand::{Rng, SeedableRng};

    pub type Rng8 = rand_chacha::ChaCha8Rng;

    /// A generator from `seed`.
    pub fn rng(seed: u64) -> Rng8 {
        Rng8::seed_from_u64(seed)
    }

    /// A direction, uniform (a point of the cube's shell 0.2–1 normalised).
    pub fn unit(g: &mut Rng8) -> Unit<Vector3<f64>> {
        loop {
            let v = Vector3::from_fn(|_, _| g.gen_range(-1.0..1.0));
            if (0.2..1.0).contains(&v.norm()) {
                return Unit::new_normalize(v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_numeric_note_says_so() {
        assert!(super::NUMERIC.starts_with(crate::solution::NUMERIC_NOTE));
    }
}
