//! Rotational synthesis (paper §2.3, DESIGN.md 3.5a): the rotational
//! subspace that a set of `a(um, uf, α)` constraints allows.
//!
//! Families, by degrees of freedom:
//! - [`RotFamily::Free`] (3): no rotational constraint.
//! - [`RotFamily::Cone`] (2): one angle, `R = Rot(v, φ)·Rα·Rot(u, ψ)`.
//! - [`RotFamily::Axis`] (1): `R = Rot(axis, θ)·R0` (after a parallelism,
//!   or two angles sharing a vector).
//! - [`RotFamily::TwoAngle`] (1): two angles, parameter φ of the first, ψ
//!   from the second on one of its two branches, valid on angular intervals.
//! - [`RotFamily::Fixed`] (0): one rotation.

use arrayvec::ArrayVec;
use nalgebra::{Rotation3, Vector3};
use smallvec::SmallVec;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use crate::fundamental::{Rotational, Sources, Tagged};
use crate::geometry::{angle_between, any_perpendicular, rot, rotation_between, Dir};
use crate::tol::{ANGULAR_EPS, CONSISTENCY_EPS, ROOT_SAMPLES, ROOT_WIDTH};

/// Free parameters of a solution (rotational first, then translational).
pub type Params = ArrayVec<f64, 6>;

/// Valid angular intervals of a 1-DOF family parameter, radians, each
/// `(lo, hi)` with `lo < hi`, inside `[−π, π + 2π)`.
pub type Intervals = ArrayVec<(f64, f64), 8>;

/// A rotational solution subspace.
#[derive(Debug, Clone, PartialEq)]
pub enum RotFamily {
    /// Any rotation; parameters: rotation vector (axis × angle, radians).
    Free,
    /// A single rotation.
    Fixed(Rotation3<f64>),
    /// `R = Rot(axis, θ)·r0`, θ ∈ [−π, π).
    Axis {
        /// Rotation at θ = 0.
        r0: Rotation3<f64>,
        /// Axis (world frame).
        axis: Dir,
    },
    /// `R = Rot(v, φ)·Rα·Rot(u, ψ)`: `R u` at angle α from `v`.
    Cone {
        /// Mobile vector.
        u: Dir,
        /// Fixed vector.
        v: Dir,
        /// `Rα`, taking `u` to a vector at angle α from `v`.
        ralpha: Rotation3<f64>,
    },
    /// Two angles `a(u1, v1, α1)`, `a(u2, v2, α2)`: parameter φ of the
    /// first's cone, ψ from the second on branch `sign` (shared: the
    /// largest family, it is not copied with the solutions that hold it).
    TwoAngle(Arc<TwoAngle>),
}

/// A [`RotFamily::TwoAngle`] family.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoAngle {
    /// First constraint (its cone is parameterised by φ).
    pub first: Rotational,
    /// Second constraint (solved for ψ).
    pub second: Rotational,
    /// `Rα` of the first.
    pub ralpha: Rotation3<f64>,
    /// Which of the two ψ solutions: +1 or −1.
    pub sign: f64,
    /// Where φ is valid.
    pub intervals: Intervals,
}

impl RotFamily {
    /// The valid intervals of a 1-DOF family's parameter (`None` for the
    /// other families).
    pub fn intervals(&self) -> Option<&[(f64, f64)]> {
        match self {
            RotFamily::Axis { .. } => Some(&FULL_TURN),
            RotFamily::TwoAngle(t) => Some(&t.intervals),
            _ => None,
        }
    }
}

/// The whole parameter range of an axis family.
const FULL_TURN: [(f64, f64); 1] = [(-PI, PI)];

/// Coefficients of `(Rot(k, θ) w)·z = A cos θ + B sin θ + C`.
fn turn_coefficients(k: &Dir, w: &Vector3<f64>, z: &Vector3<f64>) -> (f64, f64, f64) {
    let kw = k.dot(w);
    let kz = k.dot(z);
    (w.dot(z) - kw * kz, k.cross(w).dot(z), kw * kz)
}

/// The θ with `A cos θ + B sin θ + C = target`: `None` if `A = B = 0`
/// (the caller decides redundancy), otherwise 0 to 2 values.
fn solve_turn(a: f64, b: f64, c: f64, target: f64) -> Option<ArrayVec<f64, 2>> {
    let rho = a.hypot(b);
    if rho < ANGULAR_EPS {
        return None;
    }
    let mut out = ArrayVec::new();
    let x = (target - c) / rho;
    if x.abs() > 1.0 + ANGULAR_EPS {
        return Some(out);
    }
    let th0 = b.atan2(a);
    let d = x.clamp(-1.0, 1.0).acos();
    out.push(th0 + d);
    if d > ANGULAR_EPS {
        out.push(th0 - d);
    }
    Some(out)
}

/// Signed angle of `Q` about `u` (Q assumed a rotation about `u`).
fn angle_about(q: &Rotation3<f64>, u: &Dir) -> f64 {
    let e = any_perpendicular(u).into_inner();
    let qe = q * e;
    e.cross(&qe).dot(u).atan2(e.dot(&qe))
}

/// `Rα` for a cone: takes `u` to a vector at angle `alpha` from `v`.
pub fn cone_base(u: &Dir, v: &Dir, alpha: f64) -> Rotation3<f64> {
    rot(&any_perpendicular(v), alpha) * rotation_between(u, v)
}

/// Unit vectors `w` with `w·a = ca` and `w·b = cb` (`a ∦ b`): 0, 1 or 2.
pub fn unit_vectors_with_dots(a: &Dir, ca: f64, b: &Dir, cb: f64) -> ArrayVec<Dir, 2> {
    let mut out = ArrayVec::new();
    let ab = a.dot(b);
    let det = 1.0 - ab * ab;
    if det < ANGULAR_EPS * ANGULAR_EPS {
        return out;
    }
    let x = (ca - cb * ab) / det;
    let y = (cb - ca * ab) / det;
    let base = a.into_inner() * x + b.into_inner() * y;
    let rest = 1.0 - base.norm_squared();
    let n = a.cross(b).normalize();
    if rest < -ANGULAR_EPS {
        return out;
    }
    let h = rest.max(0.0).sqrt();
    out.push(Dir::new_normalize(base + n * h));
    if h > ANGULAR_EPS {
        out.push(Dir::new_normalize(base - n * h));
    }
    out
}

impl RotFamily {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        match self {
            RotFamily::Free => 3,
            RotFamily::Cone { .. } => 2,
            RotFamily::Axis { .. } | RotFamily::TwoAngle(_) => 1,
            RotFamily::Fixed(_) => 0,
        }
    }

    /// The rotation for parameters `p` (its first `dof()` entries are used);
    /// `None` outside the valid intervals.
    pub fn instance(&self, p: &[f64]) -> Option<Rotation3<f64>> {
        match self {
            RotFamily::Free => Some(Rotation3::new(Vector3::new(p[0], p[1], p[2]))),
            RotFamily::Fixed(r) => Some(*r),
            RotFamily::Axis { r0, axis } => Some(rot(axis, p[0]) * r0),
            RotFamily::Cone { u, v, ralpha } => Some(rot(v, p[0]) * ralpha * rot(u, p[1])),
            RotFamily::TwoAngle(_) => self.two_angle_at(p[0]),
        }
    }

    fn two_angle_at(&self, phi: f64) -> Option<Rotation3<f64>> {
        let RotFamily::TwoAngle(two) = self else {
            return None;
        };
        let TwoAngle {
            first,
            second,
            ralpha,
            sign,
            ..
        } = &**two;
        let m = rot(&first.uf, phi) * ralpha;
        let z = m.inverse() * second.uf.into_inner();
        let (a, b, c) = turn_coefficients(&first.um, &second.um.into_inner(), &z);
        let rho = a.hypot(b);
        if rho < ANGULAR_EPS {
            return None;
        }
        let x = (second.alpha.cos() - c) / rho;
        if x.abs() > 1.0 + 1e-12 {
            return None;
        }
        let psi = b.atan2(a) + sign * x.clamp(-1.0, 1.0).acos();
        Some(m * rot(&first.um, psi))
    }

    /// Discriminant of the second constraint at φ (≥ 0 where valid).
    fn two_angle_discriminant(
        first: &Rotational,
        second: &Rotational,
        ralpha: &Rotation3<f64>,
        phi: f64,
    ) -> f64 {
        let m = rot(&first.uf, phi) * ralpha;
        let z = m.inverse() * second.uf.into_inner();
        let (a, b, c) = turn_coefficients(&first.um, &second.um.into_inner(), &z);
        a * a + b * b - (second.alpha.cos() - c).powi(2)
    }

    /// The nearest rotation of the family to `target` (geodesic distance),
    /// with its parameters. `hint` (previous parameters) warm-starts the
    /// 1-DOF numerical searches.
    pub fn project(
        &self,
        target: &Rotation3<f64>,
        hint: Option<&[f64]>,
    ) -> Option<(Params, Rotation3<f64>)> {
        let mut p = Params::new();
        match self {
            RotFamily::Free => {
                let v = target.scaled_axis();
                p.extend([v.x, v.y, v.z]);
                Some((p, *target))
            }
            RotFamily::Fixed(r) => Some((p, *r)),
            RotFamily::Axis { r0, axis } => {
                let m = (r0 * target.inverse()).into_inner();
                let k = axis.into_inner();
                let a = m.trace() - k.dot(&(m * k));
                // trace([k]× m), without forming the product.
                let b = k.x * (m[(1, 2)] - m[(2, 1)])
                    + k.y * (m[(2, 0)] - m[(0, 2)])
                    + k.z * (m[(0, 1)] - m[(1, 0)]);
                let th = b.atan2(a);
                p.push(th);
                Some((p, rot(axis, th) * r0))
            }
            RotFamily::Cone { u, v, ralpha } => {
                let x = target * u.into_inner();
                let xv = x.dot(v);
                let perp = x - v.into_inner() * xv;
                let e = if perp.norm() < ANGULAR_EPS {
                    any_perpendicular(v).into_inner()
                } else {
                    perp.normalize()
                };
                let a0 = ralpha * u.into_inner();
                let alpha = angle_between(&a0, v);
                let w = Dir::new_normalize(v.into_inner() * alpha.cos() + e * alpha.sin());
                let r = rotation_between(&Dir::new_normalize(x), &w) * target;
                // Recover the parameters.
                let a0p = a0 - v.into_inner() * a0.dot(v);
                let wp = w.into_inner() - v.into_inner() * w.dot(v);
                let phi = a0p.cross(&wp).dot(v).atan2(a0p.dot(&wp));
                let q = ralpha.inverse() * rot(v, -phi) * r;
                let psi = angle_about(&q, u);
                p.extend([phi, psi]);
                Some((p, rot(v, phi) * ralpha * rot(u, psi)))
            }
            RotFamily::TwoAngle(two) => {
                let intervals = &two.intervals;
                let score = |phi: f64| {
                    self.two_angle_at(phi)
                        .map(|r| (r.inverse() * target).matrix().trace())
                        .unwrap_or(f64::NEG_INFINITY)
                };
                let full = intervals.len() == 1 && intervals[0].1 - intervals[0].0 >= TAU - 1e-12;
                let coarse = 64;
                let mut best = (f64::NEG_INFINITY, 0.0, 0.0, (0.0, 0.0));
                for &(lo, hi) in intervals.iter() {
                    let step = (hi - lo) / coarse as f64;
                    for i in 0..=coarse {
                        let phi = lo + step * i as f64;
                        let s = score(phi);
                        if s > best.0 {
                            best = (s, phi, step, (lo, hi));
                        }
                    }
                }
                if let Some(&h) = hint.and_then(|h| h.first()) {
                    // Warm start: track the local optimum from the previous
                    // parameter (continuous, no jump to another local
                    // optimum), within the interval that holds it.
                    if let Some(&(lo, hi)) = intervals
                        .iter()
                        .find(|(lo, hi)| *lo - 1e-9 <= h && h <= *hi + 1e-9)
                    {
                        // At an interval end the discriminant may round below
                        // zero: step inside.
                        let mut h = h.clamp(lo, hi);
                        let mut inset = 1e-12;
                        while !score(h).is_finite() && inset < 1e-4 {
                            h = h.clamp(lo + inset, hi - inset);
                            inset *= 10.0;
                        }
                        if score(h).is_finite() {
                            let (lo, hi) = if full {
                                (f64::NEG_INFINITY, f64::INFINITY)
                            } else {
                                (lo, hi)
                            };
                            let phi = refine_max(&score, h, 0.2, lo, hi);
                            let r = self.two_angle_at(phi)?;
                            p.push(phi);
                            return Some((p, r));
                        }
                    }
                }
                if !best.0.is_finite() {
                    return None;
                }
                let (lo, hi) = if full {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    best.3
                };
                let phi = refine_max(&score, best.1, best.2, lo, hi);
                let r = self.two_angle_at(phi)?;
                p.push(phi);
                Some((p, r))
            }
        }
    }

    /// A short description: kind, axes and intervals.
    pub fn describe(&self) -> String {
        let v = |d: &Dir| format!("[{:.4}, {:.4}, {:.4}]", d.x, d.y, d.z);
        match self {
            RotFamily::Free => "free rotation (3 DOF)".into(),
            RotFamily::Fixed(r) => {
                let q = crate::geometry::quat(r);
                format!(
                    "fixed rotation q = [x {:.6}, y {:.6}, z {:.6}, w {:.6}]",
                    q.i, q.j, q.k, q.w
                )
            }
            RotFamily::Axis { axis, .. } => {
                format!("rotation about world axis {} (1 DOF, θ ∈ [−π, π))", v(axis))
            }
            RotFamily::Cone { u, v: f, ralpha } => {
                let a = angle_between(&(ralpha * u.into_inner()), f);
                format!(
                    "mobile vector {} on a cone of half-angle {:.6} rad about world {} (2 DOF: φ about the axis, ψ about the vector)",
                    v(u),
                    a,
                    v(f)
                )
            }
            RotFamily::TwoAngle(two) => {
                let TwoAngle {
                    first,
                    second,
                    sign,
                    intervals,
                    ..
                } = &**two;
                let iv: Vec<String> = intervals
                    .iter()
                    .map(|(a, b)| format!("[{a:.4}, {b:.4}]"))
                    .collect();
                format!(
                    "two angles: mobile {} at {:.4} rad from world {}, mobile {} at {:.4} rad from world {}; branch {:+}; φ valid on {}",
                    v(&first.um), first.alpha, v(&first.uf), v(&second.um), second.alpha, v(&second.uf), sign, iv.join(" ∪ ")
                )
            }
        }
    }
}

/// A rotational family and what built it.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The family.
    pub family: RotFamily,
    /// Rotational constraints found redundant on the way (input indices).
    pub redundant: Vec<usize>,
}

/// Result of rotational synthesis for one branch.
#[derive(Debug, Clone, Default)]
pub struct RotSynthesis {
    /// Rotational subspaces that satisfy every rotational constraint.
    pub candidates: Vec<Candidate>,
    /// When there are none: the input constraints in conflict and why.
    pub conflict: Option<(Sources, String)>,
}

/// Valid intervals of a [`RotFamily::TwoAngle`] parameter.
fn two_angle_intervals(
    first: &Rotational,
    second: &Rotational,
    ralpha: &Rotation3<f64>,
) -> Intervals {
    let f = |phi: f64| RotFamily::two_angle_discriminant(first, second, ralpha, phi);
    let n = ROOT_SAMPLES;
    let samples: Vec<f64> = (0..n).map(|i| f(-PI + TAU * i as f64 / n as f64)).collect();
    let mut out = Intervals::new();
    if samples.iter().all(|&d| d >= 0.0) {
        out.push((-PI, PI));
        return out;
    }
    // Start the scan at a negative sample so no interval wraps.
    let start = samples.iter().position(|&d| d < 0.0).unwrap_or(0);
    let at = |k: usize| -PI + TAU * (start + k) as f64 / n as f64;
    let mut open: Option<f64> = None;
    for k in 0..n {
        let (a, b) = (at(k), at(k + 1));
        let (fa, fb) = (f(a), f(b));
        if fa < 0.0 && fb >= 0.0 {
            open = Some(bisect(&f, a, b));
        } else if fa >= 0.0 && fb < 0.0 {
            if let Some(lo) = open.take() {
                let _ = out.try_push((lo, bisect(&f, a, b)));
            }
        }
    }
    out
}

/// Refines a maximum of `f` near `x0` (bracket `x0 ± half`, clamped to
/// `[lo, hi]`): golden section, then Newton steps on the numerical
/// derivative for full precision. Returns the best point seen.
pub fn refine_max(f: &impl Fn(f64) -> f64, x0: f64, half: f64, lo: f64, hi: f64) -> f64 {
    let (mut a, mut b) = ((x0 - half).max(lo), (x0 + half).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let m1 = b - g * (b - a);
        let m2 = a + g * (b - a);
        if f(m1) > f(m2) {
            b = m2;
        } else {
            a = m1;
        }
    }
    let mut x = 0.5 * (a + b);
    let h = 1e-5;
    for _ in 0..4 {
        let (fp, f0, fm) = (f(x + h), f(x), f(x - h));
        let d1 = (fp - fm) / (2.0 * h);
        let d2 = (fp - 2.0 * f0 + fm) / (h * h);
        if d2.is_nan() || d2 >= 0.0 || !d1.is_finite() {
            break;
        }
        let nx = (x - d1 / d2).clamp(lo, hi);
        if f(nx) < f0 {
            break;
        }
        x = nx;
    }
    if f(x) >= f(x0) {
        x
    } else {
        x0
    }
}

/// A root of `f` in `[a, b]` where `f(a)` and `f(b)` have opposite signs.
pub fn bisect(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa0 = f(a);
    for _ in 0..200 {
        if (b - a).abs() < ROOT_WIDTH {
            break;
        }
        let m = 0.5 * (a + b);
        if (f(m) < 0.0) == (fa0 < 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Most roots [`roots_on`] reports.
pub const MAX_ROOTS: usize = 16;

/// Roots of `f` on `[lo, hi]`: sign changes between samples (bisection),
/// and local minima of `|f|` that reach zero (touching or close pairs of
/// roots, refined by golden section then Newton). No heap allocation.
pub fn roots_on(
    f: &impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    samples: usize,
) -> ArrayVec<f64, MAX_ROOTS> {
    let mut out: ArrayVec<f64, MAX_ROOTS> = ArrayVec::new();
    let step = (hi - lo) / samples as f64;
    let x = |i: usize| lo + step * i as f64;
    let push = |v: f64, out: &mut ArrayVec<f64, MAX_ROOTS>| {
        if !out.iter().any(|o| (o - v).abs() < 1e-9) {
            let _ = out.try_push(v);
        }
    };
    let (mut fp, mut fc) = (f64::NAN, f(x(0)));
    for i in 0..=samples {
        let fnx = if i < samples { f(x(i + 1)) } else { f64::NAN };
        if fc == 0.0 {
            push(x(i), &mut out);
        } else if fc.is_finite() && fnx.is_finite() && (fc < 0.0) != (fnx < 0.0) && fnx != 0.0 {
            push(bisect(f, x(i), x(i + 1)), &mut out);
        }
        // A local minimum of |f| without a sign change around it.
        if i > 0 && i < samples && fp.is_finite() && fc.is_finite() && fnx.is_finite() {
            let (a, m, b) = (fp.abs(), fc.abs(), fnx.abs());
            if m <= a && m <= b && (fp < 0.0) == (fnx < 0.0) && (fp < 0.0) == (fc < 0.0) {
                // Extremum of f towards zero: above zero means two close
                // roots, at zero a touching one.
                let sgn = if fc < 0.0 { -1.0 } else { 1.0 };
                let h = |t: f64| -sgn * f(t);
                let t = refine_max(&h, x(i), step, lo.max(x(i) - step), hi.min(x(i) + step));
                let ht = h(t);
                if ht > 0.0 {
                    push(bisect(f, x(i - 1).max(lo), t), &mut out);
                    push(bisect(f, t, x(i + 1).min(hi)), &mut out);
                } else if ht > -CONSISTENCY_EPS * 1e-1 {
                    push(t, &mut out);
                }
            }
        }
        fp = fc;
        fc = fnx;
    }
    out
}

/// The rotational subspaces allowed by `cs`.
pub fn synthesize(cs: &[Tagged<Rotational>]) -> RotSynthesis {
    let mut candidates = Candidates::new();
    let conflict = synthesize_into(cs, &mut candidates, &mut SynthBuffers::default());
    RotSynthesis {
        candidates: candidates.into_vec(),
        conflict,
    }
}

/// Candidates, stored inline while there are few.
pub type Candidates = SmallVec<[Candidate; 2]>;

/// Storage [`synthesize_into`] reuses from one call to the next.
#[derive(Debug, Default)]
pub struct SynthBuffers {
    next: Candidates,
    fams: Vec<RotFamily>,
}

/// [`synthesize`] into `out` (cleared first), reusing `buf`: returns the
/// conflict when there is no candidate.
pub fn synthesize_into(
    cs: &[Tagged<Rotational>],
    out: &mut Candidates,
    buf: &mut SynthBuffers,
) -> Option<(Sources, String)> {
    out.clear();
    // Parallelisms first: they give the simplest family.
    let mut ordered = cs
        .iter()
        .filter(|c| c.c.is_parallel())
        .chain(cs.iter().filter(|c| !c.c.is_parallel()));
    let Some(first) = ordered.next() else {
        out.push(Candidate {
            family: RotFamily::Free,
            redundant: vec![],
        });
        return None;
    };
    let f0 = first.c;
    let initial = if f0.is_parallel() {
        RotFamily::Axis {
            r0: rotation_between(&f0.um, &f0.uf),
            axis: f0.uf,
        }
    } else {
        RotFamily::Cone {
            u: f0.um,
            v: f0.uf,
            ralpha: cone_base(&f0.um, &f0.uf, f0.alpha),
        }
    };
    out.push(Candidate {
        family: initial,
        redundant: vec![],
    });
    let mut used = first.src;
    for c in ordered {
        used = used.union(&c.src);
        buf.next.clear();
        for cand in out.iter() {
            apply(&cand.family, &f0, &c.c, &mut buf.fams);
            for family in buf.fams.drain(..) {
                let mut redundant = cand.redundant.clone();
                if family == cand.family {
                    redundant.extend(c.src.iter());
                }
                buf.next.push(Candidate { family, redundant });
            }
        }
        std::mem::swap(out, &mut buf.next);
        if out.is_empty() {
            return Some((
                used,
                "the rotational constraints admit no common rotation".into(),
            ));
        }
    }
    None
}

/// Restricts `fam` by `c`, appending the resulting families to `out`:
/// none means incompatible; `fam` itself unchanged means `c` was redundant.
fn apply(fam: &RotFamily, f0: &Rotational, c: &Rotational, out: &mut Vec<RotFamily>) {
    let mut keep_if = |ok: bool| {
        if ok {
            out.push(fam.clone())
        }
    };
    match fam {
        // synthesize() never starts from Free when there are constraints.
        RotFamily::Free => {}
        RotFamily::Fixed(r) => keep_if(
            (angle_between(&(r * c.um.into_inner()), &c.uf) - c.alpha).abs() < CONSISTENCY_EPS,
        ),
        RotFamily::Axis { r0, axis } if c.is_parallel() => {
            // R u = v exactly: well conditioned, unlike acos near 1.
            let w = r0 * c.um.into_inner();
            let v = c.uf.into_inner();
            let k = axis.into_inner();
            if (w.dot(&k) - v.dot(&k)).abs() > CONSISTENCY_EPS {
                return;
            }
            let wp = w - k * w.dot(&k);
            let vp = v - k * v.dot(&k);
            if wp.norm() < ANGULAR_EPS {
                return keep_if(vp.norm() < CONSISTENCY_EPS);
            }
            let th = wp.cross(&vp).dot(&k).atan2(wp.dot(&vp));
            out.push(RotFamily::Fixed(rot(axis, th) * r0));
        }
        RotFamily::Axis { r0, axis } => {
            let w = r0 * c.um.into_inner();
            let (a, b, cc) = turn_coefficients(axis, &w, &c.uf.into_inner());
            match solve_turn(a, b, cc, c.alpha.cos()) {
                None => keep_if((cc - c.alpha.cos()).abs() < ANGULAR_EPS),
                Some(ths) => out.extend(
                    ths.into_iter()
                        .map(|th| RotFamily::Fixed(rot(axis, th) * r0)),
                ),
            }
        }
        RotFamily::Cone { u, v, .. } => {
            let su = u.dot(&c.um);
            let sv = v.dot(&c.uf);
            let u_par = u.cross(&c.um).norm() < ANGULAR_EPS;
            let v_par = v.cross(&c.uf).norm() < ANGULAR_EPS;
            let ca = c.alpha.cos();
            if u_par && v_par {
                // Same pair of vectors: combination already compared them.
                return keep_if(
                    (f0.alpha.cos() - ca * su.signum() * sv.signum()).abs() < ANGULAR_EPS,
                );
            }
            if u_par {
                // Both constrain R u: R u on two cones about world vectors.
                out.extend(
                    unit_vectors_with_dots(v, f0.alpha.cos(), &c.uf, ca * su.signum())
                        .into_iter()
                        .map(|w| RotFamily::Axis {
                            r0: rotation_between(u, &w),
                            axis: w,
                        }),
                );
            } else if v_par {
                // Both constrain Rᵀ v: on two cones about mobile vectors.
                out.extend(
                    unit_vectors_with_dots(u, f0.alpha.cos(), &c.um, ca * sv.signum())
                        .into_iter()
                        .map(|m| RotFamily::Axis {
                            r0: rotation_between(&m, v),
                            axis: *v,
                        }),
                );
            } else {
                let ralpha = cone_base(&f0.um, &f0.uf, f0.alpha);
                let intervals = two_angle_intervals(f0, c, &ralpha);
                if intervals.is_empty() {
                    return;
                }
                out.extend([1.0, -1.0].into_iter().map(|sign| {
                    RotFamily::TwoAngle(Arc::new(TwoAngle {
                        first: *f0,
                        second: *c,
                        ralpha,
                        sign,
                        intervals: intervals.clone(),
                    }))
                }));
            }
        }
        RotFamily::TwoAngle(two) => {
            let intervals = &two.intervals;
            let f = |phi: f64| {
                fam.instance(&[phi])
                    .map(|r| (r * c.um.into_inner()).dot(&c.uf) - c.alpha.cos())
                    .unwrap_or(f64::NAN)
            };
            let start = out.len();
            let mut max_abs: f64 = 0.0;
            for &(lo, hi) in intervals {
                for i in 0..=64 {
                    let v = f(lo + (hi - lo) * i as f64 / 64.0);
                    if v.is_finite() {
                        max_abs = max_abs.max(v.abs());
                    }
                }
                for phi in roots_on(&f, lo, hi, ROOT_SAMPLES) {
                    if let Some(r) = fam.instance(&[phi]) {
                        out.push(RotFamily::Fixed(r));
                    }
                }
            }
            if max_abs < ANGULAR_EPS {
                // The family satisfies `c` throughout: redundant.
                out.truncate(start);
                out.push(fam.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    fn tag(c: Rotational) -> Tagged<Rotational> {
        Tagged {
            c,
            src: Sources::one(0),
        }
    }

    #[test]
    fn two_parallelisms_with_matching_angles_fix_the_rotation() {
        let r = Rotation3::new(Vector3::new(0.3, -0.4, 1.1));
        let (a, b) = (
            Vector3::x_axis(),
            Unit::new_normalize(Vector3::new(0.2, 1.0, 0.3)),
        );
        let cs = [
            tag(Rotational::new(
                a,
                Unit::new_normalize(r * a.into_inner()),
                0.0,
            )),
            tag(Rotational::new(
                b,
                Unit::new_normalize(r * b.into_inner()),
                0.0,
            )),
        ];
        let s = synthesize(&cs);
        assert_eq!(s.candidates.len(), 1);
        let RotFamily::Fixed(got) = s.candidates[0].family else {
            panic!()
        };
        assert!((got.matrix() - r.matrix()).norm() < 1e-12);
    }

    #[test]
    fn two_parallelisms_with_different_angles_are_incompatible() {
        let cs = [
            tag(Rotational::new(Vector3::x_axis(), Vector3::x_axis(), 0.0)),
            tag(Rotational::new(
                Vector3::y_axis(),
                Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)),
                0.0,
            )),
        ];
        let s = synthesize(&cs);
        assert!(s.candidates.is_empty());
        assert!(s.conflict.is_some());
    }

    #[test]
    fn cone_projection_lands_on_the_cone() {
        let u = Unit::new_normalize(Vector3::new(1.0, 2.0, 0.5));
        let v = Unit::new_normalize(Vector3::new(-0.3, 0.2, 1.0));
        let fam = RotFamily::Cone {
            u,
            v,
            ralpha: cone_base(&u, &v, 0.7),
        };
        let target = Rotation3::new(Vector3::new(0.5, 0.1, -0.2));
        let (p, r) = fam.project(&target, None).unwrap();
        assert!((angle_between(&(r * u.into_inner()), &v) - 0.7).abs() < 1e-12);
        let again = fam.instance(&p).unwrap();
        assert!((again.matrix() - r.matrix()).norm() < 1e-10);
    }
}
