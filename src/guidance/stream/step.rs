//! One limited step of the stream through a subspace's parameters (or
//! the pose space): at once when the target is within reach, else the
//! velocity the target asks for, slowed near the subspace's end and where
//! it curves, blended with the stream's momentum within the limits, then
//! the parameter step whose instance moves at that velocity.

use nalgebra::{Isometry3, Matrix6, Vector6};

use super::limits::{
    angular, curving, excess, limited, linear, reach, stoppable, toward_end, weighted_norm,
    weights, Bound, Lim, MotionLimits,
};
use super::{Stream, Target};
use crate::manifold::twist_between;
use crate::numeric::{bisect_below, bracket_up, golden_min, illinois, Probe};
use crate::solution::Params;

/// Step of the finite-difference Jacobian of an instance (parameter units).
const JACOBIAN_STEP: f64 = 1e-6;

/// Corrections of the parameter velocity until the instance's own velocity
/// is the limited one.
const CORRECTIONS: usize = 3;

/// Regula falsi steps on the scale of a rate whose corrections did not
/// converge.
const SCALE_ITERATIONS: usize = 40;

/// Doublings (or halvings, beyond the valid region) of that search's
/// bracket.
const BRACKET_DOUBLINGS: usize = 40;

/// A step's velocity is the limited one when it is this close to it, in
/// steps of the acceleration budget (so it exceeds no limit by more than
/// this fraction).
const CLOSE: f64 = 1e-3;

/// How much worse than missing the limited velocity an excess over a limit
/// scores.
const EXCESS_WEIGHT: f64 = 1e3;

/// Damping of the least-squares map's normal equations, relative to their
/// trace (and its floor): keeps the factorisation defined where the
/// Jacobian loses rank, far below any rate it changes otherwise.
const RATE_DAMPING: f64 = 1e-12;

/// The most the speed toward a target is raised where the linearised step
/// to it falls short of the pose's distance.
const MAX_BOOST: f64 = 1e6;

/// Within this (weighted) distance of its target the stream's speed comes
/// from the pose's distance, not the linearised step's.
const BOOST_WITHIN: f64 = 1e-4;

/// Angular weight (m per rad) of the least-squares map from a velocity to
/// parameters, when the speed limits do not give one.
const DEFAULT_LEVER: f64 = 0.25;

impl Stream {
    /// One limited step from parameters `q` (pose and velocity the
    /// stream's) toward `target` (or to rest when `None`), through `inst`:
    /// at once when that is within the limits; else the velocity the target
    /// asks for ([`Here::wanted`]), blended with the stream's momentum
    /// ([`Here::momentum`]) within the limits ([`limited`]), then the
    /// parameter step whose instance moves at it ([`Realise`]).
    pub(super) fn step<F>(
        &mut self,
        (inst, bound): (&F, Option<Bound>),
        q: &[f64],
        target: Option<Target>,
        h: f64,
        limits: &MotionLimits,
    ) where
        F: Fn(&[f64]) -> Option<Isometry3<f64>>,
    {
        let Some(x) = self.pose else { return };
        let lim = limits.effective();
        let (v_old, a_old) = (self.velocity, self.accel);
        // The whole way to the target, once: the step at once, and the
        // speed of the last of the way.
        let whole = target.as_ref().map(|t| twist_between(&x, t.pose));
        match (&target, &whole) {
            (Some(t), Some(whole)) => {
                if let Some(v) = at_once(inst, bound, t, whole, (&v_old, &a_old), h, &lim) {
                    self.pose = Some(*t.pose);
                    self.params = t.params.iter().copied().collect();
                    self.set_velocity(v, h);
                    return;
                }
            }
            _ if v_old == Vector6::zeros() && a_old == Vector6::zeros() => return,
            _ => {}
        }
        let Some(j) = jacobian(inst, &x, q) else {
            // No instance around the current parameters: stop here.
            self.velocity = Vector6::zeros();
            self.accel = Vector6::zeros();
            return;
        };
        let lever = if lim[0].is_finite() && lim[1].is_finite() {
            lim[0] / lim[1]
        } else {
            DEFAULT_LEVER
        };
        let here = Here {
            inst,
            x,
            q,
            h,
            lim,
            lever,
            map: ToParams::new(&j, q.len(), lever),
        };
        let (wanted, flat) = here.wanted(bound, &j, target.as_ref().zip(whole.as_ref()), &v_old);
        let v_pred = here.momentum(&v_old, flat);
        let v = limited(&wanted, (&v_old, &a_old), &v_pred, h, &lim);
        let mut realise = Realise {
            here: &here,
            v,
            v_old,
            a_old,
            best: None,
        };
        realise.run();
        match realise.best {
            Some((_, qn, xn, va)) => {
                self.pose = Some(xn);
                self.params = qn;
                self.set_velocity(va, h);
            }
            None => {
                self.velocity = Vector6::zeros();
                self.accel = Vector6::zeros();
            }
        }
    }

    /// The velocity after a step of `h`, and the acceleration it took.
    fn set_velocity(&mut self, v: Vector6<f64>, h: f64) {
        self.accel = (v - self.velocity) / h;
        self.velocity = v;
    }
}

/// The velocity of a step onto the target `t` (`whole` away) at once, when
/// that is within the limits and leaves the stream able to move on with its
/// target in the next step (its velocity, from this step's, within the limits: a static
/// target must be arrived at slowly enough to stop on it).
fn at_once<F>(
    inst: &F,
    bound: Option<Bound>,
    t: &Target,
    whole: &Vector6<f64>,
    (v_old, a_old): (&Vector6<f64>, &Vector6<f64>),
    h: f64,
    lim: &Lim,
) -> Option<Vector6<f64>>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    let v = whole / h;
    let a = (v - v_old) / h;
    (excess(&v, v_old, a_old, h, lim) <= 1.0
        && excess(&t.feed_forward, &v, &a, h, lim) <= 1.0
        && stoppable(inst, bound, t, &v, h, lim))
    .then_some(v)
}

/// Where a limited step starts: the instance map, the pose `x` at
/// parameters `q`, the step `h`, the limits, the angular weight and the map
/// from velocities to parameter rates there.
struct Here<'a, F> {
    inst: &'a F,
    x: Isometry3<f64>,
    q: &'a [f64],
    h: f64,
    lim: Lim,
    lever: f64,
    map: ToParams,
}

impl<F> Here<'_, F>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    /// The parameter rate whose instance velocity is nearest `v`.
    fn rate(&self, v: &Vector6<f64>) -> Vector6<f64> {
        self.map.rate(v)
    }

    /// The velocity the target asks for (the displacement to it at the
    /// speed that covers it within the limits, plus its own motion; rest
    /// without one), slowed to stop before the subspace ends in its bounded
    /// parameter and where the subspace curves; and whether it is straight
    /// here.
    fn wanted(
        &self,
        bound: Option<Bound>,
        j: &Matrix6<f64>,
        target: Option<(&Target, &Vector6<f64>)>,
        v_old: &Vector6<f64>,
    ) -> (Vector6<f64>, bool) {
        let (x, q, h, lim) = (&self.x, self.q, self.h, &self.lim);
        let wanted = match target {
            Some((t, whole)) => {
                let mut d = Vector6::zeros();
                for (i, dq) in t.delta.iter().enumerate() {
                    d += j.column(i) * *dq;
                }
                // The last of the way, the speed from the pose's own
                // distance where the linearised step falls short of it (at
                // a fold the parametrisation's speed grows without bound,
                // and its Jacobian's step would only creep there).
                let w = weights(self.lever);
                let (lin, far) = (weighted_norm(&d, &w), weighted_norm(whole, &w));
                let boost = if lin > 0.0 && far <= BOOST_WITHIN {
                    (far / lin).clamp(1.0, MAX_BOOST)
                } else {
                    1.0
                };
                t.feed_forward + d * (reach(&(d * boost), h, lim) * boost)
            }
            None => Vector6::zeros(),
        };
        let wanted = match bound {
            Some(b) => toward_end(
                self.inst,
                x,
                q,
                j,
                &self.rate(&wanted),
                &self.rate(v_old),
                b,
                h,
                lim,
            ),
            None => wanted,
        };
        curving(
            self.inst,
            (x, q),
            &self.rate(&wanted),
            &wanted,
            self.lever,
            lim,
        )
    }

    /// The velocity the stream's momentum (its parameter rate kept) gives
    /// on the subspace: its direction only (the turn of a curving subspace)
    /// at the old speed, as a parametrisation that speeds up (near a range
    /// end) must not carry the stream faster by itself. A straight path
    /// (`flat`) does not turn it.
    fn momentum(&self, v_old: &Vector6<f64>, flat: bool) -> Vector6<f64> {
        let (q, h) = (self.q, self.h);
        let momentum = self.rate(v_old);
        let ahead: Params = (0..q.len()).map(|i| q[i] + momentum[i] * h).collect();
        let w = weights(self.lever);
        let size = |v: &Vector6<f64>| weighted_norm(v, &w);
        let turned = if flat { None } else { (self.inst)(&ahead) };
        match turned {
            Some(y) if *v_old != Vector6::zeros() => {
                let turned = twist_between(&self.x, &y) / h;
                let s = size(&turned);
                if s > 0.0 {
                    turned * (size(v_old) / s)
                } else {
                    *v_old
                }
            }
            _ => *v_old,
        }
    }
}

/// The search for the parameter step whose instance moves at the limited
/// velocity `v` (after `v_old`, at acceleration `a_old`): the best
/// candidate seen, scored by how far its velocity is from `v` (in steps of
/// the acceleration or jerk budget, the smaller) and far worse for any
/// excess over a limit.
struct Realise<'h, 'a, F> {
    here: &'h Here<'a, F>,
    v: Vector6<f64>,
    v_old: Vector6<f64>,
    a_old: Vector6<f64>,
    best: Option<Candidate>,
}

impl<F> Realise<'_, '_, F>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    /// Corrections of the rate first; where the parametrisation bends too
    /// fast for them, the scale of the first rate that reaches the limited
    /// speed, and failing that the feasible scale nearest it.
    fn run(&mut self) {
        let first = self.corrections();
        if self.done() || self.v == Vector6::zeros() {
            return;
        }
        let hi = self.match_speed(&first);
        if !self.feasible() {
            self.feasible_scale(&first, hi);
        }
    }

    /// The candidate at `rate` times `scale` (kept when it is the best so
    /// far): its velocity and score.
    fn consider(&mut self, rate: &Vector6<f64>, scale: f64) -> Option<(Vector6<f64>, f64)> {
        let Here { x, q, h, lim, .. } = self.here;
        let qn: Params = (0..q.len()).map(|i| q[i] + rate[i] * h * scale).collect();
        let xn = (self.here.inst)(&qn)?;
        let va = twist_between(x, &xn) / *h;
        let over = (excess(&va, &self.v_old, &self.a_old, *h, lim) - 1.0).max(0.0);
        let d = va - self.v;
        let budget = |accel: f64, jerk: f64| (accel * h).min(jerk * h * h);
        let miss = (linear(&d).norm() / budget(lim[2], lim[4]))
            .max(angular(&d).norm() / budget(lim[3], lim[5]));
        let score = over * EXCESS_WEIGHT + miss;
        if self.best.as_ref().is_none_or(|b| score < b.0) {
            self.best = Some((score, qn, xn, va));
        }
        Some((va, score))
    }

    /// The best candidate moves at the limited velocity.
    fn done(&self) -> bool {
        self.best.as_ref().is_some_and(|b| b.0 <= CLOSE)
    }

    /// The best candidate exceeds no limit (by more than [`CLOSE`]).
    fn feasible(&self) -> bool {
        self.best
            .as_ref()
            .is_some_and(|b| b.0 <= CLOSE * EXCESS_WEIGHT)
    }

    /// Up to [`CORRECTIONS`] corrections of the rate by the velocity it
    /// misses by, while they improve: the first rate.
    fn corrections(&mut self) -> Vector6<f64> {
        let mut rate = self.here.rate(&self.v);
        let first = rate;
        let mut last = f64::INFINITY;
        for _ in 0..CORRECTIONS {
            let Some((va, score)) = self.consider(&rate, 1.0) else {
                break;
            };
            if self.done() || score >= last {
                break;
            }
            last = score;
            rate -= self.here.rate(&(va - self.v));
        }
        first
    }

    /// Where the parametrisation bends fast (near a range end, where the
    /// speed of a parameter step grows without bound) the corrections
    /// overshoot: the scale of the `first` rate whose velocity reaches the
    /// limited one along it instead (the speed grows with the scale),
    /// bracketed by doubling, then by regula falsi (Illinois). The
    /// bracket's upper end.
    fn match_speed(&mut self, first: &Vector6<f64>) -> f64 {
        let along = self.v.normalize();
        let mut gap = Gap {
            search: self,
            rate: *first,
            along,
        };
        let speed = gap.search.v.norm();
        let ((lo, f_lo), (hi, f_hi)) = bracket_up(&mut gap, (0.0, -speed), 1.0, BRACKET_DOUBLINGS);
        match f_hi.filter(|g| *g >= 0.0) {
            Some(f_hi) => illinois(&mut gap, (lo, f_lo), (hi, f_hi), SCALE_ITERATIONS).1,
            None => hi,
        }
    }

    /// The scale that matches the limited velocity still exceeds a limit
    /// (the path turns within the step): the feasible scale of `first`
    /// nearest it. The excess is V-shaped in the scale: its least by golden
    /// section, then the limit's crossing between that and `hi` by
    /// bisection.
    fn feasible_scale(&mut self, first: &Vector6<f64>, hi: f64) {
        let mut over = Over {
            search: self,
            rate: *first,
        };
        let (inside, least) = golden_min(&mut over, 0.0, 2.0 * hi, 1.0, SCALE_ITERATIONS);
        if least <= 1.0 {
            bisect_below(&mut over, inside, hi, 1.0, SCALE_ITERATIONS);
        }
    }
}

/// A scale's velocity along the limited one minus its speed (the
/// candidates it meets are kept).
struct Gap<'s, 'h, 'a, F> {
    search: &'s mut Realise<'h, 'a, F>,
    rate: Vector6<f64>,
    along: Vector6<f64>,
}

impl<F> Probe for Gap<'_, '_, '_, F>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    fn at(&mut self, scale: f64) -> Option<f64> {
        let (va, _) = self.search.consider(&self.rate, scale)?;
        Some(va.dot(&self.along) - self.search.v.norm())
    }

    fn satisfied(&self) -> bool {
        self.search.done()
    }
}

/// A scale's excess over the limits (infinite where it has no instance;
/// the candidates it meets are kept).
struct Over<'s, 'h, 'a, F> {
    search: &'s mut Realise<'h, 'a, F>,
    rate: Vector6<f64>,
}

impl<F> Probe for Over<'_, '_, '_, F>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    fn at(&mut self, scale: f64) -> Option<f64> {
        let (v_old, a_old) = (self.search.v_old, self.search.a_old);
        let (h, lim) = (self.search.here.h, self.search.here.lim);
        let found = self.search.consider(&self.rate, scale);
        Some(found.map_or(f64::INFINITY, |(va, _)| {
            excess(&va, &v_old, &a_old, h, &lim)
        }))
    }
}

/// A candidate step: its score, parameters, pose and velocity.
type Candidate = (f64, Params, Isometry3<f64>, Vector6<f64>);

/// The Jacobian (6 × n, padded with zero columns) of `inst` at `q` (pose
/// `x`), by forward differences (backward where forward leaves the valid
/// region).
fn jacobian<F>(inst: &F, x: &Isometry3<f64>, q: &[f64]) -> Option<Matrix6<f64>>
where
    F: Fn(&[f64]) -> Option<Isometry3<f64>>,
{
    let mut j = Matrix6::zeros();
    let mut e: Params = q.iter().copied().collect();
    for i in 0..q.len() {
        let mut column = None;
        for step in [JACOBIAN_STEP, -JACOBIAN_STEP] {
            e[i] = q[i] + step;
            if let Some(y) = inst(&e) {
                column = Some(twist_between(x, &y) / step);
                break;
            }
        }
        e[i] = q[i];
        j.set_column(i, &column?);
    }
    Some(j)
}

/// The map from a velocity to the parameter rate (first `n` entries) whose
/// instance velocity is nearest it (weighted least squares: angular parts
/// weighted by `lever` m/rad; damped where the Jacobian loses rank),
/// factored once per step.
struct ToParams {
    /// `W J`, its rows weighted.
    jw: Matrix6<f64>,
    /// Cholesky factor of `Jᵀ W J` (padded with the identity past `n`).
    factor: Option<nalgebra::Cholesky<f64, nalgebra::U6>>,
    n: usize,
}

impl ToParams {
    fn new(j: &Matrix6<f64>, n: usize, lever: f64) -> Self {
        let w = weights(lever);
        let jw = Matrix6::from_fn(|r, c| j[(r, c)] * w[r]);
        let mut a = j.transpose() * jw;
        let damping = RATE_DAMPING * a.trace().max(RATE_DAMPING);
        for i in 0..6 {
            if i < n {
                a[(i, i)] += damping;
            } else {
                a[(i, i)] = 1.0;
            }
        }
        ToParams {
            jw,
            factor: a.cholesky(),
            n,
        }
    }

    fn rate(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let mut rhs = self.jw.transpose() * v;
        for i in self.n..6 {
            rhs[i] = 0.0;
        }
        match &self.factor {
            Some(c) => c.solve(&rhs),
            None => Vector6::zeros(),
        }
    }
}
