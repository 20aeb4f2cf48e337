//! Roots of the translational equations left over along a 1-DOF
//! rotational family (more equations than the loci leave unknowns): where
//! their residuals vanish together, found by sampling and refined, or
//! excluded by the samples' slopes.

use arrayvec::ArrayVec;
use nalgebra::Rotation3;

use crate::fundamental::Translational;
use crate::numeric::golden_section;
use crate::rotation::RotFamily;
use crate::tol::{CONSISTENCY_EPS, ROOT_SAMPLES, UNDERFLOW_GUARD};
use crate::translation::excess_residuals;

/// Step of the central differences in the Gauss–Newton polish of
/// [`excess_roots`] (radians): about the square root of the machine
/// epsilon, for a first derivative.
const EXCESS_DIFF_STEP: f64 = 1e-7;

/// Gauss–Newton iterations of [`excess_roots`] (quadratic convergence from
/// the golden-section bracket; a bound, not a budget).
const EXCESS_NEWTON_ITERATIONS: usize = 30;

/// Gauss–Newton stops below this step (radians): a few ulps of π.
const EXCESS_STEP_DONE: f64 = 1e-16;

/// Samples of [`excess_roots`]' second, finer look at the bracket of
/// each sampled minimum (where two roots closer than the sampling step
/// would otherwise merge into one).
const EXCESS_SUBSAMPLES: usize = 16;

/// How many times the fall that the sampled slopes allow within half a
/// step the smallest sampled norm must exceed for [`excess_roots`] to
/// exclude a root (the slope between samples underestimates the largest
/// one; these functions are trigonometric in the angle, so a factor of 4
/// covers the curvature between 256 samples a turn).
const EXCLUSION_SAFETY: f64 = 4.0;

/// Two rotations whose matrices differ by less than this (Frobenius norm,
/// about the angle between them) are one root.
pub(in crate::solver) const SAME_ROTATION: f64 = 1e-9;

/// Rotations, along a 1-DOF rotational family, where the translational
/// equations left over vanish together: local minima of their norm found by
/// sampling, refined by golden section and then Gauss–Newton. With none,
/// also whether the samples exclude a root: the norm is defined at every
/// sample and its smallest value exceeds [`EXCLUSION_SAFETY`] times what
/// the largest slope seen between samples allows it to fall within half a
/// step (then that smallest value).
pub(in crate::solver) fn excess_roots(
    fam: &RotFamily,
    trans: &[Translational],
) -> (Vec<Rotation3<f64>>, Option<f64>) {
    let Some(ranges) = fam.intervals() else {
        return (vec![], None);
    };
    // (smallest norm, largest slope × step) over the samples; None once a
    // sample has no norm.
    let mut bound: Option<(f64, f64)> = Some((f64::INFINITY, 0.0));
    let e = |th: f64| excess_at(fam, trans, th);
    let norm = |th: f64| excess_norm(fam, trans, th);
    let mut out: Vec<Rotation3<f64>> = Vec::new();
    for &(lo, hi) in ranges {
        let n = ROOT_SAMPLES;
        let step = (hi - lo) / n as f64;
        let vals: Vec<f64> = (0..=n).map(|i| norm(lo + step * i as f64)).collect();
        bound = bound
            .filter(|_| vals.iter().all(|v| v.is_finite()))
            .map(|(m, s)| {
                let low = vals.iter().copied().fold(m, f64::min);
                let slope = vals
                    .windows(2)
                    .map(|w| (w[1] - w[0]).abs())
                    .fold(s, f64::max);
                (low, slope)
            });
        let mut keep = |th: f64| {
            if norm(th) < CONSISTENCY_EPS {
                if let Some(r) = fam.instance(&[th]) {
                    if !out
                        .iter()
                        .any(|o| (o.matrix() - r.matrix()).norm() < SAME_ROTATION)
                    {
                        out.push(r);
                    }
                }
            }
        };
        for i in 0..=n {
            let left = if i == 0 { f64::INFINITY } else { vals[i - 1] };
            let right = if i == n { f64::INFINITY } else { vals[i + 1] };
            if !(vals[i] <= left && vals[i] <= right && vals[i].is_finite()) {
                continue;
            }
            // Two roots can share the bracket of one sampled minimum:
            // sample it again, finer, and refine each minimum there
            // (golden section on the norm, then Gauss–Newton).
            let a = (lo + step * (i as f64 - 1.0)).max(lo);
            let b = (lo + step * (i as f64 + 1.0)).min(hi);
            let fine = (b - a) / EXCESS_SUBSAMPLES as f64;
            let sub: ArrayVec<f64, { EXCESS_SUBSAMPLES + 1 }> = (0..=EXCESS_SUBSAMPLES)
                .map(|j| norm(a + fine * j as f64))
                .collect();
            for j in 0..=EXCESS_SUBSAMPLES {
                let l = if j == 0 { f64::INFINITY } else { sub[j - 1] };
                let r = sub.get(j + 1).copied().unwrap_or(f64::INFINITY);
                if !(sub[j] <= l && sub[j] <= r && sub[j].is_finite()) {
                    continue;
                }
                let (x, y) = golden_section(
                    &|x| -norm(x),
                    (a + fine * (j as f64 - 1.0)).max(a),
                    (a + fine * (j as f64 + 1.0)).min(b),
                );
                keep(gauss_newton(&e, 0.5 * (x + y), fine));
            }
        }
    }
    let excluded = bound
        .filter(|&(low, slope)| out.is_empty() && low > EXCLUSION_SAFETY * 0.5 * slope)
        .map(|(low, _)| low);
    (out, excluded)
}

/// The excess residuals of `trans` at parameter `th` of the 1-DOF family
/// `fam` ([`excess_residuals`]; `None` outside the family or where nothing
/// is left over).
pub(super) fn excess_at(
    fam: &RotFamily,
    trans: &[Translational],
    th: f64,
) -> Option<ArrayVec<f64, 80>> {
    let r = fam.instance(&[th])?;
    excess_residuals(trans.iter().map(|t| t.locus(&r)))
}

/// The norm of [`excess_at`] (infinite where it is `None`).
pub(super) fn excess_norm(fam: &RotFamily, trans: &[Translational], th: f64) -> f64 {
    excess_at(fam, trans, th).map_or(f64::INFINITY, |v| {
        v.iter().map(|x| x * x).sum::<f64>().sqrt()
    })
}

/// Gauss–Newton on the residual vector `e(θ)` from `th`, each step at most
/// `max_step` (radians), on central differences.
pub(super) fn gauss_newton(
    e: &impl Fn(f64) -> Option<ArrayVec<f64, 80>>,
    mut th: f64,
    max_step: f64,
) -> f64 {
    let h = EXCESS_DIFF_STEP;
    for _ in 0..EXCESS_NEWTON_ITERATIONS {
        let (Some(e0), Some(ep), Some(em)) = (e(th), e(th + h), e(th - h)) else {
            break;
        };
        let (mut jj, mut je) = (0.0, 0.0);
        for k in 0..e0.len().min(ep.len()).min(em.len()) {
            let j = (ep[k] - em[k]) / (2.0 * h);
            jj += j * j;
            je += j * e0[k];
        }
        if jj < UNDERFLOW_GUARD {
            break;
        }
        let d = je / jj;
        th -= d.clamp(-max_step, max_step);
        if d.abs() < EXCESS_STEP_DONE {
            break;
        }
    }
    th
}
