//! The limits on the target's motion, and what they allow: the stopping
//! speed over a distance, a velocity's excess over the limits, the speed to
//! cover a displacement, the limited velocity nearest a wanted one, and the
//! slowing near a subspace's end and where it curves.

use nalgebra::{Isometry3, Matrix6, Vector3, Vector6};

use super::Target;
use crate::manifold::twist_between;
use crate::solution::Params;

/// Step (parameter units) of the finite differences of a path's curvature.
const CURVATURE_STEP: f64 = 1e-4;

/// A path whose normal acceleration per unit speed² is this small a
/// fraction of its tangent is straight (the finite differences' noise).
const FLAT: f64 = 1e-6;

/// The share of each acceleration limit a curving path's speed may spend
/// on turning.
const CURVING_SHARE: f64 = 0.5;

/// Where the instance at a range end is not valid (rounding), it is taken
/// this far inside, ten times more each try up to [`END_INSET_LAST`].
const END_INSET_FIRST: f64 = 1e-12;
/// See [`END_INSET_FIRST`].
const END_INSET_LAST: f64 = 1e-4;

/// Limits on the published target's motion (tool frame origin and
/// orientation, task frame). A limit of 0 (or infinity) is no limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionLimits {
    /// Largest linear speed (m/s).
    pub linear_speed: f64,
    /// Largest angular speed (rad/s).
    pub angular_speed: f64,
    /// Largest linear acceleration (m/s²).
    pub linear_accel: f64,
    /// Largest angular acceleration (rad/s²).
    pub angular_accel: f64,
    /// Largest linear jerk (m/s³).
    pub linear_jerk: f64,
    /// Largest angular jerk (rad/s³).
    pub angular_jerk: f64,
}

impl MotionLimits {
    /// No limits: the stream is the projection.
    pub const NONE: MotionLimits = MotionLimits {
        linear_speed: 0.0,
        angular_speed: 0.0,
        linear_accel: 0.0,
        angular_accel: 0.0,
        linear_jerk: 0.0,
        angular_jerk: 0.0,
    };

    /// No limit is set: the stream is the projection, and each target
    /// belongs to the master sample it projects.
    pub fn is_none(&self) -> bool {
        self.effective().iter().all(|l| l.is_infinite())
    }

    /// Each limit as a positive number or infinity: speeds, accelerations,
    /// jerks (linear, then angular).
    pub(super) fn effective(&self) -> Lim {
        [
            self.linear_speed,
            self.angular_speed,
            self.linear_accel,
            self.angular_accel,
            self.linear_jerk,
            self.angular_jerk,
        ]
        .map(|x| if x > 0.0 { x } else { f64::INFINITY })
    }
}

impl Default for MotionLimits {
    /// A cobot's Cartesian limits for a hand-guided task: 0.25 m/s, 0.8 rad/s,
    /// 1 m/s², 2 rad/s² (0.25 s and 0.4 s to full speed), 500 m/s³ and
    /// 1000 rad/s³ (2 ms to full acceleration). Within the FR3's Cartesian
    /// limits (3 m/s, 2.5 rad/s, 9 m/s², 17 rad/s², 4500 m/s³, 8500 rad/s³)
    /// and, near its ready pose, its joints' (10 rad/s², 5000 rad/s³: a
    /// turn of the flange is mostly one wrist joint's, and the elbow takes
    /// both the linear and the angular parts).
    fn default() -> Self {
        MotionLimits {
            linear_speed: 0.25,
            angular_speed: 0.8,
            linear_accel: 1.0,
            angular_accel: 2.0,
            linear_jerk: 500.0,
            angular_jerk: 1000.0,
        }
    }
}

/// How far a stream may be from a new subspace and still join it on its
/// own (m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JoinLimits {
    /// Largest translational distance (m).
    pub distance: f64,
    /// Largest rotational distance (rad).
    pub angle: f64,
}

impl Default for JoinLimits {
    /// 2 cm and 0.1 rad: what a perception update of a fixed object moves.
    fn default() -> Self {
        JoinLimits {
            distance: 0.02,
            angle: 0.1,
        }
    }
}

/// The limits as [`MotionLimits::effective`] gives them.
pub(super) type Lim = [f64; 6];

/// A parameter `(i, lo, hi)` whose range ends the subspace.
pub(super) type Bound = (usize, f64, f64);

/// The stopping speed over `dist` within the acceleration `accel` and the
/// jerk `jerk` in steps of `h`: without a jerk limit, `n a h` with `n`
/// steps to go (which cover `a h² n (n + 1) / 2`); with one, the speed a
/// jerk-limited stop from zero acceleration covers `dist` from
/// ([`jerk_stop_speed`]) at half the jerk (the stream's acceleration has to
/// turn round first), over the distance left after one step at that speed
/// (at least half of it: never zero short of the end); and never below
/// the speed one step brings to rest.
pub(super) fn braking(dist: f64, accel: f64, jerk: f64, h: f64) -> f64 {
    let ah = accel * h;
    if !ah.is_finite() {
        return f64::INFINITY;
    }
    let by_accel = 0.5 * ah * ((1.0 + 8.0 * dist / (ah * h)).sqrt() - 1.0);
    if !jerk.is_finite() {
        return by_accel;
    }
    let j = BRAKING_JERK_SHARE * jerk;
    let first = jerk_stop_speed(dist, accel, j);
    let by_jerk = jerk_stop_speed((dist - first * h).max(0.5 * dist), accel, j);
    // A speed that one step takes to zero (the acceleration that takes, and
    // its own return to zero, within the limits: `v / h` and `2 v / h²`)
    // stops where it is.
    by_accel.min(by_jerk).max(ah.min(0.5 * jerk * h * h))
}

/// Speeds (m/s, rad/s) this far over a stopping speed are within it
/// (rounding).
const STOP_SLACK: f64 = 1e-9;

/// The share of the jerk limit [`braking`] plans a stop with.
const BRAKING_JERK_SHARE: f64 = 0.5;

/// The speed from which a stop with acceleration at most `a` and jerk at
/// most `j`, starting at zero acceleration, covers `d` (continuous time):
/// `d = v √(v / j)` while the acceleration peaks below `a` (`v ≤ a² / j`),
/// `d = v² / 2a + v a / 2j` beyond.
pub(super) fn jerk_stop_speed(d: f64, a: f64, j: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    if d <= a * a * a / (j * j) {
        (d * d * j).cbrt()
    } else {
        let c = a * a / (2.0 * j);
        -c + (c * c + 2.0 * a * d).sqrt()
    }
}

/// The pose at the end of the bounded parameter's range in direction `dir`
/// (the other parameters as in `q`), inset where the end itself rounds out
/// of the valid region.
pub(super) fn end_pose<F>(
    inst: &F,
    q: &[f64],
    (i, lo, hi): Bound,
    dir: f64,
) -> Option<Isometry3<f64>>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    let end = if dir > 0.0 { hi } else { lo };
    let mut e: Params = q.iter().copied().collect();
    let mut inset = END_INSET_FIRST;
    while inset <= END_INSET_LAST {
        e[i] = end - dir * inset;
        if let Some(y) = inst(&e) {
            return Some(y);
        }
        inset *= 10.0;
    }
    None
}

/// Whether the stream, moving at `v` onto the target `t`, can still stop
/// before the subspace ends in its bounded parameter (its speed within the
/// stopping speed over the distance from `t` to the end it heads for).
pub(super) fn stoppable<F>(
    inst: &F,
    bound: Option<Bound>,
    t: &Target,
    v: &Vector6<f64>,
    h: f64,
    lim: &Lim,
) -> bool
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    let Some(b) = bound else { return true };
    let dir = t.delta.get(b.0).copied().unwrap_or(0.0).signum();
    if dir == 0.0 {
        return true;
    }
    let Some(at_end) = end_pose(inst, t.params, b, dir) else {
        return true;
    };
    let (dl, da) = separation(t.pose, &at_end);
    // Far from the end (farther than a stop from full speed), no check.
    let far = |d: f64, speed: f64, accel: f64| d > speed * speed / accel;
    if far(dl, lim[0], lim[2]) && far(da, lim[1], lim[3]) {
        return true;
    }
    // Within rounding of the stopping speed (a part the end does not move,
    // as the translation of a family of rotations, stops at no distance).
    linear(v).norm() <= braking(dl, lim[2], lim[4], h) + STOP_SLACK
        && angular(v).norm() <= braking(da, lim[3], lim[5], h) + STOP_SLACK
}

/// `wanted` (parameter rate `rate`; `old` the current one) with its rate in
/// the bounded parameter `b` slowed so that the target can stop before the
/// subspace ends there (at the end it meets the family's other branch, so
/// the parametrisation's speed grows without bound: slowing down near it is
/// what keeps the stream within the limits).
#[allow(clippy::too_many_arguments)]
pub(super) fn toward_end<F>(
    inst: &F,
    x: &Isometry3<f64>,
    q: &[f64],
    j: &Matrix6<f64>,
    rate: &Vector6<f64>,
    old: &Vector6<f64>,
    (i, lo, hi): Bound,
    h: f64,
    lim: &Lim,
) -> Vector6<f64>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    let dir = if rate[i] != 0.0 { rate[i] } else { old[i] }.signum();
    let wanted = j * rate;
    if rate[i] == 0.0 {
        return wanted;
    }
    let Some(at_end) = end_pose(inst, q, (i, lo, hi), dir) else {
        return wanted;
    };
    let (dl, da) = separation(x, &at_end);
    let column: Vector6<f64> = j.column(i).into_owned();
    let (jl, ja) = (linear(&column).norm(), angular(&column).norm());
    let cap = |d: f64, accel: f64, jerk: f64, norm: f64| {
        if norm > 0.0 {
            braking(d, accel, jerk, h) / norm
        } else {
            f64::INFINITY
        }
    };
    let most = cap(dl, lim[2], lim[4], jl).min(cap(da, lim[3], lim[5], ja));
    if rate[i].abs() <= most {
        return wanted;
    }
    let mut slowed = *rate;
    slowed[i] = dir * most;
    j * slowed
}

/// `wanted` (parameter rate `rate`) slowed where the subspace curves, so
/// that its curvature's acceleration at that speed (`c''⊥ ṡ²` along the
/// path `c(s) = inst(q + s r̂)` from `x = inst(q)`) takes at most
/// [`CURVING_SHARE`] of each acceleration limit, leaving the rest to change
/// the speed; and whether the path is straight there.
#[allow(clippy::too_many_arguments)]
pub(super) fn curving<F>(
    inst: &F,
    (x, q): (&Isometry3<f64>, &[f64]),
    rate: &Vector6<f64>,
    wanted: &Vector6<f64>,
    lever: f64,
    lim: &Lim,
) -> (Vector6<f64>, bool)
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    let n = q.len();
    let speed = rate.rows(0, n).norm();
    if speed == 0.0 || n == 0 {
        return (*wanted, false);
    }
    let at = |s: f64| -> Option<Vector6<f64>> {
        let e: Params = (0..n).map(|i| q[i] + rate[i] / speed * s).collect();
        inst(&e).map(|y| twist_between(x, &y))
    };
    let (Some(p), Some(m)) = (at(CURVATURE_STEP), at(-CURVATURE_STEP)) else {
        return (*wanted, false);
    };
    let c1 = (p - m) / (2.0 * CURVATURE_STEP);
    let c2 = (p + m) / (CURVATURE_STEP * CURVATURE_STEP);
    let w = weights(lever);
    let norm2 = c1.component_mul(&w).dot(&c1);
    if norm2 <= 0.0 {
        return (*wanted, false);
    }
    let normal = c2 - c1 * (c2.component_mul(&w).dot(&c1) / norm2);
    let most = |k: f64, accel: f64| {
        if k > 0.0 {
            (CURVING_SHARE * accel / k).sqrt()
        } else {
            f64::INFINITY
        }
    };
    let flat = normal.component_mul(&w).dot(&normal) <= FLAT * FLAT * norm2;
    let top = most(linear(&normal).norm(), lim[2]).min(most(angular(&normal).norm(), lim[3]));
    let slowed = if speed > top {
        wanted * (top / speed)
    } else {
        *wanted
    };
    (slowed, flat)
}

/// The size of the twist `v` in the metric of `weights` ([`weights`]).
pub(super) fn weighted_norm(v: &Vector6<f64>, w: &Vector6<f64>) -> f64 {
    v.component_mul(w).dot(v).sqrt()
}

/// The weights of a twist's parts in the least-squares metric: 1 on the
/// linear ones, `lever²` (m²/rad²) on the angular ones.
pub(super) fn weights(lever: f64) -> Vector6<f64> {
    let a = lever * lever;
    Vector6::new(1.0, 1.0, 1.0, a, a, a)
}

/// Translational and rotational distance between two poses (m, rad).
pub(super) fn separation(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

pub(super) fn linear(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

pub(super) fn angular(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// The largest ratio of the velocity `v` after `v_old` (at acceleration
/// `a_old`) over `h` to a limit (speeds, accelerations and jerks, linear
/// and angular): ≤ 1 within them all.
pub(super) fn excess(
    v: &Vector6<f64>,
    v_old: &Vector6<f64>,
    a_old: &Vector6<f64>,
    h: f64,
    lim: &Lim,
) -> f64 {
    let a = (v - v_old) / h;
    let da = a - a_old;
    [
        linear(v).norm() / lim[0],
        angular(v).norm() / lim[1],
        linear(&a).norm() / lim[2],
        angular(&a).norm() / lim[3],
        linear(&da).norm() / (lim[4] * h),
        angular(&da).norm() / (lim[5] * h),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// Steps over which a jerk-limited stream closes the last of a
/// displacement (where its stopping speed would rise faster than its
/// velocity can follow).
const SETTLE_STEPS: f64 = 8.0;

/// The scale on the displacement `d` still to go that gives the speed to
/// cover it with: the speed limit, slowed to stop at the end within the
/// acceleration and jerk limits in steps of `h` ([`braking`]), and no
/// faster than arriving in this step (in [`SETTLE_STEPS`] steps with a
/// jerk limit).
pub(super) fn reach(d: &Vector6<f64>, h: f64, lim: &Lim) -> f64 {
    let part = |dist: f64, speed: f64, accel: f64, jerk: f64| {
        let settle = if jerk.is_finite() {
            SETTLE_STEPS * h
        } else {
            h
        };
        if dist > 0.0 {
            speed.min(braking(dist, accel, jerk, h)).min(dist / settle) / dist
        } else {
            f64::INFINITY
        }
    };
    let s = part(linear(d).norm(), lim[0], lim[2], lim[4]).min(part(
        angular(d).norm(),
        lim[1],
        lim[3],
        lim[5],
    ));
    if s.is_finite() {
        s
    } else {
        1.0 / h
    }
}

/// The largest `k` in [0, 1] with `|u + k w| ≤ r` (for `u`, `w` one part
/// of a 6-vector); where even `k = 0` is outside, the `k` nearest inside.
fn largest(u: Vector3<f64>, w: Vector3<f64>, r: f64) -> f64 {
    let (ww, uw, uu) = (w.norm_squared(), u.dot(&w), u.norm_squared() - r * r);
    if ww == 0.0 || !r.is_finite() {
        return 1.0;
    }
    if uu > 0.0 {
        return (-uw / ww).clamp(0.0, 1.0);
    }
    let disc = (uw * uw - ww * uu).max(0.0);
    ((-uw + disc.sqrt()) / ww).clamp(0.0, 1.0)
}

/// The largest `k` in [0, 1] that keeps `u + k w` within `r_lin` in its
/// linear part and `r_ang` in its angular part.
fn largest_both(u: &Vector6<f64>, w: &Vector6<f64>, r_lin: f64, r_ang: f64) -> f64 {
    largest(linear(u), linear(w), r_lin).min(largest(angular(u), angular(w), r_ang))
}

/// The acceleration (m/s² or rad/s²) toward a velocity `gap` away that can
/// still turn to zero, at the jerk `jerk`, by the time the gap closes (it
/// closes `a h` this step and `a² / 2j` more while the acceleration ramps
/// down, with half a step of slack): at most `accel`, and no more than
/// closing the gap in this step.
fn approach(gap: f64, accel: f64, jerk: f64, h: f64) -> f64 {
    let by_jerk = if jerk.is_finite() {
        jerk * (-1.5 * h + (2.25 * h * h + 2.0 * gap / jerk).sqrt())
    } else {
        f64::INFINITY
    };
    accel.min(by_jerk).min(gap / h)
}

/// The velocity after `v_old` (at acceleration `a_old`) over `h` toward
/// `wanted` within the limits. `v_pred` is the velocity the stream's
/// momentum (its parameter rate kept) gives, on the subspace: on a curving
/// subspace it has turned from `v_old`, and steering from it rather than
/// from `v_old` keeps the result on the subspace's tangent. The
/// acceleration asked for heads from `v_pred` toward `wanted`, as large as
/// lets it ramp down by the time it gets there ([`approach`]; one rate for
/// both parts, the slower one's, so they stay in step), then its change
/// from `a_old` is cut to the jerk limits and the acceleration to the
/// acceleration limits (along the same change, so both parts stay in step),
/// and last the velocity to the speed limits.
pub(super) fn limited(
    wanted: &Vector6<f64>,
    (v_old, a_old): (&Vector6<f64>, &Vector6<f64>),
    v_pred: &Vector6<f64>,
    h: f64,
    lim: &Lim,
) -> Vector6<f64> {
    // The velocity aimed for, within the speed limits (one scale for both
    // parts): the acceleration ramps down as it nears it.
    let within = |part: Vector3<f64>, most: f64| {
        let n = part.norm();
        if n > most {
            most / n
        } else {
            1.0
        }
    };
    let wanted = wanted * within(linear(wanted), lim[0]).min(within(angular(wanted), lim[1]));
    let gap = wanted - v_pred;
    let rate = |g: Vector3<f64>, accel: f64, jerk: f64| {
        let n = g.norm();
        if n > 0.0 {
            approach(n, accel, jerk, h) / n
        } else {
            f64::INFINITY
        }
    };
    let r = rate(linear(&gap), lim[2], lim[4]).min(rate(angular(&gap), lim[3], lim[5]));
    let r = if r.is_finite() { r } else { 0.0 };
    let turn = (v_pred - v_old) / h;
    let change = turn + gap * r - a_old;
    let k_jerk = largest_both(&Vector6::zeros(), &change, lim[4] * h, lim[5] * h);
    let k_accel = largest_both(a_old, &change, lim[2], lim[3]);
    let a = a_old + change * k_jerk.min(k_accel);
    let v = v_old + a * h;
    // The speed limits, last: the acceleration asked for ramps down as
    // the velocity nears `wanted` (within them), so this cut is the rare one.
    let (cl, ca) = (within(linear(&v), lim[0]), within(angular(&v), lim[1]));
    Vector6::new(
        v[0] * cl,
        v[1] * cl,
        v[2] * cl,
        v[3] * ca,
        v[4] * ca,
        v[5] * ca,
    )
}
