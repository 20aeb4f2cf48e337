//! The damped Gauss–Newton (Levenberg–Marquardt) descent on a branch's
//! equations and its multi-start search (DESIGN.md 3.9, 3.10): the
//! rewriting rules and the synthesis take their decisions with tolerances,
//! and near a degenerate configuration (directions within 1e-6 rad of
//! parallel, angles near 0, π/2, π) a decision can go the wrong way. The
//! numeric stage ([`super`]) searches such branches with
//! [`branch_roots`] before anything is claimed; a rotational conflict is
//! also measured by [`best_rotation_residual`]. If a search comes within
//! [`NEARLY_SATISFIED`] of satisfying every equation, an incompatibility is
//! not proven and the answer says so (`not_decoupled`).
//!
//! These searches run only on the paths the symbolic stage hands over; a
//! solve it decides never pays for them.

use nalgebra::{
    Const, DimMin, Isometry3, Matrix3, Rotation3, SMatrix, SVector, Translation3, UnitQuaternion,
    Vector3, Vector6,
};

use arrayvec::ArrayVec;

use crate::combine::Branch;
use crate::fundamental::{Locus, Rotational, Tagged};
use crate::geometry::angle_between;
use crate::manifold::{equations, moved, MAX_EQUATIONS};
use crate::numeric::golden;

/// A pose this close (largest residual, metres or radians) to satisfying
/// every constraint makes an incompatibility unproven: well above what
/// rounding near a degenerate configuration leaves (1e-8), far below any
/// incompatibility a user builds on purpose.
pub const NEARLY_SATISFIED: f64 = 1e-6;

/// A branch whose quick descent stays above this (metres or radians) is
/// not near a solution: the incompatibility stands without a longer search.
const GROSS: f64 = 1e-3;

/// Iterations of the quick descent that decides whether a longer one is
/// worth it.
const QUICK_ITERATIONS: usize = 10;

/// Translations at the branch's first fixed loci that a polish also starts
/// from (besides the given start).
const POLISH_ANCHORS: usize = 3;

/// Iterations of the polish of a branch that is near a solution.
const POLISH_ITERATIONS: usize = 200;

/// Central-difference step of the Jacobian (metres, radians).
const DIFF_STEP: f64 = 1e-7;

/// A branch polished to this residual (metres or radians) is solved again
/// at the polished rotation, and a descent that reaches it found a root:
/// above what CAD rounding leaves (fixed elements off by 1e-11 m do not
/// meet exactly, and no pose does better than their misfit), a fifth of
/// the verification's tolerance.
pub const POLISHED_RESIDUAL: f64 = 1e-10;

/// The pose a descent on branch `b`'s equations reaches from `start` (also
/// from translations at the branch's fixed elements), and its largest
/// residual.
pub(in crate::solver) fn branch_polish(
    b: &Branch,
    start: &Isometry3<f64>,
) -> (f64, Isometry3<f64>) {
    let eval = |x: &Isometry3<f64>, out: &mut [f64; MAX_EQUATIONS]| {
        let r = x.rotation.to_rotation_matrix();
        equations(b, &r, &x.translation.vector, out)
    };
    // Starts: the reference translation, and one at each fixed locus.
    let r0 = start.rotation.to_rotation_matrix();
    let starts = std::iter::once(*start).chain(b.trans.iter().take(POLISH_ANCHORS).map(|c| {
        let t = match c.c.locus(&r0) {
            Locus::Plane { n, c } => n * c,
            Locus::Line { p, .. } | Locus::Point { p } => p,
            Locus::Sphere { c, .. } => c,
            Locus::Cylinder { a, .. } => a,
        };
        Isometry3::from_parts(Translation3::from(t), start.rotation)
    }));
    let mut best = (f64::INFINITY, *start);
    for x in starts {
        let quick = descend_with(&eval, x, QUICK_ITERATIONS, b.unit(), None);
        if quick.0 > GROSS {
            if quick.0 < best.0 {
                best = quick;
            }
            continue;
        }
        let polished = descend_with(&eval, quick.1, POLISH_ITERATIONS, b.unit(), None);
        if polished.0 < best.0 {
            best = polished;
        }
        if best.0 < POLISHED_RESIDUAL {
            break;
        }
    }
    best
}

/// Iterations of the polish of a returned pose that rounding did not leave
/// clean (Gauss–Newton converges quadratically from a verified pose: a few
/// suffice).
const POSE_POLISH_ITERATIONS: usize = 12;

/// Below this residual (metres or radians; the equations' root-sum-square,
/// a tenth of [`POLISHED_RESIDUAL`]) a pose's polish stops at a step that
/// stalls ([`STALLED_RATIO`]): one trilateration pose went from 4.1e-11 to
/// 2.0e-12 in one step, then shaved 2.0e-12 to 1.676e-12 over five steps
/// and eight damping tries, 127 evaluations of its equations where 26 did.
const POSE_STALLED: f64 = 1e-11;

/// Pose `x` polished on branch `b`'s equations (a short damped
/// Gauss–Newton): where the configuration is ill-conditioned (near a
/// degenerate one), a verified pose can still be far from the exact one,
/// and this brings it to rounding.
pub(in crate::solver) fn polish_pose(b: &Branch, x: &Isometry3<f64>) -> Isometry3<f64> {
    let eval = |x: &Isometry3<f64>, out: &mut [f64; MAX_EQUATIONS]| {
        let r = x.rotation.to_rotation_matrix();
        equations(b, &r, &x.translation.vector, out)
    };
    descend_with(
        &eval,
        *x,
        POSE_POLISH_ITERATIONS,
        b.unit(),
        Some(POSE_STALLED),
    )
    .1
}

/// Most distinct poses [`branch_roots`] keeps.
pub(in crate::solver) const MAX_ROOTS: usize = 16;

/// Two polished poses closer than this (metres, radians) are one root.
const SAME_ROOT: f64 = 1e-7;

/// What a multi-start descent on a branch's equations found.
#[derive(Debug, Default)]
pub(in crate::solver) struct Roots {
    /// The smallest largest residual reached (metres or radians).
    pub(in crate::solver) best: f64,
    /// The distinct poses polished below [`POLISHED_RESIDUAL`].
    pub(in crate::solver) poses: ArrayVec<Isometry3<f64>, MAX_ROOTS>,
    /// Poses that came within [`NEARLY_SATISFIED`] without reaching
    /// [`POLISHED_RESIDUAL`], with their residuals.
    pub(in crate::solver) nearly: ArrayVec<(f64, Isometry3<f64>), MAX_ROOTS>,
}

/// Rotation `k` of the spread the searches start from: about an axis and
/// by an angle (up to π) from the golden-ratio sequence (the identity for
/// `k = 0`).
fn spread_rotation(k: usize) -> Rotation3<f64> {
    let u = |j| golden(k, j);
    let axis = Vector3::new(u(0) - 0.5, u(1) - 0.5, u(2) - 0.5);
    Rotation3::new(axis.normalize() * (std::f64::consts::PI * u(3)))
}

/// [`branch_polish`] from `first` (if given), the identity and spread
/// rotations, `starts` in all: the distinct polished poses (all of those
/// found when `all`, else the search stops at the first).
pub(in crate::solver) fn branch_roots(
    b: &Branch,
    first: Option<&Isometry3<f64>>,
    starts: usize,
    all: bool,
) -> Roots {
    let mut found = Roots {
        best: f64::INFINITY,
        ..Roots::default()
    };
    let spread = (0..starts).map(|k| {
        if k == 0 {
            return Isometry3::identity();
        }
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_rotation_matrix(&spread_rotation(k)),
        )
    });
    for start in first.copied().into_iter().chain(spread) {
        let (res, x) = branch_polish(b, &start);
        found.best = found.best.min(res);
        if (POLISHED_RESIDUAL..NEARLY_SATISFIED).contains(&res) && !found.nearly.is_full() {
            found.nearly.push((res, x));
        }
        if res < POLISHED_RESIDUAL {
            let known = found.poses.iter().any(|y| {
                (y.translation.vector - x.translation.vector).norm() < SAME_ROOT
                    && y.rotation.angle_to(&x.rotation) < SAME_ROOT
            });
            if !known && !found.poses.is_full() {
                found.poses.push(x);
            }
            if !all {
                break;
            }
        }
    }
    found
}

/// Levenberg–Marquardt on the equations `eval` over a state moved by
/// `apply(x, d)` along `dim` parameters, from `x`: the largest absolute
/// residual reached, and where. Levenberg damping scaled by the trace of
/// JᵀJ, robust where the equations leave directions free (rank-deficient
/// JᵀJ). Stops after `iterations`, when no damped step improves, or at
/// rounding ([`LM_FLOOR`], or, given `stall`, a step that lowers the
/// squared residual by less than [`STALLED_RATIO`] once its root is below
/// `stall`). Fixed-size normal equations, no allocation.
fn levenberg_marquardt<X: Copy, const D: usize>(
    eval: &impl Fn(&X, &mut [f64; MAX_EQUATIONS]) -> usize,
    apply: &impl Fn(&X, &SVector<f64, D>) -> X,
    mut x: X,
    iterations: usize,
    stall: Option<f64>,
) -> (f64, X)
where
    Const<D>: DimMin<Const<D>, Output = Const<D>>,
{
    let stall = stall.map_or(0.0, |s| s * s);
    let mut r = [0.0; MAX_EQUATIONS];
    let mut rp = [0.0; MAX_EQUATIONS];
    let mut rm = [0.0; MAX_EQUATIONS];
    let n = eval(&x, &mut r);
    let cost = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>();
    let mut c0 = cost(&r[..n]);
    let mut lambda = LM_START;
    let mut stalled = false;
    // The Jacobian's rows.
    let mut j = [SVector::<f64, D>::zeros(); MAX_EQUATIONS];
    for _ in 0..iterations {
        jacobian_into(eval, apply, &x, &mut j[..n], (&mut rp, &mut rm));
        let (mut jtj, mut jtr) = (SMatrix::<f64, D, D>::zeros(), SVector::<f64, D>::zeros());
        for (row, ri) in j[..n].iter().zip(&r[..n]) {
            jtj += row * row.transpose();
            jtr += row * *ri;
        }
        let improved = damped(&mut lambda, jtj.trace() / D as f64, |mu| {
            let damped = jtj + SMatrix::<f64, D, D>::identity() * mu;
            let step = damped.lu().solve(&(-jtr))?;
            let y = apply(&x, &step);
            eval(&y, &mut rp);
            let c1 = cost(&rp[..n]);
            let better = c1 < c0;
            if better {
                stalled = c0 < stall && c1 > STALLED_RATIO * c0;
                x = y;
                r[..n].copy_from_slice(&rp[..n]);
                c0 = c1;
            }
            Some(better)
        });
        if !improved || stalled || c0 < LM_FLOOR {
            break;
        }
    }
    (r[..n].iter().map(|v| v.abs()).fold(0.0, f64::max), x)
}

/// The damping of a Levenberg–Marquardt step: `step(μ)` with
/// `μ = λ·max(scale, floor)` (`scale` the mean diagonal of JᵀJ), λ ten
/// times larger after each step that does not improve, up to
/// [`DAMPING_TRIES`], and smaller after one that does; whether one did.
/// `step` takes the step when it improves, and is `None` where the damped
/// system cannot be solved.
fn damped(lambda: &mut f64, scale: f64, mut step: impl FnMut(f64) -> Option<bool>) -> bool {
    for _ in 0..DAMPING_TRIES {
        match step(*lambda * scale.max(LM_FLOOR)) {
            None => return false,
            Some(true) => {
                *lambda = (*lambda * LM_SHRINK).max(LM_MIN);
                return true;
            }
            Some(false) => *lambda *= LM_GROW,
        }
    }
    false
}

/// The Jacobian of the equations `eval` at `x` along the `D` parameters of
/// `apply`, by central differences, into the rows `j` (one for each
/// equation; `scratch`: two residual buffers).
fn jacobian_into<X, const D: usize>(
    eval: &impl Fn(&X, &mut [f64; MAX_EQUATIONS]) -> usize,
    apply: &impl Fn(&X, &SVector<f64, D>) -> X,
    x: &X,
    j: &mut [SVector<f64, D>],
    scratch: (&mut [f64; MAX_EQUATIONS], &mut [f64; MAX_EQUATIONS]),
) {
    let (rp, rm) = scratch;
    let mut d = SVector::<f64, D>::zeros();
    for a in 0..D {
        d[a] = DIFF_STEP;
        eval(&apply(x, &d), rp);
        d[a] = -DIFF_STEP;
        eval(&apply(x, &d), rm);
        d[a] = 0.0;
        for (i, row) in j.iter_mut().enumerate() {
            row[a] = (rp[i] - rm[i]) / (2.0 * DIFF_STEP);
        }
    }
}

/// Levenberg–Marquardt's damping: its start (relative to the mean
/// diagonal of JᵀJ), its factor after a step that lowers the cost and
/// after one that does not, and its least value.
const LM_START: f64 = 1e-3;
/// See [`LM_START`].
const LM_SHRINK: f64 = 0.3;
/// See [`LM_START`].
const LM_GROW: f64 = 10.0;
/// See [`LM_START`].
const LM_MIN: f64 = 1e-12;

/// A step of a descent given a `stall` bound that lowers the squared
/// residual by less than this, once its root is below the bound, is the
/// descent shaving rounding: it stops ([`polish_pose`]). Gauss–Newton cuts
/// it by far more near a regular root, and by 16 a step near a double one.
const STALLED_RATIO: f64 = 0.25;

/// A squared residual this small is zero to the descent (it stops), and
/// the floor of the diagonal the damping scales.
const LM_FLOOR: f64 = 1e-30;

/// The multi-start search of a rotation stops once a start comes within
/// this fraction of [`NEARLY_SATISFIED`].
const STARTS_ENOUGH: f64 = 1e-3;

/// Tenfold increases of the damping tried before a descent stops.
const DAMPING_TRIES: usize = 8;

/// [`levenberg_marquardt`] over poses (a twist: translation in units of
/// `unit` metres, the equations' own, then rotation vector).
fn descend_with(
    eval: &impl Fn(&Isometry3<f64>, &mut [f64; MAX_EQUATIONS]) -> usize,
    x: Isometry3<f64>,
    iterations: usize,
    unit: f64,
    stall: Option<f64>,
) -> (f64, Isometry3<f64>) {
    let apply = |x: &Isometry3<f64>, d: &Vector6<f64>| {
        let mut d = *d;
        for k in 0..3 {
            d[k] *= unit;
        }
        moved(x, &d)
    };
    levenberg_marquardt(eval, &apply, x, iterations, stall)
}

/// Starts of the search over rotations (3 parameters: cheap).
const ROTATION_STARTS: usize = 16;

/// A rotation search still this far (radians) after the quick descent is
/// not continued: far from a solution, a rotation descends slowly at
/// first, so this is looser than [`GROSS`].
const ROTATION_GROSS: f64 = 0.1;

/// The smallest largest angular residual (radians) of the rotational
/// constraints `rot` that a search over rotations finds, from spread
/// starts: an incompatibility of rotational constraints is proven only when
/// it is at least [`NEARLY_SATISFIED`].
pub(in crate::solver) fn best_rotation_residual(rot: &[Tagged<Rotational>]) -> f64 {
    let eval = |r: &Rotation3<f64>, out: &mut [f64; MAX_EQUATIONS]| {
        for (k, c) in rot.iter().take(MAX_EQUATIONS).enumerate() {
            out[k] = angle_between(&(r * c.c.um.into_inner()), &c.c.uf) - c.c.alpha;
        }
        rot.len().min(MAX_EQUATIONS)
    };
    let mut best = f64::INFINITY;
    for k in 0..ROTATION_STARTS {
        let quick = descend_rotation(&eval, spread_rotation(k), QUICK_ITERATIONS);
        let got = if quick.0 > ROTATION_GROSS {
            quick.0
        } else {
            descend_rotation(&eval, quick.1, POLISH_ITERATIONS).0
        };
        best = best.min(got);
        if best < NEARLY_SATISFIED * STARTS_ENOUGH {
            break;
        }
    }
    best
}

/// Whether a rotation holds every constraint of `rot` within `goal`
/// radians: [`descend_angles`] from [`WITNESS_STARTS`] spread rotations,
/// stopping at the first that does.
pub(in crate::solver) fn rotation_within(rot: &[Tagged<Rotational>], goal: f64) -> bool {
    (0..WITNESS_STARTS)
        .any(|k| descend_angles(rot, spread_rotation(k), WITNESS_ITERATIONS).0 < goal)
}

/// Starts of [`rotation_within`].
const WITNESS_STARTS: usize = 4;

/// Steps of each start of [`rotation_within`]: a witness is a root of the
/// angles, which the descent reaches in a few from its basin (one, from
/// near it, for a parallelism).
const WITNESS_ITERATIONS: usize = 20;

/// Levenberg–Marquardt over rotations on the angles of `rot` (residuals
/// `∠(R u, v) − α`) with their exact gradients: a small turn `δ` applied
/// on the left moves `∠(R u, v)` by `−δ·n/|n|`, `n = R u × v` (a unit row,
/// so from near a parallelism's root one step turns `R u` onto `v`; a row
/// is left out where `n` vanishes). Fixed-size normal equations, no
/// allocation: the largest absolute residual reached, and where.
fn descend_angles(
    rot: &[Tagged<Rotational>],
    mut r: Rotation3<f64>,
    iterations: usize,
) -> (f64, Rotation3<f64>) {
    let residual = |r: &Rotation3<f64>, c: &Rotational| {
        let a = r * c.um.into_inner();
        (a, angle_between(&a, &c.uf) - c.alpha)
    };
    let cost = |r: &Rotation3<f64>| rot.iter().map(|c| residual(r, &c.c).1.powi(2)).sum::<f64>();
    let mut c0 = cost(&r);
    let mut lambda = LM_START;
    for _ in 0..iterations {
        let (mut jtj, mut jtr) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
        for c in rot {
            let (a, e) = residual(&r, &c.c);
            let n = a.cross(&c.c.uf);
            let s = n.norm();
            if s < crate::tol::UNDERFLOW_GUARD {
                continue;
            }
            let g = -n / s;
            jtj += g * g.transpose();
            jtr += g * e;
        }
        let improved = damped(&mut lambda, jtj.trace() / 3.0, |mu| {
            let inv = (jtj + Matrix3::identity() * mu).try_inverse()?;
            let y = Rotation3::new(-(inv * jtr)) * r;
            let c1 = cost(&y);
            let better = c1 < c0;
            if better {
                (r, c0) = (y, c1);
            }
            Some(better)
        });
        if !improved || c0 < LM_FLOOR {
            break;
        }
    }
    let worst = rot
        .iter()
        .map(|c| residual(&r, &c.c).1.abs())
        .fold(0.0, f64::max);
    (worst, r)
}

/// [`levenberg_marquardt`] over rotations (a rotation vector, applied on
/// the left).
fn descend_rotation(
    eval: &impl Fn(&Rotation3<f64>, &mut [f64; MAX_EQUATIONS]) -> usize,
    r: Rotation3<f64>,
    iterations: usize,
) -> (f64, Rotation3<f64>) {
    let apply = |r: &Rotation3<f64>, d: &Vector3<f64>| Rotation3::new(*d) * r;
    levenberg_marquardt(eval, &apply, r, iterations, None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::{Constraint, Relation};
    use crate::fundamental::Sources;
    use crate::geometry::{Element, Line, Plane};
    use crate::solver::Problem;
    use nalgebra::{Point3, Unit};

    #[test]
    fn the_search_finds_a_pose_of_a_satisfiable_branch_from_far() {
        let x = Isometry3::from_parts(
            Translation3::new(80.0, -50.0, 6.0),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -1.2, 0.5)),
        );
        let ml = Line::new(Point3::new(1.0, 2.0, 0.0), Vector3::new(0.0, 0.3, 1.0)).unwrap();
        let mp = Point3::new(0.5, -1.0, 2.0);
        let fl = ml.transformed(&x);
        let fp = Plane::new(x * mp, Vector3::new(1.0, 1.0, 0.0)).unwrap();
        let problem = Problem {
            mobile: vec![Element::Line(ml), Element::Point(mp)],
            fixed: vec![Element::Line(fl), Element::Plane(fp)],
            constraints: vec![
                Constraint::new(Relation::Coincident, 0, 0, 0.0),
                Constraint::new(Relation::Coincident, 1, 1, 0.0),
            ],
        };
        let mut alts = crate::solver::enumerate::Decomposition::new();
        crate::solver::enumerate::decompose_into(&problem, &mut alts);
        let found = (0..2).any(|k| {
            let mut b = Branch::default();
            crate::solver::enumerate::fill_branch(&alts, k, &mut b);
            branch_roots(&b, None, 4, false).best < 1e-9
        });
        assert!(found);
    }

    #[test]
    fn nearly_identical_parallelisms_and_a_right_angle_are_satisfiable() {
        let u = |x: f64, y: f64, z: f64| Unit::new_normalize(Vector3::new(x, y, z));
        let t = |um, uf, alpha| Tagged {
            c: Rotational { um, uf, alpha },
            src: Sources::one(0),
        };
        let rot = [
            t(
                u(
                    -0.07018184520819609,
                    -0.6770258165858237,
                    0.7326053182167539,
                ),
                u(
                    0.9721955290387153,
                    -0.22724900944279125,
                    -0.05651319336582012,
                ),
                std::f64::consts::FRAC_PI_2,
            ),
            t(
                u(0.3256845313804721, -0.04424259467305927, 0.9444427874869274),
                u(
                    -0.5656546376789668,
                    0.6635745068612284,
                    -0.48959545005663035,
                ),
                0.0,
            ),
            t(
                u(
                    0.32568453031435224,
                    -0.044242594528110774,
                    0.9444427878613617,
                ),
                u(
                    -0.5656546375991311,
                    0.6635745075792104,
                    -0.48959544917574965,
                ),
                0.0,
            ),
        ];
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            0.14376648868959058,
            -0.5468873289590384,
            0.5523110156586478,
            0.6125340710001584,
        ));
        // The oracle's X*, which satisfies all three: the set is satisfiable.
        let r = q.to_rotation_matrix();
        for c in &rot {
            let res = angle_between(&(r * c.c.um.into_inner()), &c.c.uf) - c.c.alpha;
            assert!(res.abs() < 1e-12, "{res:e}");
        }
        let best = best_rotation_residual(&rot);
        assert!(best < 1e-6, "{best:e}");
        assert!(rotations_only(&rot) < 1e-6);
    }

    /// The best residual the multi-start descent reaches on a branch of
    /// rotational constraints only.
    fn rotations_only(rot: &[Tagged<Rotational>]) -> f64 {
        let mut b = Branch::default();
        b.rot.extend(rot.iter().cloned());
        branch_roots(&b, None, 12, false).best
    }

    #[test]
    fn one_parallelism_converges() {
        let u = |x: f64, y: f64, z: f64| Unit::new_normalize(Vector3::new(x, y, z));
        // A parallelism (α = 0) and an angle of 1 rad between the same pair.
        for alpha in [0.0, 1.0] {
            let rot = [Tagged {
                c: Rotational {
                    um: u(0.3, -0.1, 0.9),
                    uf: u(-0.5, 0.6, -0.4),
                    alpha,
                },
                src: Sources::one(0),
            }];
            let best = best_rotation_residual(&rot);
            assert!(best < 1e-9, "α = {alpha}: {best:e}");
            assert!(rotations_only(&rot) < 1e-9, "α = {alpha}");
        }
    }

    /// A witness of [`rotation_within`] gives the answer the bounds alone
    /// give: nine to eleven angles held by one rotation (exact or off by
    /// 1e-9 rad) are never proven to miss, found so by the witness; the
    /// same with one angle off by 0.05 rad find no witness, and the tori
    /// prove them where they did without it.
    #[test]
    fn a_witness_rotation_leaves_the_proof_of_a_miss_as_it_was() {
        use crate::rotation::bound::tests::{tagged, units};
        use crate::rotation::bound::{proves_miss, proves_miss_unless};
        let mut unit = units(23);
        let mut proven = 0;
        for case in 0..40 {
            let r = Rotation3::from_scaled_axis(unit() * 2.5);
            let mut rot: Vec<_> = (0..9 + case % 3)
                .map(|_| {
                    let (u, v) = (unit(), unit());
                    tagged(u, v, angle_between(&(r * u), &v) + 1e-9 * (case % 2) as f64)
                })
                .collect();
            let goal = NEARLY_SATISFIED;
            assert!(rotation_within(&rot, goal), "case {case}");
            assert!(!proves_miss_unless(&rot, goal, || rotation_within(
                &rot, goal
            )));
            let off = rot[0].c.alpha + if rot[0].c.alpha < 1.0 { 0.05 } else { -0.05 };
            rot[0] = tagged(rot[0].c.um.into_inner(), rot[0].c.uf.into_inner(), off);
            assert!(
                !rotation_within(&rot, goal),
                "case {case}: a witness of a miss"
            );
            let with = proves_miss_unless(&rot, goal, || rotation_within(&rot, goal));
            assert_eq!(with, proves_miss(&rot, goal), "case {case}");
            proven += usize::from(with);
        }
        assert!(proven >= 36, "{proven} of 40 misses proven");
    }

    /// The proven bound of two or three rotational constraints never
    /// exceeds the residual the rotation search reaches on them (an upper
    /// bound of the best one): at 0, 1e-9 rad, 0.3 rad and π of
    /// incompatibility, and for three parallelisms with one fixed vector
    /// reversed (a mirrored frame, which only the determinant sees).
    #[test]
    fn the_miss_bound_is_below_what_the_rotation_search_reaches() {
        use crate::rotation::bound::tests::{tagged, units};
        use crate::rotation::bound::{miss_bound, proves_miss};
        let mut unit = units(7);
        let (mut proved, mut proved_three, mut proved_circle, mut proved_torus) = (0, 0, 0, 0);
        let mut proved_close = 0;
        for case in 0..4000 {
            let r = Rotation3::from_scaled_axis(unit() * 2.0);
            let (ui, uj, vi, vj) = (unit(), unit(), unit(), unit());
            let miss = [0.0, 1e-9, 0.3, std::f64::consts::PI][case % 4];
            let ai = (angle_between(&(r * ui), &vi) + miss).min(std::f64::consts::PI);
            let aj = (angle_between(&(r * uj), &vj) - miss).max(0.0);
            let rot = [tagged(ui, vi, ai), tagged(uj, vj, aj)];
            let (bound, reached) = (miss_bound(&rot), best_rotation_residual(&rot));
            assert!(bound <= reached + 1e-12, "case {case}: {bound} > {reached}");
            proved += usize::from(bound > 0.0);
            // Three parallelisms at R, the third's fixed vector turned by
            // `miss` (reversed at π), and its angle set to `ai` (at most
            // 0.2 rad).
            let uk = unit();
            let vk =
                Rotation3::from_axis_angle(&Unit::new_normalize(uk.cross(&vi)), miss) * (r * uk);
            let three = [
                tagged(ui, r * ui, 0.0),
                tagged(uj, r * uj, 0.0),
                tagged(uk, vk, ai.min(0.2)),
            ];
            let (bound, reached) = (miss_bound(&three), best_rotation_residual(&three));
            assert!(
                bound <= reached + 1e-12,
                "case {case}, three: {bound} > {reached}"
            );
            proved_three += usize::from(bound > 0.0);
            // A pivot nearly held (up to 0.05 rad) and two cones, each met
            // at its own turn about the pivot's fixed vector.
            let (up, vp, ua, va, ub, vb) = (unit(), unit(), unit(), unit(), unit(), unit());
            let rp = Rotation3::rotation_between(&up, &vp).unwrap();
            let turn = |t: f64| Rotation3::from_axis_angle(&Unit::new_normalize(vp), t) * rp;
            let (ta, tb) = (miss * 0.5, -miss * 0.7);
            let circle = [
                tagged(up, vp, 0.05 * (case % 3) as f64 / 2.0),
                tagged(ua, va, angle_between(&(turn(ta) * ua), &va)),
                tagged(ub, vb, angle_between(&(turn(tb) * ub), &vb)),
            ];
            let (bound, reached) = (miss_bound(&circle), best_rotation_residual(&circle));
            assert!(
                bound <= reached + 1e-12,
                "case {case}, circle: {bound} > {reached}"
            );
            proved_circle += usize::from(bound > 0.0);
            // Three cones, each met by its own rotation (turned from R by
            // `miss`): whenever a miss of 0.01 is proven, no rotation does
            // better.
            let turn = |k: f64| Rotation3::from_scaled_axis(vp * miss * k) * r;
            let cones = [
                tagged(ua, va, angle_between(&(r * ua), &va)),
                tagged(ub, vb, angle_between(&(turn(0.6) * ub), &vb)),
                tagged(up, vp, angle_between(&(turn(-0.9) * up), &vp).max(0.2)),
            ];
            if proves_miss(&cones, 0.01) {
                let reached = best_rotation_residual(&cones);
                assert!(reached >= 0.01 - 1e-12, "case {case}, cones: {reached}");
                proved_torus += 1;
            }
            // The same turned by 0.002 of `miss`, and a miss of 2e-5 to
            // prove (the first-order bound of the torus takes part).
            let near = |k: f64| Rotation3::from_scaled_axis(vp * miss * 0.002 * k) * r;
            let close = [
                tagged(ua, va, angle_between(&(r * ua), &va)),
                tagged(ub, vb, angle_between(&(near(0.6) * ub), &vb)),
                tagged(up, vp, angle_between(&(near(-0.9) * up), &vp).max(0.2)),
            ];
            if proves_miss(&close, 2e-5) {
                let reached = best_rotation_residual(&close);
                assert!(
                    reached >= 2e-5 - 1e-12,
                    "case {case}, close cones: {reached}"
                );
                proved_close += 1;
            }
        }
        // Large misses are proved.
        assert!(
            proved > 100
                && proved_three > 100
                && proved_circle > 100
                && proved_torus > 20
                && proved_close > 10,
            "{proved} {proved_three} {proved_circle} {proved_torus} {proved_close}"
        );
    }
}
