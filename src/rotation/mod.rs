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

pub use synthesis::{synthesize_into, Candidate, Candidates, SynthBuffers};

use arrayvec::ArrayVec;
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use crate::fundamental::Rotational;
use crate::geometry::{angle_between, any_perpendicular, rot, rotation_between, Dir};
use crate::numeric::{refine_max_in, BestSample, Params};
use crate::tol::ANGULAR_EPS;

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

    /// The discriminant of the second constraint at φ: ≥ 0 where the
    /// family is valid.
    pub fn discriminant(&self, phi: f64) -> f64 {
        let (a, b, c) = self.at(phi);
        a * a + b * b - (self.cos_alpha - c).powi(2)
    }
}

impl TwoAngle {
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
    /// tell): a two-angle family's rotations are on their own side
    /// ([`TwoAngle::sibling_side`] at most zero, 2-Lipschitz), so one at
    /// `s` on the sibling's side is at least `s/2` from them; asked off
    /// within `2·tol` ([`TwoAngle::off_within`]), a margin of 2.
    pub fn surely_farther(&self, r: &Rotation3<f64>, tol: f64) -> bool {
        match self {
            RotFamily::TwoAngle(two) => two.off_within(r, 2.0 * tol),
            _ => false,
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

/// Central-difference step of the projection polish (radians).
const PROJECTION_DIFF_STEP: f64 = 1e-7;

/// Gauss–Newton steps of the projection polish (quadratic convergence from
/// the 1e-8 rad the score leaves: two suffice, three bound it).
const PROJECTION_POLISH_STEPS: usize = 3;

/// A two-angle family whose single interval is this close to 2π long
/// covers the whole turn: projection may then wrap around it.
const FULL_TURN_SLACK: f64 = 1e-12;

/// What rounding can leave of [`TwoAngle::sibling_side`] at a rotation of
/// the family (one cross and one dot product of unit vectors).
const SIDE_ROUNDING: f64 = 1e-12;

/// Samples per interval a two-angle projection starts from, before the
/// walk along the family shortens its step where the rotation turns fast.
const PROJECTION_SAMPLES: usize = 64;

/// The share of the allowed gap a two-angle walk's next step aims at.
const WALK_AIM: f64 = 0.8;

/// Golden-section iterations of a two-angle projection's refinement
/// before its Newton steps and polish: 0.618²⁴ ≈ 1e-5 of the bracket.
const PROJECTION_GOLDEN: usize = 24;

/// Largest rotation (radians) between neighbouring samples of a two-angle
/// projection's walk: where ψ turns fast with φ (its second constraint's
/// turn coefficients nearly vanish) a uniform grid of 64 steps over a turn
/// can step over the nearest rotation's narrow peak of the trace score.
const PROJECTION_MAX_GAP: f64 = 0.05;

/// Smallest step (radians of φ) of that walk: below it the family turns
/// faster than the walk follows, and it steps on.
const PROJECTION_MIN_STEP: f64 = 1e-7;

/// Samples a two-angle projection's walk takes on one interval at its
/// finest: beyond them (a family that turns fast all along, ψ spinning
/// where its second constraint nearly degenerates) the smallest step
/// grows to what is left of the interval over this many.
const PROJECTION_WALK_BUDGET: usize = 2048;

/// The local maxima of the walk's score that a projection refines (the
/// best after refinement is kept).
const PROJECTION_CANDIDATES: usize = 3;

/// The cosine of ψ may round this far beyond ±1 at an interval end, where
/// the discriminant is zero; it is clamped there instead of rejected. Much
/// tighter than [`ANGULAR_EPS`]: beyond it φ is outside the interval.
const COS_ROUNDING: f64 = 1e-12;

/// A warm-start parameter this far outside its interval (radians) still
/// belongs to it (intervals ends are bisected to [`crate::tol::ROOT_WIDTH`]).
const HINT_SLACK: f64 = 1e-9;

/// At an interval end the discriminant may round below zero: the warm
/// start steps inside by [`INSET_FIRST`], ten times more each try, up to
/// [`INSET_LAST`] (radians).
const INSET_FIRST: f64 = 1e-12;
/// See [`INSET_FIRST`].
const INSET_LAST: f64 = 1e-4;

/// Half-width (radians) of the bracket around a warm start: wide enough to
/// follow a master moving 0.2 rad between ticks, narrow enough to stay on
/// the tracked local optimum.
const WARM_START_HALF_WIDTH: f64 = 0.2;

/// The trace of `r⁻¹·target` (3 when they agree, 1 + 2 cos θ at angle θ
/// apart), or −∞ where the family has no rotation: the score a two-angle
/// projection maximises.
fn trace_score(r: Option<&Rotation3<f64>>, target: &Rotation3<f64>) -> f64 {
    // trace(Rᵀ T) = Σ Rᵢⱼ Tᵢⱼ.
    r.map_or(f64::NEG_INFINITY, |r| {
        r.matrix().component_mul(target.matrix()).sum()
    })
}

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
        let TwoAngle {
            first,
            ralpha,
            sign,
            turn,
            ..
        } = &**two;
        // ψ = β + sign·γ with cos β = A/ρ, sin β = B/ρ, cos γ = x: its
        // cosine and sine from theirs, without the angles.
        let (sp, cp) = phi.sin_cos();
        let (a, b, c) = turn.at_cs(cp, sp);
        let rho = (a * a + b * b).sqrt();
        if rho < ANGULAR_EPS {
            return None;
        }
        let x = (turn.cos_alpha - c) / rho;
        if x.abs() > 1.0 + COS_ROUNDING {
            return None;
        }
        let (cg, sg) = (x.clamp(-1.0, 1.0), (1.0 - x * x).max(0.0).sqrt() * sign);
        let (cb, sb) = (a / rho, b / rho);
        let turned = rot_cs(&first.um, cb * cg - sb * sg, sb * cg + cb * sg);
        Some(rot_cs(&first.uf, cp, sp) * ralpha * turned)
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
            RotFamily::TwoAngle(two) => self.project_two_angle(&two.intervals, target, hint),
        }
    }

    /// [`Self::project`] on a two-angle family valid on `intervals`: the
    /// best of a coarse sampling of the trace score, refined; or, with a
    /// hint, the local optimum tracked from it.
    fn project_two_angle(
        &self,
        intervals: &Intervals,
        target: &Rotation3<f64>,
        hint: Option<&[f64]>,
    ) -> Option<(Params, Rotation3<f64>)> {
        let score = |phi: f64| trace_score(self.two_angle_at(phi).as_ref(), target);
        let full = intervals.len() == 1 && intervals[0].1 - intervals[0].0 >= TAU - FULL_TURN_SLACK;
        if let Some(&h) = hint.and_then(|h| h.first()) {
            // Warm start: track the local optimum from the previous
            // parameter (continuous, no jump to another local
            // optimum), within the interval that holds it.
            if let Some(&(lo, hi)) = intervals
                .iter()
                .find(|(lo, hi)| *lo - HINT_SLACK <= h && h <= *hi + HINT_SLACK)
            {
                // At an interval end the discriminant may round below
                // zero: step inside.
                let mut h = h.clamp(lo, hi);
                let mut inset = INSET_FIRST;
                while !score(h).is_finite() && inset < INSET_LAST {
                    h = h.clamp(lo + inset, hi - inset);
                    inset *= 10.0;
                }
                if score(h).is_finite() {
                    let (lo, hi) = if full {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (lo, hi)
                    };
                    let phi = refine_max_in(
                        &score,
                        (h, WARM_START_HALF_WIDTH),
                        lo,
                        hi,
                        PROJECTION_GOLDEN,
                    );
                    let phi = self.polish_two_angle(phi, target);
                    return self
                        .two_angle_at(phi)
                        .map(|r| (Params::from_iter([phi]), r));
                }
            }
        }
        let mut found: Option<(f64, f64)> = None;
        for &interval in intervals {
            for c in self.two_angle_peaks(interval, target) {
                let (lo, hi) = if full {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    interval
                };
                let phi = refine_max_in(&score, (c.x, c.step), lo, hi, PROJECTION_GOLDEN);
                let mut phi = self.polish_two_angle(phi, target);
                if full {
                    // Refined across the turn's seam: back into its range.
                    phi = interval.0 + (phi - interval.0).rem_euclid(TAU);
                }
                let s = score(phi);
                if s.is_finite() && found.is_none_or(|(_, b)| s > b) {
                    found = Some((phi, s));
                }
            }
        }
        let (phi, _) = found?;
        self.two_angle_at(phi)
            .map(|r| (Params::from_iter([phi]), r))
    }

    /// The best [`PROJECTION_CANDIDATES`] local maxima of `score` along a
    /// two-angle family on `interval` of the trace score against `target`,
    /// each with the half-width of the bracket around it: a walk from the
    /// interval's start whose step (at most 1/[`PROJECTION_SAMPLES`] of the
    /// interval) halves until neighbouring rotations are within
    /// [`PROJECTION_MAX_GAP`] and within half the nearer one's angle to
    /// `target` (near it, where ψ turns fast, the family can loop past it
    /// between two samples that are both close).
    fn two_angle_peaks(
        &self,
        (lo, hi): (f64, f64),
        target: &Rotation3<f64>,
    ) -> ArrayVec<BestSample, PROJECTION_CANDIDATES> {
        let at = |x: f64| {
            let r = self.two_angle_at(x);
            let s = trace_score(r.as_ref(), target);
            (x, r, s)
        };
        let mut peaks: ArrayVec<BestSample, PROJECTION_CANDIDATES> = ArrayVec::new();
        let mut keep = |x: f64, score: f64, step: f64| {
            let c = BestSample {
                x,
                score,
                step,
                interval: (lo, hi),
            };
            keep_peak(&mut peaks, c);
        };
        let coarse = (hi - lo) / PROJECTION_SAMPLES as f64;
        // (φ, score) of the sample before `cur`, which is (φ, rotation,
        // score).
        let mut prev: Option<(f64, f64)> = None;
        let mut cur = at(lo);
        let mut step = coarse;
        let mut taken = 0usize;
        while cur.0 < hi {
            taken += 1;
            let min_step = if taken < PROJECTION_WALK_BUDGET {
                PROJECTION_MIN_STEP
            } else {
                PROJECTION_MIN_STEP.max((hi - cur.0) / PROJECTION_WALK_BUDGET as f64)
            };
            let (next, room) = walk_step(&at, &cur, step.min(hi - cur.0), min_step, hi);
            let h = next.0 - cur.0;
            // `cur` is a local maximum between its neighbours.
            let before = prev.map_or(f64::NEG_INFINITY, |(_, s)| s);
            if cur.2 >= before && cur.2 >= next.2 {
                let back = prev.map_or(h, |(x, _)| cur.0 - x);
                keep(cur.0, cur.2, back.max(h));
            }
            prev = Some((cur.0, cur.2));
            cur = next;
            // The next step from how much of the allowed gap this one
            // took (the gap grows about linearly with the step): most
            // steps then take one evaluation. One taken at the smallest
            // step over a larger gap (a fast turn, a gap's edge) doubles.
            let grow = if room >= 1.0 {
                (WALK_AIM * room).clamp(0.5, 2.0)
            } else {
                2.0
            };
            step = (h * grow).min(coarse);
            if h <= 0.0 {
                break;
            }
        }
        if prev.is_none_or(|(_, s)| cur.2 >= s) {
            let back = prev.map_or(coarse, |(x, _)| cur.0 - x);
            keep(cur.0, cur.2, back);
        }
        peaks
    }

    /// Gauss–Newton on the rotation vector between the family at φ and
    /// `target`, from `phi`: the trace score's optimum is flat (an error
    /// δφ costs only δφ²), so it fixes φ to about 1e-8 rad; this residual is
    /// linear in δφ and fixes it to rounding. Keeps `phi` if a step does not
    /// bring the family closer.
    fn polish_two_angle(&self, mut phi: f64, target: &Rotation3<f64>) -> f64 {
        let h = PROJECTION_DIFF_STEP;
        let dist = |p: f64| {
            self.two_angle_at(p)
                .map(|r| (r.inverse() * target).scaled_axis())
        };
        for _ in 0..PROJECTION_POLISH_STEPS {
            let (Some(e0), Some(ep), Some(em)) = (dist(phi), dist(phi + h), dist(phi - h)) else {
                break;
            };
            let j = (ep - em) / (2.0 * h);
            let jj = j.norm_squared();
            if jj < crate::tol::UNDERFLOW_GUARD {
                break;
            }
            let step = j.dot(&e0) / jj;
            if !step.is_finite() {
                break;
            }
            match dist(phi - step) {
                Some(e1) if e1.norm() < e0.norm() => phi -= step,
                _ => break,
            }
        }
        phi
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
/// A sample of a two-angle family's walk: φ, the rotation there (none in a
/// gap of the family) and its trace score against the target.
type WalkSample = (f64, Option<Rotation3<f64>>, f64);

/// The angle to the target of a rotation of trace score `s`.
fn off_target(s: f64) -> f64 {
    if s.is_finite() {
        ((s - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    } else {
        f64::INFINITY
    }
}

/// The next sample of the walk after `cur` (through `at`), a step of at
/// most `h`, halved until neighbouring rotations are within
/// [`PROJECTION_MAX_GAP`] and within half the nearer one's angle to the
/// target, or down to `min_step`; never a sliver before `hi`. With it, the
/// allowed gap over the gap taken (∞ for none).
fn walk_step(
    at: &impl Fn(f64) -> WalkSample,
    cur: &WalkSample,
    mut h: f64,
    min_step: f64,
    hi: f64,
) -> (WalkSample, f64) {
    loop {
        // No sliver of a step left before the end (a sample there would
        // bracket nothing).
        let x = if h >= 0.75 * (hi - cur.0) {
            hi
        } else {
            cur.0 + h
        };
        let (x, r, s) = at(x);
        let gap = match (&cur.1, &r) {
            // 2 sin(θ/2) of the turn between them (their matrices'
            // Frobenius distance over √2): angle_to's acos rounds to NaN
            // near zero.
            (Some(a), Some(b)) => (a.matrix() - b.matrix()).norm() / std::f64::consts::SQRT_2,
            (None, None) => 0.0,
            // Into or out of a gap where the family has no rotation: its
            // edge is found as finely as a fast turn (the nearest rotation
            // can be next to it).
            _ => f64::INFINITY,
        };
        // The nearer one's angle: acos falls as the score rises.
        let allowed = PROJECTION_MAX_GAP.min(0.5 * off_target(cur.2.max(s)));
        if gap <= allowed || h <= min_step {
            let room = if gap > 0.0 {
                allowed / gap
            } else {
                f64::INFINITY
            };
            return ((x, r, s), room);
        }
        h *= 0.5;
    }
}

/// Keeps `c` among the best `peaks` by score: in a free place, or instead
/// of the worst when it is better (a non-finite score is never kept).
fn keep_peak(peaks: &mut ArrayVec<BestSample, PROJECTION_CANDIDATES>, c: BestSample) {
    if !c.score.is_finite() {
        return;
    }
    if peaks.is_full() {
        let (k, worst) = peaks
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.score.total_cmp(&b.1.score))
            .map(|(k, w)| (k, w.score))
            .unwrap_or((0, f64::INFINITY));
        if c.score > worst {
            peaks[k] = c;
        }
    } else {
        peaks.push(c);
    }
}
