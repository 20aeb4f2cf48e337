//! The certified search ([`search`]) driven over a branch's rotational
//! family: which parameters it searches, the polish of a root near each
//! cell it leaves, and the roots that are on this family.

use arrayvec::ArrayVec;
use nalgebra::{Rotation3, Vector3};

use super::certified::{self, search, translation_guess, Family};
use super::descent;
use super::excess::{excess_at, excess_norm, gauss_newton, SAME_ROTATION};
use crate::combine::Branch;
use crate::fundamental::{Rotational, Translational};
use crate::rotation::RotFamily;
use crate::tol::CONSISTENCY_EPS;
use crate::translation::excess_residuals;

/// Largest Gauss–Newton step (radians) of a certified search's polish.
const POLISH_STEP: f64 = 0.05;

/// The rotations of `fam` where the loci of `trans` meet, by the
/// certified search ([`search`]; an axis family over its
/// angle, a cone over its two, a two-angle family over the cone of its
/// first constraint with the second as a condition) and a polish of a
/// root near every cell it leaves (Gauss–Newton on the excess
/// residuals, else a descent on the branch's equations). `None`
/// (nothing proven) for another family, when the budget runs out, when
/// a cell has no polished root within [`certified::NEIGHBOURHOOD`] (a
/// near miss, or a root the polish cannot reach), or when roots are not
/// `expected` and a cell is left.
pub(in crate::solver) fn certified_roots(
    b: &Branch,
    fam: &RotFamily,
    trans: &[Translational],
    expected: bool,
) -> Option<Vec<Rotation3<f64>>> {
    // A two-angle family is searched over the cone of its first
    // constraint, with its second as a condition on the cells.
    let (cone, also): (Option<RotFamily>, ArrayVec<Rotational, 1>) = match fam {
        // Where the loci leave one condition on the rotation, a cone holds
        // a curve of roots, not isolated ones: the search over its two
        // parameters cannot end (the numeric stage describes the curve).
        RotFamily::Cone { .. } if expected && conditions(fam, trans) < 2 => return None,
        RotFamily::Cone { .. } | RotFamily::Axis { .. } => (None, ArrayVec::new()),
        RotFamily::TwoAngle(two) => (
            Some(RotFamily::Cone {
                u: two.first.um,
                v: two.first.uf,
                ralpha: two.ralpha,
            }),
            [two.second].into_iter().collect(),
        ),
        RotFamily::Free | RotFamily::Fixed(_) => return None,
    };
    let searched = cone.as_ref().unwrap_or(fam);
    let dims = searched.dof();
    let rot = |p: &[f64; 2]| {
        searched
            .instance(&p[..dims])
            .unwrap_or_else(Rotation3::identity)
    };
    // Turning by at most h₀ about one axis and h₁ about another (unused
    // half-widths are 0) moves the rotation by at most h₀ + h₁.
    // ∂R/∂θ = [axis]×R; over a cone, ∂R/∂φ = [v]×R and ∂R/∂ψ = [R u]×R.
    let omega = |r: &Rotation3<f64>| match searched {
        RotFamily::Axis { axis, .. } => [axis.into_inner(), Vector3::zeros()],
        RotFamily::Cone { u, v, .. } => [v.into_inner(), r * u.into_inner()],
        _ => [Vector3::zeros(); 2],
    };
    let params = |r: &Rotation3<f64>| {
        let (q, _) = searched.project(r, None)?;
        Some([q[0], q.get(1).copied().unwrap_or(0.0)])
    };
    // The cone holds the sibling two-angle family too: a cell wholly on
    // its side holds none of this family's rotations.
    let off = |r: &Rotation3<f64>, w: f64| match fam {
        RotFamily::TwoAngle(two) => two.off_within(r, w),
        _ => false,
    };
    let family = Family {
        dims,
        rot: &rot,
        radius: &|h| h[0] + h[1],
        also: &also,
        off: &off,
        omega: &omega,
        params: &params,
        length: b.length,
    };
    let mut polish = |rc: &Rotation3<f64>, thorough| polish_root(b, fam, trans, rc, thorough);
    let found = search(&family, trans, &mut polish)?;
    if !expected && !found.roots.is_empty() {
        return None;
    }
    // The roots on this family (not on its sibling, the other two-angle
    // branch, which the cone also holds).
    let mut ours: Vec<Rotation3<f64>> = Vec::new();
    for r in found.roots {
        if on_family(fam, &r)
            && !ours
                .iter()
                .any(|o| (o.matrix() - r.matrix()).norm() < SAME_ROTATION)
        {
            ours.push(r);
        }
    }
    Some(ours)
}

/// How many conditions the loci of `trans` leave on a generic rotation of
/// `fam` (the equations left over once the others fix what they can of
/// the translation, [`excess_residuals`]); 0 where that is not known.
fn conditions(fam: &RotFamily, trans: &[Translational]) -> usize {
    // Parameters away from the family's special rotations.
    const GENERIC: [f64; 2] = [0.6180339887, 2.2360679775];
    fam.instance(&GENERIC[..fam.dof()])
        .and_then(|r| excess_residuals(trans.iter().map(|t| t.locus(&r))))
        .map_or(0, |e| e.len())
}

/// A rotation near `rc` where the branch's equations hold: Gauss–Newton
/// on the excess residuals along an axis family, else (or when
/// `thorough`) a descent on the equations from `rc` and the
/// translation its linear loci suggest.
fn polish_root(
    b: &Branch,
    fam: &RotFamily,
    trans: &[Translational],
    rc: &Rotation3<f64>,
    thorough: bool,
) -> Option<Rotation3<f64>> {
    if let RotFamily::Axis { .. } = fam {
        let (q, _) = fam.project(rc, None)?;
        let th = gauss_newton(&|th| excess_at(fam, trans, th), q[0], POLISH_STEP);
        if excess_norm(fam, trans, th) < CONSISTENCY_EPS {
            return fam.instance(&[th]);
        }
        if !thorough {
            return None;
        }
    }
    let start = crate::solution::pose(rc, &translation_guess(rc, trans));
    let (best, x) = descent::branch_polish(b, &start);
    (best < descent::POLISHED_RESIDUAL).then(|| x.rotation.to_rotation_matrix())
}

/// Whether rotation `r`, where a family's rotational constraints hold, is
/// on `fam` rather than on its sibling (the two-angle family of the other
/// sign): the nearer of the two (both at a fold, where they meet).
/// Projection near a fold is accurate only to about 1e-8, so the test
/// compares rather than thresholds.
fn on_family(fam: &RotFamily, r: &Rotation3<f64>) -> bool {
    let RotFamily::TwoAngle(two) = fam else {
        return true;
    };
    let off = |f: &RotFamily| {
        f.project(r, None)
            .map_or(f64::INFINITY, |(_, on)| certified::angle(&on, r))
    };
    let mut other = (**two).clone();
    other.sign = -other.sign;
    off(fam) <= off(&RotFamily::TwoAngle(std::sync::Arc::new(other)))
}
