//! Where a solve's results go as its branches are synthesised: verified
//! solutions, the diagnoses of branches without one, and the branches
//! handed to the numeric stage. The checks a solution passes on entry are
//! in `verify.rs`.

use nalgebra::Isometry3;

use super::numeric::descent;
use super::{Diagnosis, Problem};
use crate::fundamental::{Rotational, Sources, Tagged};
use crate::rotation::bound::proves_miss_unless;
use crate::solution::{Solution, Status};

/// Rotational sets a solve remembers the bound of.
const REMEMBERED_MISSES: usize = 64;

/// What the symbolic stage concluded about a branch it hands over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Claim {
    /// The branch has no solution (decided with a tolerance); its own
    /// equations were seen to hold within `nearly`.
    Incompatible { nearly: f64 },
    /// The rules could not decide the branch.
    Undecided,
}

/// A branch handed to the numeric stage.
#[derive(Debug, Clone)]
pub(super) struct Pending {
    /// Its index among the problem's branches.
    pub(super) branch: usize,
    pub(super) claim: Claim,
    /// The input constraints involved.
    pub(super) src: Sources,
    /// What the symbolic stage found.
    pub(super) reason: String,
    /// A pose to start the search from.
    pub(super) near: Option<Isometry3<f64>>,
}

/// Where a solve's results go: solutions (verified on entry) and the
/// diagnoses of branches without one.
#[derive(Debug, Default)]
pub(super) struct Sink {
    /// Verified solutions, in the order they were found.
    pub(super) solutions: Vec<Solution>,
    /// Branches without solutions, and why.
    pub(super) diagnoses: Vec<Diagnosis>,
    /// Branches handed to the numeric stage.
    pub(super) pending: Vec<Pending>,
    /// Whether every subspace is checked over its parameter range, not
    /// only when its first checks are not clean to rounding: near a
    /// degenerate configuration a closed form built from a tolerance's
    /// decision (two lines 1e-8 rad apart taken as parallel) is exact at
    /// its representative and drifts off one constraint with distance.
    pub(super) spread_always: bool,
    /// Rotational sets already bounded in this solve, with the goal and
    /// whether it was proven: branches that share their rotational
    /// constraints (the alternatives of translational ones) are decided
    /// once.
    misses: Vec<(Vec<Rotational>, f64, bool)>,
    /// The task's smallest lever ([`super::smallest_feature`]), once a
    /// dead branch has asked for it.
    pub(super) feature: Option<f64>,
    /// The problem verification measures residuals on, when the task is
    /// larger than [`crate::tol::RESIDUAL_LENGTH`]: its lengths divided
    /// by a power of two (exactly), so the tolerances are shares of its
    /// extent ([`Unit::new`]).
    pub(super) unit: Option<Unit>,
}

/// A problem with its lengths divided by `scale`, a power of two, and
/// that factor.
#[derive(Debug)]
pub(super) struct Unit {
    pub(super) problem: Problem,
    pub(super) scale: f64,
}

impl Unit {
    /// For a task of extent `length` beyond
    /// [`crate::tol::RESIDUAL_LENGTH`]: `problem` divided by the smallest
    /// power of two at least `length / RESIDUAL_LENGTH` (its roundings
    /// then are the input's, exactly scaled). `None` for smaller tasks.
    pub(super) fn new(problem: &Problem, length: f64) -> Option<Unit> {
        let ratio = length / crate::tol::RESIDUAL_LENGTH;
        if !(ratio > 1.0 && ratio.is_finite()) {
            return None;
        }
        let scale = 2f64.powi(ratio.log2().ceil() as i32);
        let problem = problem.scaled(1.0 / scale);
        Some(Unit { problem, scale })
    }
}

impl Sink {
    /// Empty, with room for `n` solutions.
    pub(super) fn with_capacity(n: usize) -> Self {
        Sink {
            solutions: Vec::with_capacity(n),
            diagnoses: Vec::new(),
            pending: Vec::new(),
            spread_always: false,
            misses: Vec::new(),
            feature: None,
            unit: None,
        }
    }

    /// Whether every rotation misses a constraint of `rot` by at least
    /// `goal` ([`proves_miss_unless`]: not where a descent finds a rotation
    /// that holds them all within it), decided once a solve for each set.
    pub(super) fn proves_miss(&mut self, rot: &[Tagged<Rotational>], goal: f64) -> bool {
        let same = |(set, g, _): &&(Vec<Rotational>, f64, bool)| {
            *g == goal && set.len() == rot.len() && set.iter().zip(rot).all(|(a, b)| *a == b.c)
        };
        if let Some((_, _, proven)) = self.misses.iter().find(same) {
            return *proven;
        }
        let proven = proves_miss_unless(rot, goal, || descent::rotation_within(rot, goal));
        if self.misses.len() < REMEMBERED_MISSES {
            self.misses
                .push((rot.iter().map(|t| t.c).collect(), goal, proven));
        }
        proven
    }

    /// Records a branch (or a part of one) without solution: `status` is
    /// `incompatible` or `not_decoupled`, `src` the input constraints
    /// involved.
    pub(super) fn reject(&mut self, status: Status, src: Sources, reason: impl Into<String>) {
        self.diagnoses.push(Diagnosis {
            status,
            constraints: src.indices(),
            reason: reason.into(),
        });
    }

    /// Adds `sol` and returns it, for its representative to be chosen
    /// before [`Self::accept_last`] verifies it in place (not copied).
    pub(super) fn push(&mut self, sol: Solution) -> &mut Solution {
        self.solutions.push(sol);
        let last = self.solutions.len() - 1;
        &mut self.solutions[last]
    }
}
