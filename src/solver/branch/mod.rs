//! Synthesis of one combined branch (paper §2.3, DESIGN.md 3.5): the
//! rotational candidates first, then for each the translational
//! intersection, as finite poses or subspaces; every solution goes through
//! [`Sink::accept_last`].

mod structure;

use arrayvec::ArrayVec;
use nalgebra::{Isometry3, Rotation3};
use smallvec::SmallVec;

use super::enumerate::Workspace;
use super::numeric::{descent, excess, roots};
use super::sink::{Claim, Pending, Sink};
use super::Problem;
use crate::catalogue::Alternatives;
use crate::combine::{Branch, Notes, Outcome, MAX_COMBINATION_ROUNDS};
use crate::fundamental::{Locus, LocusKind, Rotational, Sources, Tagged, Translational};
use crate::numeric::{Params, GOLDEN};
use crate::rotation::RotFamily;
use crate::solution::{Solution, Status, TransSet};
use crate::tol::{CONSISTENCY_EPS, MAX_BRANCH_TRANSLATIONAL};
use crate::translation::{conflict_gap, minimal_conflict, Pieces, TransFail};

/// Tries of [`any_instance`] before a subspace is left without a
/// representative (and fails verification).
const INSTANCE_TRIES: usize = 64;

/// The largest miss (radians) of the rewritten rotational constraints
/// needed to prove a branch incompatible without a search, away from a
/// degenerate configuration ([`rewritten_miss`] asks less of
/// a task whose features are long). There the rewriting is exact but for
/// the choices its rules make with [`crate::tol::LINEAR_EPS`] (a sphere
/// taken as tangent to a line it misses by 1e-9 m), which move a derived
/// direction by at most √(2·1e-9 m · L) / L over a lever arm L: under
/// 5e-3 rad for features from 0.1 mm. Twice that is clear of them; the
/// 3-2-1 and pin branches users build miss by 0.3 rad typically.
const REWRITTEN_MISS: f64 = 1e-2;

/// The least miss (radians) that proves a branch incompatible: above the
/// rules' relative decisions (an arccosine's argument clamped within
/// [`crate::tol::ANGULAR_EPS`] of 1 moves an angle by √(2·1e-9) < 5e-5).
const REWRITTEN_MISS_FLOOR: f64 = 1e-4;

/// The share of the task's extent by which a closed-form root may move
/// when a line–quadric discriminant within its relative tolerance (1e-12)
/// is taken as a tangency: √1e-12.
const DISCRIMINANT_MOVE: f64 = 1e-6;

/// The largest gap between the loci of two rewritten translational
/// constraints a rule found in conflict, relative to the task's extent
/// ([`super::extent`]), needed to prove a branch incompatible without a
/// search, away from a degenerate configuration
/// ([`BranchCtx::rewritten_gap`] asks less of a task whose features are
/// long). The rules' decisions with
/// [`crate::tol::LINEAR_EPS`] move a derived point by at most
/// √(2·1e-9 m · L) over a length L (a sphere taken as tangent to a line it
/// misses): under 1e-2 L for every L from 20 µm. The dead side of a
/// distance to a face misses by twice the distance.
const REWRITTEN_GAP: f64 = 1e-2;

/// The smallest gap that proves anything (metres), whatever the extent.
const SMALLEST_GAP: f64 = 1e-6;

/// One combined branch being synthesised, with what its solutions need.
pub(super) struct BranchCtx<'a> {
    problem: &'a Problem,
    b: &'a Branch,
    reference: &'a Isometry3<f64>,
    /// The decomposition and the branch's index in it (its constraints
    /// before the rewriting, for certifying an incompatibility).
    origin: (&'a [Alternatives], usize),
    /// Whether the certified search may decide (not near a degenerate
    /// configuration, where the rewritten constraints it searches are
    /// approximations of the input).
    certify: bool,
}

impl<'a> BranchCtx<'a> {
    /// Branch `b` (combined from branch `k` of `alts`) of `problem`;
    /// representatives nearest to `reference`; `certify`: whether the
    /// certified search may decide.
    pub(super) fn new(
        problem: &'a Problem,
        b: &'a Branch,
        reference: &'a Isometry3<f64>,
        origin: (&'a [Alternatives], usize),
        certify: bool,
    ) -> Self {
        BranchCtx {
            problem,
            b,
            reference,
            origin,
            certify,
        }
    }

    /// The branch as it was decomposed, before the rewriting rules (whose
    /// decisions near a degenerate configuration are approximate): its
    /// equations are the input constraints'.
    fn original(&self) -> Branch {
        let mut original = Branch {
            length: self.b.length,
            ..Branch::default()
        };
        super::enumerate::fill_branch(self.origin.0, self.origin.1, &mut original);
        original
    }

    /// The input constraints behind translational constraint `which`.
    fn trans_sources(&self, which: usize) -> Sources {
        self.b.trans.get(which).map(|t| t.src).unwrap_or_default()
    }

    /// The input constraints behind the rotational constraints.
    fn rot_sources(&self) -> Sources {
        self.b
            .rot
            .iter()
            .fold(Sources::default(), |s, r| s.union(&r.src))
    }

    /// The input constraints behind every constraint of the branch.
    fn all_sources(&self) -> Sources {
        self.b
            .trans
            .iter()
            .fold(self.rot_sources(), |s, t| s.union(&t.src))
    }

    /// Acts on what combination concluded about the branch.
    pub(super) fn conclude(&self, outcome: Outcome, ws: &mut Workspace, sink: &mut Sink) {
        match outcome {
            Outcome::Incompatible {
                conflict,
                reason,
                miss,
            } => {
                // Whatever the rules rewrote so far holds on any solution
                // of the branch: its rotational constraints may prove it.
                let rot = Some(&self.b.rot[..]);
                if self.proven_incompatible(rot, miss, conflict, &reason, sink) {
                    return;
                }
                // A rule decided with a tolerance: certify on the branch as
                // it was before the rewriting.
                let claim = Claim::Incompatible {
                    nearly: f64::INFINITY,
                };
                self.hand_over(None, claim, conflict, &reason, sink);
            }
            Outcome::Undecided { constraints } => {
                let why = format!(
                    "combination did not finish within {MAX_COMBINATION_ROUNDS} rewriting steps"
                );
                self.hand_over(None, Claim::Undecided, constraints, &why, sink);
            }
            Outcome::Alive => self.synthesize(ws, sink),
        }
    }

    /// Rejects the branch as incompatible (sources `src`, `reason`) without
    /// the numeric stage's search when that search could find nothing: its
    /// own rotational constraints, before the rewriting, prove that every
    /// rotation misses one of them by at least [`descent::NEARLY_SATISFIED`]
    /// ([`Sink::proves_miss`], exact); or, away from a degenerate
    /// configuration, the two rewritten translational constraints in
    /// conflict miss each other by `gap` metres, at least
    /// [`Self::rewritten_gap`], or the `rewritten` rotational ones prove a
    /// miss of [`rewritten_miss`]. Whether it did.
    fn proven_incompatible(
        &self,
        rewritten: Option<&[Tagged<Rotational>]>,
        gap: f64,
        src: Sources,
        reason: &str,
        sink: &mut Sink,
    ) -> bool {
        let proven = self.certify && {
            let moves = self.tolerance_moves(sink);
            gap.is_finite() && gap >= self.rewritten_gap(moves)
                || rewritten.is_some_and(|rot| sink.proves_miss(rot, rewritten_miss(moves)))
        } || sink.proves_miss(&self.original().rot, descent::NEARLY_SATISFIED);
        if proven {
            sink.reject(Status::Incompatible, src, reason);
        }
        proven
    }

    /// How far a rule's decision with a tolerance can move what the
    /// rewriting derives, with the task's smallest lever `ℓ`
    /// ([`super::smallest_feature`], found once a solve): a sphere within
    /// 2·r·[`CONSISTENCY_EPS`] of tangent to a plane taken as touching it,
    /// or a discriminant within rounding of zero, moves a derived point by
    /// at most √(2·E·1e-8) or 1e-6·E (`E` the task's extent); over a lever
    /// arm of at least `ℓ` that turns a derived direction by that over
    /// `ℓ`. (metres, `ℓ`)
    fn tolerance_moves(&self, sink: &mut Sink) -> (f64, f64) {
        let e = self.b.length;
        let moved = (2.0 * e * CONSISTENCY_EPS)
            .sqrt()
            .max(DISCRIMINANT_MOVE * e);
        let feature = *sink
            .feature
            .get_or_insert_with(|| super::smallest_feature(self.problem));
        (moved, feature)
    }

    /// The gap between two rewritten translational loci that proves this
    /// branch incompatible: twice what a tolerance decision can move a
    /// derived point (`moves`, [`Self::tolerance_moves`]), directly or
    /// through a turned direction over the extent `E`, between
    /// [`SMALLEST_GAP`] and [`REWRITTEN_GAP`]·E.
    fn rewritten_gap(&self, (moved, feature): (f64, f64)) -> f64 {
        let e = self.b.length;
        (2.0 * moved * (1.0 + e / feature))
            .clamp(SMALLEST_GAP, (REWRITTEN_GAP * e).max(SMALLEST_GAP))
    }

    /// Synthesises the solutions of the branch: rotational candidates, then
    /// each candidate's translational pieces.
    fn synthesize(&self, ws: &mut Workspace, sink: &mut Sink) {
        let b = self.b;
        if b.trans.len() > MAX_BRANCH_TRANSLATIONAL {
            let src = b
                .trans
                .iter()
                .fold(Sources::default(), |s, t| s.union(&t.src));
            let why = format!("more than {MAX_BRANCH_TRANSLATIONAL} translational constraints remain in one branch");
            self.hand_over(None, Claim::Undecided, src, &why, sink);
            return;
        }
        if let Some(c) = ws.synthesize(&b.rot) {
            if self.proven_incompatible(Some(&b.rot), 0.0, c.src, &c.reason, sink) {
                return;
            }
            // Near a degenerate configuration the synthesis (on the
            // rewritten constraints) can miss a rotation: the
            // incompatibility is claimed only when no pose is near.
            let nearly = descent::best_rotation_residual(&self.b.rot);
            self.hand_over(None, Claim::Incompatible { nearly }, c.src, &c.reason, sink);
            return;
        }
        let cs: SmallVec<[Translational; 4]> = b.trans.iter().map(|t| t.c).collect();
        let trans = TransSet::new(&cs);
        // A rotational constraint a candidate's family did not need names
        // its sources, but for those a translational constraint of the
        // branch still carries.
        let carried = b
            .trans
            .iter()
            .fold(Sources::default(), |s, t| s.union(&t.src));
        for cand in ws.cands.iter() {
            let mut redundant: Vec<usize> = b.redundant.to_vec();
            redundant.extend(cand.redundant.iter().filter(|&&i| !carried.contains(i)));
            redundant.sort_unstable();
            redundant.dedup();
            match &cand.family {
                RotFamily::Fixed(r) => self.fixed_rotation(&trans, r, &redundant, None, sink),
                fam => self.rotation_family(fam, &trans, &redundant, sink),
            }
        }
    }

    /// The solutions of a rotational family with DOF > 0: one subspace per
    /// generic piece of the translational intersection, or the rotations
    /// where a translational condition holds (1-DOF families), or a
    /// diagnosis.
    fn rotation_family(
        &self,
        fam: &RotFamily,
        trans: &TransSet,
        redundant: &[usize],
        sink: &mut Sink,
    ) {
        let (kinds, valid, failure) = self.structure(fam, trans);
        let pieces = |kinds: &[LocusKind], valid: Option<&Params>, sink: &mut Sink| {
            for (component, &kind) in kinds.iter().enumerate() {
                let notes = Notes::from_slice(&self.b.log);
                sink.push(unverified(fam, trans, component, kind, redundant, notes));
                self.place_and_verify(valid, sink);
            }
        };
        match (!kinds.is_empty(), failure) {
            (true, _) => pieces(&kinds, valid.as_ref(), sink),
            (false, Some(TransFail::Inconsistent { which, .. }))
                if self.certified(fam, trans, redundant, self.trans_sources(which), true, sink) => {
            }
            (false, Some(TransFail::Inconsistent { which, .. })) if fam.dof() == 1 => {
                self.condition_roots(fam, trans, redundant, which, sink);
            }
            (false, Some(e)) => {
                let (which, reason) = match e {
                    TransFail::Inconsistent { which, .. } => (Some(which), "the translational constraints impose a condition on the rotation that the rewriting rules did not make explicit"),
                    TransFail::Unsupported { which } => (Some(which), "the translational loci intersect in a curve without closed form"),
                    _ => (None, "too many translational constraints"),
                };
                let src = which
                    .map(|w| self.trans_sources(w))
                    .unwrap_or_default()
                    .union(&self.rot_sources());
                self.hand_over(None, Claim::Undecided, src, reason, sink);
            }
            // No sample met a rotation where the loci meet: the certified
            // search proves where they do, if it finishes (it cannot where
            // they meet over a region: its roots are not isolated), before
            // a descent looks for that region (six descents a branch: in
            // one random set of three, 5.4 times the search's instructions).
            (false, None)
                if self.certified(fam, trans, redundant, self.all_sources(), false, sink) => {}
            (false, None) => match self.valid_by_descent(fam, trans) {
                Some((kinds, valid)) => pieces(&kinds, Some(&valid), sink),
                None => self.hand_over(
                    None,
                    Claim::Undecided,
                    self.rot_sources(),
                    "no sampled rotation of the family admits a translation",
                    sink,
                ),
            },
        }
    }

    /// A condition on the one rotational parameter of `fam` (the
    /// translational constraint `which` inconsistent at a generic
    /// rotation): the solutions at its roots, found by 1-D search (else by
    /// a descent), handed to the numeric stage as not proven complete.
    fn condition_roots(
        &self,
        fam: &RotFamily,
        trans: &TransSet,
        redundant: &[usize],
        which: usize,
        sink: &mut Sink,
    ) {
        // A condition on the one rotational parameter: find its roots.
        let (roots, excluded) = excess::excess_roots(fam, trans);
        if roots.is_empty() {
            // The 1-D search can miss a root (a sharp minimum
            // between samples): a descent on the branch's equations
            // may still find one. Whatever it finds is returned,
            // and the answer says it may not be all.
            let src = self.trans_sources(which).union(&self.rot_sources());
            let found = self.rotation_by_descent(fam);
            match (found.is_some(), excluded) {
                (false, Some(nearly)) => {
                    // Samples, not a proof: the certified search
                    // could not decide this family.
                    let reason = format!("a translational condition on the rotation has no root along the family by its sampled bound ({nearly:.1e}), which is not a proof (the certified search could not decide this family)");
                    self.hand_over(None, Claim::Undecided, src, &reason, sink);
                }
                (false, None) => {
                    let reason =
                        "a translational condition on the rotation has no root found by 1-D search";
                    self.hand_over(None, Claim::Undecided, src, reason, sink);
                }
                (true, _) => {
                    let reason = "a translational condition on the rotation: its 1-D search found no root, a local descent found one; others may be missing";
                    self.hand_over(None, Claim::Undecided, src, reason, sink);
                }
            }
            if let Some(r) = found {
                let note = "rotation found by a local descent on the branch's equations";
                self.fixed_rotation(trans, &r, redundant, Some(note), sink);
            }
        }
        if !roots.is_empty() {
            let src = self.trans_sources(which).union(&self.rot_sources());
            let reason = format!("a translational condition on the rotation: its 1-D search found {} root(s) by sampling; the certified search could not prove there is no other", roots.len());
            self.hand_over(None, Claim::Undecided, src, &reason, sink);
        }
        for r in roots {
            let note = "rotation found by 1-D root finding along the rotational family";
            self.fixed_rotation(trans, &r, redundant, Some(note), sink);
        }
    }

    /// The certified search along a family of one or two parameters
    /// ([`roots::certified_roots`]), for a family where the loci meet only at
    /// some rotations: when it proves where every such rotation is, the
    /// solutions at those rotations (or the branch's incompatibility, with
    /// sources `src` and the rotational ones) are added and this is true;
    /// otherwise nothing is added.
    fn certified(
        &self,
        fam: &RotFamily,
        trans: &TransSet,
        redundant: &[usize],
        src: Sources,
        roots_expected: bool,
        sink: &mut Sink,
    ) -> bool {
        let found = self
            .certify
            .then(|| roots::certified_roots(self.b, fam, trans, roots_expected));
        let Some(roots) = found.flatten() else {
            return false;
        };
        if roots.is_empty() {
            let reason = "the translational constraints hold at no rotation of the family (every interval of the rotation's parameter excluded by the certified search)";
            sink.reject(
                Status::Incompatible,
                src.union(&self.rot_sources()),
                reason.to_string(),
            );
        }
        for r in roots {
            self.fixed_rotation(trans, &r, redundant, Some(CERTIFIED_NOTE), sink);
        }
        true
    }

    /// Hands the branch to the numeric stage ([`super::numeric`]),
    /// which searches it once every branch is synthesised: `claim` is what
    /// the symbolic stage concluded, `near` a pose to start from.
    #[cold]
    fn hand_over(
        &self,
        near: Option<&Isometry3<f64>>,
        claim: Claim,
        src: Sources,
        reason: &str,
        sink: &mut Sink,
    ) {
        sink.pending.push(Pending {
            branch: self.origin.1,
            claim,
            src,
            reason: reason.to_string(),
            near: near.copied(),
        });
    }

    /// Chooses the representative of the last solution of `sink` (nearest
    /// the reference, else at the rotational parameters `valid` where its
    /// loci were seen to meet, else any instance) and verifies it.
    fn place_and_verify(&self, valid: Option<&Params>, sink: &mut Sink) {
        let last = sink.solutions.len() - 1;
        let sol = &mut sink.solutions[last];
        if let Some((p, pose)) = sol
            .project(self.reference, None)
            .or_else(|| valid.and_then(|p| instance_at(sol, p)))
            .or_else(|| any_instance(sol))
        {
            sol.representative = pose;
            sol.representative_params = p;
        }
        if sink.last_verifies(self.problem) {
            return;
        }
        // The nearest pose can sit where the subspace is ill-conditioned (a
        // line nearly parallel to a plane): verify it at other instances
        // before withholding it.
        let sol = &mut sink.solutions[last];
        let alt = valid
            .and_then(|p| instance_at(sol, p))
            .or_else(|| any_instance(sol));
        if let Some((p, pose)) = alt {
            sol.representative = pose;
            sol.representative_params = p;
        }
        let start = sol.representative;
        let before = sink.solutions.len();
        sink.accept_last(self.problem);
        if sink.solutions.len() < before {
            // Withheld: the closed form is too ill-conditioned here to
            // verify. The numeric stage describes the branch from its
            // equations instead, starting where the closed form was.
            let why = "a closed-form subspace failed verification (ill-conditioned near a degenerate configuration)";
            self.hand_over(
                Some(&start),
                Claim::Undecided,
                self.all_sources(),
                why,
                sink,
            );
        }
    }

    /// The solutions at one rotation `r`: one per piece of the
    /// translational intersection, each projected onto directly.
    fn fixed_rotation(
        &self,
        trans: &TransSet,
        r: &Rotation3<f64>,
        redundant: &[usize],
        note: Option<&'static str>,
        sink: &mut Sink,
    ) {
        let mut pieces = Pieces::new();
        match trans.intersect_at(r, &mut pieces) {
            Ok(()) => {
                let fam = RotFamily::Fixed(*r);
                for (component, piece) in pieces.iter().enumerate() {
                    let mut notes = Notes::from_slice(&self.b.log);
                    notes.extend(note);
                    let sol = sink.push(unverified(
                        &fam,
                        trans,
                        component,
                        piece.kind(),
                        redundant,
                        notes,
                    ));
                    // The rotation is fixed: project onto this piece directly.
                    sol.fixed_piece = Some(*piece);
                    let (pt, t) = piece.project(&self.reference.translation.vector);
                    sol.representative = crate::solution::pose(r, &t);
                    sol.representative_params = pt.iter().copied().collect();
                    let polish = |x: &Isometry3<f64>| descent::polish_pose(&self.original(), x);
                    sink.accept_last_polished(self.problem, Some(&polish));
                }
            }
            Err(e @ (TransFail::Empty | TransFail::Inconsistent { .. })) => {
                let (src, reason) = match e {
                    TransFail::Inconsistent { which, .. } => (
                        self.trans_sources(which).union(&self.rot_sources()),
                        "for the rotation these constraints fix, a translational constraint cannot hold",
                    ),
                    _ => (
                        self.all_sources(),
                        "for the rotation these constraints fix, the translational loci do not meet",
                    ),
                };
                if note.is_none() {
                    // A closed-form rotation away from a degenerate
                    // configuration, where a translational constraint
                    // misses by a share of the task's extent (or two loci
                    // of a minimal conflict are that far apart): no nearby
                    // rotation can mend that.
                    if self.proven_incompatible(None, miss_at(trans, r, e), src, reason, sink) {
                        return;
                    }
                }
                // Near a degenerate configuration the rotation can be off
                // by more than the translation tolerates: polish it on the
                // branch's equations as decomposed (the rewritten ones may
                // be approximations) and try once more before concluding.
                let start = crate::solution::pose(r, &nalgebra::Vector3::zeros());
                let (best, polished) = descent::branch_polish(&self.original(), &start);
                let rp = polished.rotation.to_rotation_matrix();
                if note != Some(POLISHED) && best < descent::POLISHED_RESIDUAL {
                    self.fixed_rotation(trans, &rp, redundant, Some(POLISHED), sink);
                } else {
                    // How nearly this branch's own (rewritten) equations hold
                    // near that rotation: the decomposed ones also hold at
                    // the poses of its sibling branches.
                    let (nearly, _) = descent::branch_polish(self.b, &start);
                    let near = (best < descent::NEARLY_SATISFIED).then_some(&polished);
                    self.hand_over(near, Claim::Incompatible { nearly }, src, reason, sink);
                }
            }
            Err(TransFail::Unsupported { which }) => self.hand_over(
                None,
                Claim::Undecided,
                self.trans_sources(which).union(&self.rot_sources()),
                "the translational loci intersect in a curve without closed form",
                sink,
            ),
            Err(TransFail::TooMany) => self.hand_over(
                None,
                Claim::Undecided,
                self.all_sources(),
                "too many translational constraints",
                sink,
            ),
        }
    }
}

/// The miss of the rewritten rotational constraints that proves a branch
/// incompatible: twice the turn a tolerance decision can give a derived
/// direction (`moves`, [`BranchCtx::tolerance_moves`]), between
/// [`REWRITTEN_MISS_FLOOR`] and [`REWRITTEN_MISS`].
fn rewritten_miss((moved, feature): (f64, f64)) -> f64 {
    (2.0 * moved / feature).clamp(REWRITTEN_MISS_FLOOR, REWRITTEN_MISS)
}

/// How far (metres) the translational loci of `trans` at rotation `r`
/// miss each other, as intersecting them failed (`e`): the residual of an
/// inconsistent one, else the gap of a minimal conflict among them.
fn miss_at(trans: &TransSet, r: &Rotation3<f64>, e: TransFail) -> f64 {
    match e {
        TransFail::Inconsistent { residual, .. } => residual.abs(),
        _ => {
            let loci: ArrayVec<Locus, MAX_BRANCH_TRANSLATIONAL> =
                trans.iter().map(|t| t.locus(r)).collect();
            conflict_gap(&minimal_conflict(&loci, |l| *l), |l| *l)
        }
    }
}

/// The note of a solution whose rotation was polished numerically (near a
/// degenerate configuration) before its translation was found.
const POLISHED: &str = "rotation polished by a damped Gauss–Newton step on the branch's equations (near a degenerate configuration)";

/// A solution on piece `component` (of kind `kind`) of the family, before
/// its representative is chosen and it is verified ([`Sink::accept_last`]).
fn unverified(
    fam: &RotFamily,
    trans: &TransSet,
    component: usize,
    kind: LocusKind,
    redundant: &[usize],
    notes: Notes,
) -> Solution {
    Solution {
        rotation: fam.clone(),
        trans: trans.clone(),
        component,
        fixed_piece: None,
        trans_dof: kind.dof(),
        locus_kind: kind,
        redundant: redundant.to_vec(),
        representative: Isometry3::identity(),
        representative_params: Params::new(),
        residual: f64::INFINITY,
        notes,
        manifold: None,
    }
}

/// The instance of a subspace at rotational parameters `p` (where sampling
/// found its translational loci meet), translational parameters zero.
fn instance_at(sol: &Solution, p: &Params) -> Option<(Params, Isometry3<f64>)> {
    let mut q = p.clone();
    q.extend(std::iter::repeat_n(0.0, sol.dof().saturating_sub(p.len())));
    sol.instance(&q).map(|x| (q, x))
}

/// Some instance of a subspace whose projection of the reference failed:
/// parameters in [−1, 1) from a golden-ratio sequence.
fn any_instance(sol: &Solution) -> Option<(Params, Isometry3<f64>)> {
    let n = sol.dof();
    for k in 0..INSTANCE_TRIES {
        let mut p = Params::new();
        for i in 0..n {
            p.push(((k * 7 + i * 3) as f64 * GOLDEN).fract() * 2.0 - 1.0);
        }
        if let Some(x) = sol.instance(&p) {
            return Some((p, x));
        }
    }
    None
}

/// How a rotation of a certified search was found.
const CERTIFIED_NOTE: &str = "found by the numeric stage: the certified search along the rotational family (every other cell of its parameters excluded)";
