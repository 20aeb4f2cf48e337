//! The generic structure of a branch's translational intersection along
//! its rotational family: sampled (densely where the first samples miss
//! the region where the loci meet), else searched by a descent on the
//! branch's equations.

use arrayvec::ArrayVec;
use nalgebra::Rotation3;
use std::f64::consts::PI;

use super::BranchCtx;
use crate::fundamental::{LocusKind, Translational};
use crate::numeric::{golden, Params};
use crate::rotation::RotFamily;
use crate::solution::TransSet;
use crate::solver::numeric::descent;
use crate::translation::{Piece, Pieces, TransFail, MOST_LOOPS};

/// Rotations sampled along a family to find the generic structure of its
/// translational intersection (how many pieces, of which kind). 24 spread
/// samples of a 1–3-parameter family meet every region where the number of
/// pieces is largest, unless that region is a sliver.
const STRUCTURE_SAMPLES: usize = 24;

/// Where none of the [`STRUCTURE_SAMPLES`] admits a translation, the
/// family is sampled this densely (a valid region of about 1/100 of the
/// family is still met), and then searched by a descent on the branch's
/// equations ([`VALID_REGION_STARTS`]) before it is reported as having
/// none.
const DENSE_STRUCTURE_SAMPLES: usize = 96;

/// Starts of the descent that looks for a family's valid region when
/// sampling missed it.
const VALID_REGION_STARTS: usize = 6;

/// How far off a rotation found by descent (radians, along each
/// parameter of the family) the loci must still meet for it to stand for
/// the family. At an isolated rotation a residual growing linearly, or as
/// the square of the offset (a tangency), is then 1e-3 or 1e-6 times its
/// slope: beyond the intersection's tolerance (1e-8 m) for slopes of
/// 1e-2 m or more. A region of the family narrower than this is left to the
/// numeric stage.
const SPREAD_STEP: f64 = 1e-3;

/// Sampling stops once this many rotations had an intersection with
/// discrete pieces (the count of pieces can only be confirmed, not
/// improved, by more of them).
const STRUCTURE_ENOUGH: usize = 8;

/// Whether `pieces` are as many loops of a space curve as it can have
/// ([`MOST_LOOPS`]): no other rotation shows more (sampling stops).
fn all_loops(pieces: &Pieces) -> bool {
    pieces.len() >= MOST_LOOPS && pieces.iter().all(|p| matches!(p, Piece::Curve(_)))
}

impl BranchCtx<'_> {
    /// The generic structure of the translational intersection along
    /// `fam`, sampled: the kind of each piece, the rotational parameters
    /// where the loci were seen to meet, or the failure. No kind and no
    /// failure: no sample met the region where the loci meet
    /// ([`Self::valid_by_descent`] may still find it).
    pub(super) fn structure(
        &self,
        fam: &RotFamily,
        trans: &TransSet,
    ) -> (ArrayVec<LocusKind, 8>, Option<Params>, Option<TransFail>) {
        // Find the generic structure of the translational intersection:
        // the kind of each piece.
        let mut kinds: ArrayVec<LocusKind, 8> = ArrayVec::new();
        // Rotational parameters where the translational loci meet.
        let mut valid: Option<Params> = None;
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
            let (best, failure, at) = sample_structure(fam, trans, &mut bufs);
            if let Some(b) = best {
                kinds.extend(bufs[b].iter().map(Piece::kind));
                valid = Some(at);
            }
            failure
        };
        (kinds, valid, failure)
    }

    /// Where no sample met the region of `fam` where the loci meet: that
    /// region, searched for by a descent on the branch's equations, as the
    /// kind of each piece and the parameters of a rotation in it. What the
    /// descent finds stands for the family only where the loci still meet
    /// a little way off along every parameter ([`SPREAD_STEP`]): else the
    /// rotation is isolated (a condition on the rotation that held there),
    /// and the family is left to the caller.
    pub(super) fn valid_by_descent(
        &self,
        fam: &RotFamily,
        trans: &TransSet,
    ) -> Option<(ArrayVec<LocusKind, 8>, Params)> {
        let (p, pieces) = self.find_valid_rotation(fam, trans)?;
        spreads(fam, trans, &p).then(|| (pieces.iter().map(Piece::kind).collect(), p))
    }

    /// A rotation of the 1-DOF family `fam` where the branch's equations
    /// all hold (to [`descent::POLISHED_RESIDUAL`]), by a descent from
    /// spread rotations of the family, projected back onto it.
    pub(super) fn rotation_by_descent(&self, fam: &RotFamily) -> Option<Rotation3<f64>> {
        self.descend_onto(fam, |_| Some(())).map(|(_, r, ())| r)
    }

    /// A rotation of `fam` where the translational loci meet, found by a
    /// descent on the branch's equations from spread rotations of the
    /// family: its parameters and the pieces there.
    pub(super) fn find_valid_rotation(
        &self,
        fam: &RotFamily,
        trans: &TransSet,
    ) -> Option<(Params, Pieces)> {
        let pieces_at = |r: &Rotation3<f64>| {
            let mut pieces = Pieces::new();
            trans.intersect_at(r, &mut pieces).ok().map(|()| pieces)
        };
        self.descend_onto(fam, pieces_at)
            .map(|(q, _, pieces)| (q, pieces))
    }

    /// Descents on the branch's equations from spread rotations of `fam`
    /// (translation zero: independent of the reference pose, which may only
    /// choose representatives): the first polished rotation, projected onto
    /// the family, that `accept` takes, with its parameters.
    pub(super) fn descend_onto<T>(
        &self,
        fam: &RotFamily,
        accept: impl Fn(&Rotation3<f64>) -> Option<T>,
    ) -> Option<(Params, Rotation3<f64>, T)> {
        let t = nalgebra::Vector3::zeros();
        for p in family_samples(fam, 1..=VALID_REGION_STARTS) {
            let Some(r) = fam.instance(&p) else { continue };
            let (best, x) = descent::branch_polish(self.b, &crate::solution::pose(&r, &t));
            if best >= descent::POLISHED_RESIDUAL {
                continue;
            }
            let (q, r) = fam.project(&x.rotation.to_rotation_matrix(), None)?;
            if let Some(found) = accept(&r) {
                return Some((q, r, found));
            }
        }
        None
    }
}

/// Whether the translational loci meet at rotations of `fam` a
/// [`SPREAD_STEP`] off `p`, on one side or the other, along each of its
/// parameters.
fn spreads(fam: &RotFamily, trans: &TransSet, p: &Params) -> bool {
    let mut pieces = Pieces::new();
    (0..p.len()).all(|i| {
        [SPREAD_STEP, -SPREAD_STEP].iter().any(|step| {
            let mut q = p.clone();
            q[i] += step;
            fam.instance(&q)
                .is_some_and(|r| trans.intersect_at(&r, &mut pieces).is_ok())
        })
    })
}

/// Deterministic, well-spread sample parameters for a rotational family
/// (a golden-ratio sequence in each parameter).
fn family_samples(
    fam: &RotFamily,
    range: std::ops::RangeInclusive<usize>,
) -> impl Iterator<Item = Params> + '_ {
    range.map(move |i| {
        let u = |k: usize| golden(i, k);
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
                // Inside the interval, 5 % away from its ends (where the
                // family folds).
                let intervals = &two.intervals;
                let (lo, hi) = intervals[i % intervals.len()];
                p.push(lo + (hi - lo) * (0.05 + 0.9 * u(0)));
            }
        }
        p
    })
}

/// The generic structure of the translational intersection along `fam`:
/// which of `bufs` holds it, or the failure. The number of discrete pieces
/// can vary with the rotation: the sample with the most is kept. Where the
/// translational loci meet only on a small region of the family (a line
/// that must pass near a sphere), the first samples may all miss it: then
/// the family is sampled densely before anything is concluded.
fn sample_structure(
    fam: &RotFamily,
    trans: &TransSet,
    bufs: &mut [Pieces; 2],
) -> (Option<usize>, Option<TransFail>, Params) {
    let mut best: Option<usize> = None;
    let mut at = Params::new();
    let mut found = 0;
    for (i, p) in family_samples(fam, 1..=DENSE_STRUCTURE_SAMPLES).enumerate() {
        if i == STRUCTURE_SAMPLES && best.is_some() {
            // The usual samples found the structure: no dense search.
            break;
        }
        let Some(r) = fam.instance(&p) else { continue };
        let cur = best.map_or(0, |b| 1 - b);
        match trans.intersect_at(&r, &mut bufs[cur]) {
            Ok(()) => {
                let pieces = &bufs[cur];
                let discrete = pieces.len() > 1 || pieces.iter().any(|x| x.dof() == 0);
                if best.is_none_or(|b| pieces.len() > bufs[b].len()) {
                    best = Some(cur);
                    at = p.clone();
                }
                found += 1;
                if !discrete || found >= STRUCTURE_ENOUGH || all_loops(pieces) {
                    break;
                }
            }
            Err(TransFail::Empty) => continue,
            Err(e) => return (best, best.is_none().then_some(e), at),
        }
    }
    (best, None, at)
}
