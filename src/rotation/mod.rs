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

pub(crate) mod bound;
mod synthesis;
mod two_angle;

pub use synthesis::{synthesize_into, Candidate, Candidates, SynthBuffers};

use arrayvec::ArrayVec;
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use crate::fundamental::Rotational;
use crate::geometry::{angle_between, any_perpendicular, rot, rotation_between, Dir};
use crate::numeric::Params;
use crate::tol::ANGULAR_EPS;

/// Valid angular intervals of a 1-DOF family parameter, radians, each
/// `(lo, hi)` with `lo < hi`, inside `[−π, π + 2π)`.
pub type Intervals = ArrayVec<(f64, f64), INTERVALS>;

/// The most valid intervals a 1-DOF family parameter has.
pub(crate) const INTERVALS: usize = 8;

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
    /// The second constraint's turn coefficients along φ.
    pub turn: Turn,
}

/// The coefficients `(A, B, C)` of the second constraint of a two-angle
/// family, `(Rot(u₁, ψ) u₂)·z = A cos ψ + B sin ψ + C` with
/// `z = (Rot(v₁, φ)·Rα)ᵀ v₂`, as functions of φ: each is linear in
/// `(1, cos φ, sin φ)` (z is), so they are kept as those three weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    /// Weights of `A`, `B`, `C` on `(1, cos φ, sin φ)`.
    w: [[f64; 3]; 3],
    /// `cos α₂`.
    cos_alpha: f64,
}

/// The cosine and sine of `phi`, from those of `phi/2` (which the
/// two-angle projection works in: one evaluation gives both).
fn cos_sin_halved(phi: f64) -> (f64, f64) {
    let (sh, ch) = (0.5 * phi).sin_cos();
    doubled(ch, sh)
}

/// The cosine and sine of twice the angle of cosine `c` and sine `s`.
fn doubled(c: f64, s: f64) -> (f64, f64) {
    (1.0 - 2.0 * s * s, 2.0 * s * c)
}

/// The rotation about `axis` whose angle has cosine `c` and sine `s`
/// (Rodrigues: `c·I + (1 − c)·k kᵀ + s·[k]×`).
fn rot_cs(axis: &Dir, c: f64, s: f64) -> Rotation3<f64> {
    let k = axis.into_inner();
    let m =
        nalgebra::Matrix3::identity() * c + k * k.transpose() * (1.0 - c) + k.cross_matrix() * s;
    Rotation3::from_matrix_unchecked(m)
}

impl Turn {
    /// The coefficients for constraints `first` (its cone `Rot(v₁, φ)·Rα`)
    /// and `second`.
    pub fn of(first: &Rotational, second: &Rotational, ralpha: &Rotation3<f64>) -> Turn {
        // Rot(v₁, −φ) v₂ = k(k·v₂) + cos φ (v₂ − k(k·v₂)) − sin φ (k × v₂).
        let (k, x) = (first.uf.into_inner(), second.uf.into_inner());
        let along = k * k.dot(&x);
        let back = ralpha.inverse();
        let z = [back * along, back * (x - along), back * -k.cross(&x)];
        // A = (w − (k·w)k)·z, B = (k × w)·z, C = (k·w)(k·z) for k = u₁, w = u₂.
        let (k, w) = (first.um.into_inner(), second.um.into_inner());
        let rows = [w - k * k.dot(&w), k.cross(&w), k * k.dot(&w)];
        Turn {
            w: rows.map(|l| z.map(|zj| l.dot(&zj))),
            cos_alpha: second.alpha.cos(),
        }
    }

    /// `(A, B, C)` at φ.
    pub fn at(&self, phi: f64) -> (f64, f64, f64) {
        let (s, c) = phi.sin_cos();
        self.at_cs(c, s)
    }

    /// `(A, B, C)` at the φ of cosine `c` and sine `s`.
    fn at_cs(&self, c: f64, s: f64) -> (f64, f64, f64) {
        let f = |w: &[f64; 3]| w[0] + w[1] * c + w[2] * s;
        (f(&self.w[0]), f(&self.w[1]), f(&self.w[2]))
    }

    /// `(A′, B′, C′)`, the derivatives along φ, at the φ of cosine `c` and
    /// sine `s`.
    fn rate_cs(&self, c: f64, s: f64) -> (f64, f64, f64) {
        let f = |w: &[f64; 3]| w[2] * c - w[1] * s;
        (f(&self.w[0]), f(&self.w[1]), f(&self.w[2]))
    }

    /// The discriminant `A² + B² − (cos α₂ − C)²` of the second constraint
    /// at the φ of cosine `cp` and sine `sp` (at least zero where the
    /// family is valid), with the size of its terms (for a rounding floor).
    fn discriminant_cs(&self, cp: f64, sp: f64) -> (f64, f64) {
        let (a, b, c) = self.at_cs(cp, sp);
        let (r2, x) = (a * a + b * b, self.cos_alpha - c);
        (r2 - x * x, r2 + x * x)
    }
}

impl TwoAngle {
    /// The cosine and sine of ψ at the φ of cosine `cp` and sine `sp`, or
    /// `None` where the family has no rotation. With `A cos ψ + B sin ψ =
    /// cos α₂ − C =: x` and `ρ² = A² + B²`, ψ = β + sign·γ where
    /// `(cos β, sin β) = (A, B)/ρ` and `(cos γ, sin γ) = (x, √(ρ² − x²))/ρ`,
    /// so `(cos ψ, sin ψ) = (A x ∓ B w, B x ± A w)/ρ²` with `w = √(ρ² − x²)`:
    /// no angle, one root and one division.
    fn psi_cs(&self, cp: f64, sp: f64) -> Option<(f64, f64)> {
        let (a, b, c) = self.turn.at_cs(cp, sp);
        let r2 = a * a + b * b;
        if r2 < ANGULAR_EPS * ANGULAR_EPS {
            return None;
        }
        let x = self.turn.cos_alpha - c;
        let d = r2 - x * x;
        let (x, w) = if d >= 0.0 {
            (x, d.sqrt())
        } else if x * x <= r2 * (1.0 + COS_ROUNDING).powi(2) {
            // Rounded past a fold: ψ at the fold, |x| = ρ.
            (r2.sqrt().copysign(x), 0.0)
        } else {
            return None;
        };
        let (w, inv) = (w * self.sign, 1.0 / r2);
        Some(((a * x - b * w) * inv, (b * x + a * w) * inv))
    }

    /// [`Self::psi_cs`] with ψ's rate `dψ/dφ` along the family:
    /// differentiating `A cos ψ + B sin ψ = cos α₂ − C` gives
    /// `ψ′ (B cos ψ − A sin ψ) = −(A′ cos ψ + B′ sin ψ + C′)`, and the
    /// factor is `−w` (signed), zero at a fold, where ψ′ is infinite.
    fn psi_cs_rate(&self, cp: f64, sp: f64) -> Option<(f64, f64, f64)> {
        let (c, s) = self.psi_cs(cp, sp)?;
        let (a, b, _) = self.turn.at_cs(cp, sp);
        let (da, db, dc) = self.turn.rate_cs(cp, sp);
        Some((c, s, (da * c + db * s + dc) / (a * s - b * c)))
    }

    /// How far rotation `R` is on the sibling's side (the family of the
    /// other sign): `sign·∂g/∂ψ`, with `g(R) = (R u₂)·v₂` the second
    /// constraint's cosine and `∂R/∂ψ = [R u₁]×R`, so
    /// `∂g/∂ψ = ((R u₁) × (R u₂))·v₂`. On this family it is at most zero
    /// (zero at a fold), on the sibling at least zero; it is 2-Lipschitz in
    /// the angle of `R` (each turned vector moves by at most that angle).
    pub fn sibling_side(&self, r: &Rotation3<f64>) -> f64 {
        let (u1, u2) = (
            r * self.first.um.into_inner(),
            r * self.second.um.into_inner(),
        );
        self.sign * u1.cross(&u2).dot(&self.second.uf)
    }

    /// Whether every rotation within an angle `w` of `R` is on the
    /// sibling's side, so none is of this family: the side test at `R`
    /// beyond what `w` can change it by (2-Lipschitz) and its rounding.
    pub fn off_within(&self, r: &Rotation3<f64>, w: f64) -> bool {
        self.sibling_side(r) > 2.0 * w + SIDE_ROUNDING
    }
}

impl RotFamily {
    /// Whether rotation `r` is surely more than `tol` radians from every
    /// rotation of the family, by a cheap test (false when it cannot
    /// tell), each with a margin of 2:
    /// - a fixed rotation: its angle to `r` beyond `2·tol` (plus its
    ///   rounding: it rounds to 1.5e-8 rad near zero);
    /// - an angle the family holds (`R u` at α from `v`: an axis family's
    ///   `r0⁻¹·axis` at 0 from the axis, a cone's, each of a two-angle
    ///   family's two) missed at `r` by more than `2·tol`: the angle moves
    ///   by at most the angle `r` turns by;
    /// - a two-angle family's rotations are on their own side
    ///   ([`TwoAngle::sibling_side`] at most zero, 2-Lipschitz), so one at
    ///   `s` on the sibling's side is at least `s/2` from them; asked off
    ///   within `2·tol` ([`TwoAngle::off_within`]).
    pub fn surely_farther(&self, r: &Rotation3<f64>, tol: f64) -> bool {
        let beyond = 2.0 * tol + ANGLE_ROUNDING;
        let misses = |u: &Vector3<f64>, v: &Vector3<f64>, alpha: f64| {
            (angle_between(&(r * u), v) - alpha).abs() > beyond
        };
        match self {
            RotFamily::TwoAngle(two) => {
                let held = |c: &Rotational| misses(&c.um, &c.uf, c.alpha);
                two.off_within(r, 2.0 * tol) || held(&two.first) || held(&two.second)
            }
            RotFamily::Fixed(f) => f.angle_to(r) > beyond,
            RotFamily::Axis { r0, axis } => misses(&(r0.inverse() * axis.into_inner()), axis, 0.0),
            RotFamily::Cone { u, v, ralpha } => {
                misses(u, v, angle_between(&(ralpha * u.into_inner()), v))
            }
            RotFamily::Free => false,
        }
    }

    /// The valid intervals of a 1-DOF family's parameter (`None` for the
    /// other families).
    pub fn intervals(&self) -> Option<&[(f64, f64)]> {
        match self {
            RotFamily::Axis { .. } => Some(&FULL_TURN),
            RotFamily::TwoAngle(t) => Some(&t.intervals),
            _ => None,
        }
    }

    /// Whether parameter `i` is an angle over a whole turn (so a step in it
    /// may wrap by 2π): an axis family's θ, a cone's φ and ψ, a two-angle
    /// family's φ when its one interval is the whole turn.
    pub fn wraps(&self, i: usize) -> bool {
        match self {
            RotFamily::Axis { .. } => i == 0,
            RotFamily::Cone { .. } => i < 2,
            RotFamily::TwoAngle(t) => {
                i == 0
                    && t.intervals.len() == 1
                    && t.intervals[0].1 - t.intervals[0].0 >= TAU - FULL_TURN_SLACK
            }
            RotFamily::Free | RotFamily::Fixed(_) => false,
        }
    }
}

/// A two-angle family whose single interval is this close to 2π long
/// covers the whole turn: projection may then wrap around it.
const FULL_TURN_SLACK: f64 = 1e-12;

/// What rounding leaves of `Rotation3::angle_to` between two rotations
/// that agree: √(2ε) from its arc cosine.
const ANGLE_ROUNDING: f64 = 1.5e-8;

/// What rounding can leave of [`TwoAngle::sibling_side`] at a rotation of
/// the family (one cross and one dot product of unit vectors).
const SIDE_ROUNDING: f64 = 1e-12;

/// The cosine of ψ may round this far beyond ±1 at an interval end, where
/// the discriminant is zero; it is clamped there instead of rejected. Much
/// tighter than [`ANGULAR_EPS`]: beyond it φ is outside the interval.
const COS_ROUNDING: f64 = 1e-12;

/// The whole parameter range of an axis family.
const FULL_TURN: [(f64, f64); 1] = [(-PI, PI)];

/// Coefficients of `(Rot(k, θ) w)·z = A cos θ + B sin θ + C`.
pub(crate) fn turn_coefficients(k: &Dir, w: &Vector3<f64>, z: &Vector3<f64>) -> (f64, f64, f64) {
    let kw = k.dot(w);
    let kz = k.dot(z);
    (w.dot(z) - kw * kz, k.cross(w).dot(z), kw * kz)
}

/// The θ with `A cos θ + B sin θ + C = target`: `None` if `A = B = 0`
/// (the caller decides redundancy), otherwise 0 to 2 values.
pub(crate) fn solve_turn(a: f64, b: f64, c: f64, target: f64) -> Option<ArrayVec<f64, 2>> {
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

/// The nearest rotation of a cone family `Rot(v, φ)·Rα·Rot(u, ψ)` to
/// `target`: `target · u` moved onto the cone along the great circle
/// through `v`, then the parameters recovered.
fn project_cone(
    u: &Dir,
    v: &Dir,
    ralpha: &Rotation3<f64>,
    target: &Rotation3<f64>,
) -> (Params, Rotation3<f64>) {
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
    let mut p = Params::new();
    p.extend([phi, psi]);
    (p, rot(v, phi) * ralpha * rot(u, psi))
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
    ///
    /// # Panics
    /// If `p` has fewer than `dof()` entries ([`crate::Solution::instance`]
    /// checks the length first).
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
        let (cp, sp) = cos_sin_halved(phi);
        let (c, s) = two.psi_cs(cp, sp)?;
        Some(rot_cs(&two.first.uf, cp, sp) * two.ralpha * rot_cs(&two.first.um, c, s))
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
            RotFamily::Cone { u, v, ralpha } => Some(project_cone(u, v, ralpha, target)),
            RotFamily::TwoAngle(two) => self.project_two_angle(two, target, hint),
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
