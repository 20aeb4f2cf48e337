//! The branches of a problem: each input constraint decomposes into its
//! alternatives (paper §2.1: two senses, two sides), and a branch is one
//! choice for every constraint: the k-th of their product, in mixed radix.
//! Also the synthesis memo: branches that differ only in translational
//! choices share one rotational synthesis.

use arrayvec::ArrayVec;
use smallvec::SmallVec;

use super::{Problem, SolveError, MAX_BRANCHES};
use crate::catalogue::{self, Alternatives};
use crate::combine::Branch;
use crate::fundamental::{Rotational, Sources, Tagged};
use crate::rotation::{synthesize_into, Candidates, SynthBuffers};

/// Every input constraint's alternatives, stored inline while there are
/// few (built in place by the caller: it is too large to move cheaply).
pub(super) type Decomposition = SmallVec<[Alternatives; 8]>;

/// Decomposes every constraint of a validated problem into `alts`.
#[inline]
pub(super) fn decompose_into(problem: &Problem, alts: &mut Decomposition) {
    for c in &problem.constraints {
        alts.push(catalogue::decompose(
            c,
            &problem.mobile[c.mobile],
            &problem.fixed[c.fixed],
        ));
    }
}

/// How many branches the alternatives open; more than [`MAX_BRANCHES`] is
/// refused.
pub(super) fn branch_count(alts: &[Alternatives]) -> Result<usize, SolveError> {
    let count = alts.iter().try_fold(1usize, |acc, a| {
        acc.checked_mul(a.count()).filter(|&n| n <= MAX_BRANCHES)
    });
    count.ok_or_else(|| SolveError::TooManyBranches {
        count: alts
            .iter()
            .map(|a| a.count())
            .fold(1usize, |a, b| a.saturating_mul(b)),
        limit: MAX_BRANCHES,
    })
}

/// Branch `k` (`k < branch_count`) into `b`, reusing its storage: the k-th
/// combination of alternatives in mixed radix, each fundamental constraint
/// tagged with its input constraint.
pub(super) fn fill_branch(alts: &[Alternatives], k: usize, b: &mut Branch) {
    b.clear();
    let mut rest = k;
    for (i, a) in alts.iter().enumerate() {
        let (t, r) = a.get(rest % a.count());
        rest /= a.count();
        let src = Sources::one(i);
        if let Some(c) = t {
            b.trans.push(Tagged { c, src });
        }
        if let Some(c) = r {
            b.rot.push(Tagged { c, src });
        }
    }
}

/// Storage reused from one branch to the next.
#[derive(Debug, Default)]
pub(super) struct Workspace {
    /// The rotational candidates of the current branch.
    pub(super) cands: Candidates,
    synth: SynthBuffers,
    /// Recent rotational syntheses (branches that differ only in their
    /// translational choices share one), when the problem has several
    /// branches.
    memo: ArrayVec<SynthMemo, 4>,
    memo_next: usize,
    memoize: bool,
}

/// A rotational synthesis done earlier in this solve.
#[derive(Debug)]
struct SynthMemo {
    /// The branch's rotational constraints (with their sources).
    key: SmallVec<[Tagged<Rotational>; 4]>,
    cands: Candidates,
    conflict: Option<Conflict>,
}

/// Why a branch's rotational constraints have no common rotation.
#[derive(Debug, Clone)]
pub(super) struct Conflict {
    /// The input constraints in conflict.
    pub(super) src: Sources,
    /// What the synthesis found.
    pub(super) reason: String,
}

impl Workspace {
    /// Empty; `memoize` when the problem has several branches.
    #[inline]
    pub(super) fn new(memoize: bool) -> Self {
        Workspace {
            memoize,
            ..Workspace::default()
        }
    }

    /// The rotational candidates of `rot` into `self.cands`, reusing an
    /// identical earlier synthesis: returns the conflict when there is
    /// none.
    pub(super) fn synthesize(&mut self, rot: &[Tagged<Rotational>]) -> Option<Conflict> {
        if let Some(m) = self.memo.iter().find(|m| m.key.as_slice() == rot) {
            self.cands.clear();
            self.cands.extend(m.cands.iter().cloned());
            return m.conflict.clone();
        }
        let conflict = synthesize_into(rot, &mut self.cands, &mut self.synth)
            .map(|(src, reason)| Conflict { src, reason });
        if self.memoize {
            let m = SynthMemo {
                key: rot.iter().cloned().collect(),
                cands: self.cands.clone(),
                conflict: conflict.clone(),
            };
            if self.memo.is_full() {
                self.memo[self.memo_next] = m;
                self.memo_next = (self.memo_next + 1) % self.memo.capacity();
            } else {
                self.memo.push(m);
            }
        }
        conflict
    }
}
