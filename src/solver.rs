//! The PMF solver: decompose, combine, synthesise (paper §2), then verify
//! every returned pose against every input constraint.

use nalgebra::{Isometry3, Rotation3, Vector3};
use serde::Serialize;
use std::f64::consts::PI;
use thiserror::Error;

use crate::catalogue::{self, Constraint, ConstraintError};
use crate::combine::{combine, Branch, Log, Outcome};
use crate::fundamental::{Rotational, Sources, Tagged, Translational};
use crate::geometry::Element;
use crate::rotation::{synthesize_into, Candidates, Params, RotFamily, SynthBuffers};
use crate::solution::{Solution, Status, TransSet};
use crate::tol::{CONSISTENCY_EPS, LINEAR_EPS, MAX_BRANCH_TRANSLATIONAL, ROOT_SAMPLES, VERIFY_TOL};
use crate::translation::{
    excess_residuals, intersect_into, LocusKind, Pieces, TransFail, TransLocus,
};
use arrayvec::ArrayVec;
use smallvec::SmallVec;

/// Most branches the decomposition may open (product of every input
/// constraint's alternatives). Beyond it the solve is refused.
pub const MAX_BRANCHES: usize = 4096;

/// Most input constraints in one problem.
pub const MAX_CONSTRAINTS: usize = 64;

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

/// Solves `problem`.
pub fn solve_with(problem: &Problem, opts: &SolveOptions) -> Result<SolveReport, SolveError> {
    validate(problem)?;
    let mut alts: SmallVec<[catalogue::Alternatives; 8]> = SmallVec::new();
    for c in &problem.constraints {
        alts.push(catalogue::decompose(
            c,
            &problem.mobile[c.mobile],
            &problem.fixed[c.fixed],
        ));
    }
    let count = alts.iter().try_fold(1usize, |acc, a| {
        acc.checked_mul(a.len()).filter(|&n| n <= MAX_BRANCHES)
    });
    let Some(count) = count else {
        return Err(SolveError::TooManyBranches {
            count: alts
                .iter()
                .map(|a| a.len())
                .fold(1usize, |a, b| a.saturating_mul(b)),
            limit: MAX_BRANCHES,
        });
    };
    let reference = opts.reference.unwrap_or_else(Isometry3::identity);
    let mut solutions: Vec<Solution> = Vec::with_capacity(2 * count.min(64));
    let mut diagnoses: Vec<Diagnosis> = Vec::new();
    let mut branch = Branch::default();
    let mut split: Vec<Branch> = Vec::new();
    let mut ws = Workspace {
        memoize: count > 1,
        ..Workspace::default()
    };
    for k in 0..count {
        // The k-th combination of alternatives (mixed radix).
        branch.clear();
        let mut rest = k;
        for (i, a) in alts.iter().enumerate() {
            let (t, r) = a.get(rest % a.len());
            rest /= a.len();
            let src = Sources::one(i);
            if let Some(c) = t {
                branch.trans.push(Tagged { c, src });
            }
            if let Some(c) = r {
                branch.rot.push(Tagged { c, src });
            }
        }
        combine(&mut branch, &mut split, |outcome, b| {
            conclude(
                problem,
                outcome,
                b,
                &reference,
                &mut ws,
                &mut solutions,
                &mut diagnoses,
            )
        });
    }
    Ok(finish(solutions, diagnoses))
}

/// Storage reused from one branch to the next.
#[derive(Debug, Default)]
struct Workspace {
    cands: Candidates,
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
    conflict: Option<(Sources, String)>,
}

impl Workspace {
    /// The rotational candidates of `rot` into `self.cands`, reusing an
    /// identical earlier synthesis: returns the conflict when there is none.
    fn synthesize(&mut self, rot: &[Tagged<Rotational>]) -> Option<(Sources, String)> {
        if let Some(m) = self.memo.iter().find(|m| m.key.as_slice() == rot) {
            self.cands.clear();
            self.cands.extend(m.cands.iter().cloned());
            return m.conflict.clone();
        }
        let conflict = synthesize_into(rot, &mut self.cands, &mut self.synth);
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

/// Acts on what combination concluded about branch `b`.
fn conclude(
    problem: &Problem,
    outcome: Outcome,
    b: &Branch,
    reference: &Isometry3<f64>,
    ws: &mut Workspace,
    solutions: &mut Vec<Solution>,
    diagnoses: &mut Vec<Diagnosis>,
) {
    match outcome {
        Outcome::Incompatible { conflict, reason } => diagnoses.push(Diagnosis {
            status: Status::Incompatible,
            constraints: conflict.indices(),
            reason,
        }),
        Outcome::Undecided { constraints } => diagnoses.push(Diagnosis {
            status: Status::NotDecoupled,
            constraints: constraints.indices(),
            reason: format!(
                "combination did not finish within {} rewriting steps",
                crate::combine::MAX_COMBINATION_ROUNDS
            ),
        }),
        Outcome::Alive => synthesize_branch(problem, b, reference, ws, solutions, diagnoses),
    }
}

fn finish(mut solutions: Vec<Solution>, mut diagnoses: Vec<Diagnosis>) -> SolveReport {
    dedupe(&mut solutions);
    diagnoses.sort_by(|a, b| {
        (a.status as u8, &a.constraints, &a.reason).cmp(&(
            b.status as u8,
            &b.constraints,
            &b.reason,
        ))
    });
    diagnoses.dedup();
    let complete = !diagnoses.iter().any(|d| d.status == Status::NotDecoupled);
    let mut redundant: Vec<usize> = solutions
        .iter()
        .flat_map(|s| s.redundant.iter().copied())
        .collect();
    redundant.sort_unstable();
    redundant.dedup();
    let status = if solutions.is_empty() {
        if complete {
            Status::Incompatible
        } else {
            Status::NotDecoupled
        }
    } else if solutions.iter().all(|s| s.dof() == 0) {
        if redundant.is_empty() {
            Status::WellConstrained
        } else {
            Status::Redundant
        }
    } else {
        Status::UnderConstrained
    };
    let mut conflicting = Vec::new();
    if solutions.is_empty() {
        for d in diagnoses
            .iter()
            .filter(|d| d.status == Status::Incompatible)
        {
            conflicting.extend_from_slice(&d.constraints);
        }
        conflicting.sort_unstable();
        conflicting.dedup();
    }
    SolveReport {
        status,
        solutions,
        diagnoses,
        complete,
        conflicting,
        redundant,
    }
}

/// Removes solutions that describe the same poses (in place: the kept
/// ones are not copied).
fn dedupe(sols: &mut Vec<Solution>) {
    if sols.len() < 2 {
        return;
    }
    // Called only on pairs whose cheap keys (below) already agree.
    let same = |o: &Solution, s: &Solution| {
        same_pose(&o.representative, &s.representative)
            && (s.dof() == 0
                || o.project(&s.representative, None)
                    .is_some_and(|(_, p)| same_pose(&p, &s.representative)))
            && (s.dof() == 0
                || s.project(&o.representative, None)
                    .is_some_and(|(_, p)| same_pose(&p, &o.representative)))
    };
    // Cheap keys first (DOF and representative translation, contiguous):
    // the full comparison runs only on pairs that pass them.
    let keys: Vec<(usize, Vector3<f64>)> = sols
        .iter()
        .map(|s| (s.dof(), s.representative.translation.vector))
        .collect();
    let near = |a: &(usize, Vector3<f64>), b: &(usize, Vector3<f64>)| {
        a.0 == b.0 && (a.1 - b.1).norm_squared() < SAME_POSE_TOL * SAME_POSE_TOL
    };
    let mut keep: Vec<bool> = Vec::with_capacity(sols.len());
    for i in 0..sols.len() {
        let dup = (0..i).any(|j| keep[j] && near(&keys[j], &keys[i]) && same(&sols[j], &sols[i]));
        keep.push(!dup);
    }
    if keep.iter().all(|&k| k) {
        return;
    }
    let mut k = keep.iter();
    sols.retain(|_| *k.next().unwrap_or(&true));
}

/// Two poses closer than this (metres, radians) are the same solution.
const SAME_POSE_TOL: f64 = 1e3 * LINEAR_EPS;

fn same_pose(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < SAME_POSE_TOL
        && crate::geometry::rotation_distance(&a.rotation, &b.rotation) < SAME_POSE_TOL
}

/// Deterministic, well-spread sample parameters for a rotational family.
fn family_samples(fam: &RotFamily) -> impl Iterator<Item = Params> + '_ {
    let golden = 0.618_033_988_749_894_9_f64;
    (1..=24).map(move |i| {
        let u = |k: usize| ((i * (2 * k + 1)) as f64 * golden).fract();
        let mut p = Params::new();
        match fam {
            RotFamily::Free => {
                // A rotation vector of length < π in a spread direction.
                let v = nalgebra::Vector3::new(u(0) - 0.5, u(1) - 0.5, u(2) - 0.5);
                let v = v.normalize() * (PI * u(3)).min(3.0);
                p.extend([v.x, v.y, v.z]);
            }
            RotFamily::Fixed(_) => {}
            RotFamily::Axis { .. } => p.push(-PI + 2.0 * PI * u(0)),
            RotFamily::Cone { .. } => p.extend([-PI + 2.0 * PI * u(0), -PI + 2.0 * PI * u(1)]),
            RotFamily::TwoAngle(two) => {
                let intervals = &two.intervals;
                let (lo, hi) = intervals[i % intervals.len()];
                p.push(lo + (hi - lo) * (0.05 + 0.9 * u(0)));
            }
        }
        p
    })
}

fn trans_sources(b: &Branch, which: usize) -> Sources {
    b.trans.get(which).map(|t| t.src).unwrap_or_default()
}

fn rot_sources(b: &Branch) -> Sources {
    b.rot
        .iter()
        .fold(Sources::default(), |s, r| s.union(&r.src))
}

/// Synthesises the solutions of one combined branch.
fn synthesize_branch(
    problem: &Problem,
    b: &Branch,
    reference: &Isometry3<f64>,
    ws: &mut Workspace,
    out: &mut Vec<Solution>,
    diag: &mut Vec<Diagnosis>,
) {
    if b.trans.len() > MAX_BRANCH_TRANSLATIONAL {
        diag.push(Diagnosis {
            status: Status::NotDecoupled,
            constraints: b.trans.iter().fold(Sources::default(), |s, t| s.union(&t.src)).indices(),
            reason: format!("more than {MAX_BRANCH_TRANSLATIONAL} translational constraints remain in one branch"),
        });
        return;
    }
    if let Some((conflict, reason)) = ws.synthesize(&b.rot) {
        diag.push(Diagnosis {
            status: Status::Incompatible,
            constraints: conflict.indices(),
            reason,
        });
        return;
    }
    let cs: SmallVec<[Translational; 4]> = b.trans.iter().map(|t| t.c).collect();
    let trans = TransSet::new(&cs);
    for cand in ws.cands.iter() {
        let mut redundant: Vec<usize> = b.redundant.to_vec();
        redundant.extend_from_slice(&cand.redundant);
        redundant.sort_unstable();
        redundant.dedup();
        let fam = &cand.family;
        if fam.dof() == 0 {
            fixed_rotation(
                problem, b, &trans, fam, &redundant, None, reference, out, diag,
            );
            continue;
        }
        // Find the generic structure of the translational intersection:
        // the kind of each piece.
        let mut kinds: ArrayVec<LocusKind, 8> = ArrayVec::new();
        let failure = if trans.len() <= 1 {
            // No translational constraint, or one: a single piece of the
            // same kind at every rotation, nothing to sample.
            kinds.push(
                trans
                    .first()
                    .map_or(LocusKind::Free, Translational::locus_kind),
            );
            None
        } else {
            // Two buffers: the best intersection so far and the current one.
            let mut bufs = [Pieces::new(), Pieces::new()];
            let (best, failure) = sample_structure(fam, &trans, &mut bufs);
            if let Some(b) = best {
                kinds.extend(bufs[b].iter().map(TransLocus::kind));
            }
            failure
        };
        match (!kinds.is_empty(), failure) {
            (true, _) => {
                for (component, &kind) in kinds.iter().enumerate() {
                    out.push(unverified(
                        fam,
                        &trans,
                        component,
                        kind,
                        &redundant,
                        Log::from_slice(&b.log),
                    ));
                    let sol = out.last_mut().expect("just pushed");
                    if let Some((p, pose)) =
                        sol.project(reference, None).or_else(|| any_instance(sol))
                    {
                        sol.representative = pose;
                        sol.representative_params = p;
                    }
                    accept_last(problem, out, diag);
                }
            }
            (false, Some(TransFail::Inconsistent { which, .. })) if fam.dof() == 1 => {
                // A condition on the one rotational parameter: find its roots.
                let roots = excess_roots(fam, &trans);
                if roots.is_empty() {
                    diag.push(Diagnosis {
                        status: Status::NotDecoupled,
                        constraints: trans_sources(b, which).union(&rot_sources(b)).indices(),
                        reason: "a translational condition on the rotation has no root found by 1-D search".into(),
                    });
                }
                for r in roots {
                    let note = "rotation found by 1-D root finding along the rotational family";
                    fixed_rotation(
                        problem,
                        b,
                        &trans,
                        &RotFamily::Fixed(r),
                        &redundant,
                        Some(note),
                        reference,
                        out,
                        diag,
                    );
                }
            }
            (false, Some(e)) => {
                let which = match e {
                    TransFail::Inconsistent { which, .. } | TransFail::Unsupported { which } => {
                        Some(which)
                    }
                    _ => None,
                };
                let reason = match e {
                    TransFail::Inconsistent { .. } => "the translational constraints impose a condition on the rotation that the rewriting rules did not make explicit",
                    TransFail::Unsupported { .. } => "the translational loci intersect in a curve without closed form",
                    _ => "too many translational constraints",
                };
                let src = which
                    .map(|w| trans_sources(b, w))
                    .unwrap_or_default()
                    .union(&rot_sources(b));
                diag.push(Diagnosis {
                    status: Status::NotDecoupled,
                    constraints: src.indices(),
                    reason: reason.into(),
                });
            }
            (false, None) => diag.push(Diagnosis {
                status: Status::NotDecoupled,
                constraints: rot_sources(b).indices(),
                reason: "no sampled rotation of the family admits a translation".into(),
            }),
        }
    }
}

/// The generic structure of the translational intersection along `fam`:
/// which of `bufs` holds it, or the failure. The number of discrete pieces
/// can vary with the rotation: the sample with the most is kept.
fn sample_structure(
    fam: &RotFamily,
    trans: &[Translational],
    bufs: &mut [Pieces; 2],
) -> (Option<usize>, Option<TransFail>) {
    let mut best: Option<usize> = None;
    let mut found = 0;
    for p in family_samples(fam) {
        let Some(r) = fam.instance(&p) else { continue };
        let cur = best.map_or(0, |b| 1 - b);
        match intersect_into(trans.iter().map(|t| t.locus(&r)), &mut bufs[cur]) {
            Ok(()) => {
                let pieces = &bufs[cur];
                let discrete = pieces.len() > 1 || pieces.iter().any(|x| x.dof() == 0);
                if best.is_none_or(|b| pieces.len() > bufs[b].len()) {
                    best = Some(cur);
                }
                found += 1;
                if !discrete || found >= 8 {
                    break;
                }
            }
            Err(TransFail::Empty) => continue,
            Err(e) => return (best, best.is_none().then_some(e)),
        }
    }
    (best, None)
}

/// A solution on piece `component` (of kind `kind`) of the family, before
/// its representative is chosen and it is verified ([`accept_last`]).
fn unverified(
    fam: &RotFamily,
    trans: &TransSet,
    component: usize,
    kind: LocusKind,
    redundant: &[usize],
    notes: Log,
) -> Solution {
    Solution {
        rotation: fam.clone(),
        trans: trans.clone(),
        component,
        trans_dof: kind.dof(),
        locus_kind: kind,
        redundant: redundant.to_vec(),
        representative: Isometry3::identity(),
        representative_params: Params::new(),
        residual: f64::INFINITY,
        notes,
    }
}

fn any_instance(sol: &Solution) -> Option<(Params, Isometry3<f64>)> {
    let n = sol.dof();
    for k in 0..64 {
        let mut p = Params::new();
        for i in 0..n {
            p.push(((k * 7 + i * 3) as f64 * 0.618_033_988_749_895).fract() * 2.0 - 1.0);
        }
        if let Some(x) = sol.instance(&p) {
            return Some((p, x));
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn fixed_rotation(
    problem: &Problem,
    b: &Branch,
    trans: &TransSet,
    fam: &RotFamily,
    redundant: &[usize],
    note: Option<&'static str>,
    reference: &Isometry3<f64>,
    out: &mut Vec<Solution>,
    diag: &mut Vec<Diagnosis>,
) {
    let &RotFamily::Fixed(r) = fam else { return };
    let mut pieces = Pieces::new();
    match intersect_into(trans.iter().map(|t| t.locus(&r)), &mut pieces) {
        Ok(()) => {
            for (component, piece) in pieces.iter().enumerate() {
                let mut notes = Log::from_slice(&b.log);
                notes.extend(note);
                out.push(unverified(
                    fam,
                    trans,
                    component,
                    piece.kind(),
                    redundant,
                    notes,
                ));
                let sol = out.last_mut().expect("just pushed");
                // The rotation is fixed: project onto this piece directly.
                let (pt, t) = piece.project(&reference.translation.vector);
                sol.representative = crate::solution::pose(&r, &t);
                sol.representative_params = pt.iter().copied().collect();
                accept_last(problem, out, diag);
            }
        }
        Err(TransFail::Empty) => diag.push(Diagnosis {
            status: Status::Incompatible,
            constraints: b
                .trans
                .iter()
                .fold(rot_sources(b), |s, t| s.union(&t.src))
                .indices(),
            reason: "for the rotation these constraints fix, the translational loci do not meet"
                .into(),
        }),
        Err(TransFail::Inconsistent { which, .. }) => diag.push(Diagnosis {
            status: Status::Incompatible,
            constraints: trans_sources(b, which).union(&rot_sources(b)).indices(),
            reason:
                "for the rotation these constraints fix, a translational constraint cannot hold"
                    .into(),
        }),
        Err(TransFail::Unsupported { which }) => diag.push(Diagnosis {
            status: Status::NotDecoupled,
            constraints: trans_sources(b, which).indices(),
            reason: "the translational loci intersect in a curve without closed form".into(),
        }),
        Err(TransFail::TooMany) => diag.push(Diagnosis {
            status: Status::NotDecoupled,
            constraints: vec![],
            reason: "too many translational constraints".into(),
        }),
    }
}

/// Verifies a solution before returning it: the representative and sampled
/// instances must satisfy every input constraint.
///
/// The solution is the last of `out` (verified where it was built, not
/// copied); it is removed again if it fails.
fn accept_last(problem: &Problem, out: &mut Vec<Solution>, diag: &mut Vec<Diagnosis>) {
    let Some(sol) = out.last_mut() else { return };
    let res = max_residual(problem, &sol.representative);
    sol.residual = res;
    let mut worst = res;
    if sol.dof() > 0 {
        // A subspace is also checked away from its representative: at one
        // instance with every parameter moved (a second if the first falls
        // outside the valid region).
        for k in 0..2 {
            let mut p = sol.representative_params.clone();
            for (i, x) in p.iter_mut().enumerate() {
                *x += 0.1 * (1.0 + k as f64) * (if (i + k) % 2 == 0 { 1.0 } else { -0.7 });
            }
            if let Some((r, t)) = sol.instance_parts(&p) {
                worst = worst.max(max_residual_at(problem, &r, &t));
                break;
            }
        }
    }
    let finite = sol
        .representative
        .translation
        .vector
        .iter()
        .all(|x| x.is_finite())
        && sol
            .representative
            .rotation
            .coords
            .iter()
            .all(|x| x.is_finite());
    if !(finite && worst.is_finite() && worst <= VERIFY_TOL) {
        out.pop();
        diag.push(Diagnosis {
            status: Status::NotDecoupled,
            constraints: (0..problem.constraints.len()).collect(),
            reason: format!("a candidate solution failed verification (residual {worst:e}); withheld rather than returned wrong"),
        });
    }
}

/// Rotations, along a 1-DOF rotational family, where the translational
/// equations left over vanish together: local minima of their norm found by
/// sampling, refined by golden section and then Gauss–Newton.
fn excess_roots(fam: &RotFamily, trans: &[Translational]) -> Vec<Rotation3<f64>> {
    let Some(ranges) = fam.intervals() else {
        return vec![];
    };
    let e = |th: f64| -> Option<ArrayVec<f64, 80>> {
        let r = fam.instance(&[th])?;
        excess_residuals(trans.iter().map(|t| t.locus(&r)))
    };
    let norm = |th: f64| {
        e(th)
            .map(|v| v.iter().map(|x| x * x).sum::<f64>().sqrt())
            .unwrap_or(f64::INFINITY)
    };
    let mut out: Vec<Rotation3<f64>> = Vec::new();
    for &(lo, hi) in ranges {
        let n = ROOT_SAMPLES;
        let step = (hi - lo) / n as f64;
        let vals: Vec<f64> = (0..=n).map(|i| norm(lo + step * i as f64)).collect();
        for i in 0..=n {
            let left = if i == 0 { f64::INFINITY } else { vals[i - 1] };
            let right = if i == n { f64::INFINITY } else { vals[i + 1] };
            if !(vals[i] <= left && vals[i] <= right && vals[i].is_finite()) {
                continue;
            }
            // Golden section on the norm around the sample.
            let (mut a, mut b) = (
                (lo + step * (i as f64 - 1.0)).max(lo),
                (lo + step * (i as f64 + 1.0)).min(hi),
            );
            let g = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..60 {
                let m1 = b - g * (b - a);
                let m2 = a + g * (b - a);
                if norm(m1) < norm(m2) {
                    b = m2;
                } else {
                    a = m1;
                }
            }
            // Gauss–Newton on the residual vector.
            let mut th = 0.5 * (a + b);
            for _ in 0..30 {
                let (Some(e0), Some(ep), Some(em)) = (e(th), e(th + 1e-7), e(th - 1e-7)) else {
                    break;
                };
                let (mut jj, mut je) = (0.0, 0.0);
                for k in 0..e0.len().min(ep.len()).min(em.len()) {
                    let j = (ep[k] - em[k]) / 2e-7;
                    jj += j * j;
                    je += j * e0[k];
                }
                if jj < 1e-300 {
                    break;
                }
                let d = je / jj;
                th -= d.clamp(-step, step);
                if d.abs() < 1e-16 {
                    break;
                }
            }
            if norm(th) < CONSISTENCY_EPS {
                if let Some(r) = fam.instance(&[th]) {
                    if !out.iter().any(|o| (o.matrix() - r.matrix()).norm() < 1e-9) {
                        out.push(r);
                    }
                }
            }
        }
    }
    out
}
