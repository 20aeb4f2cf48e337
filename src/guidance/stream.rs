//! The published target stream (issue #16): what the slave arm is told to
//! go to, every tick. It follows the projected target (the law's nearest
//! pose on the subspace) within speed and acceleration limits, and it moves
//! *along* the subspace: its state is a point of the subspace's
//! parameters, each step a change of those parameters, each published pose
//! an instance of them, so every target satisfies the task.
//!
//! Rules (docs/guidance.md, "Slave-safe targets"):
//! - **Tracking.** Each step the stream moves its parameters toward the
//!   projection's, along the shortest parameter step (angles over a whole
//!   turn wrap; a free rotation takes the equivalent rotation vector
//!   nearest): at once when that stays within the limits, else with the
//!   limited velocity mapped into the parameters through the instance's
//!   Jacobian (corrected until the instance's own velocity obeys the
//!   limits). Where the tracked nearest point jumps (a fold of the
//!   subspace over the master's motion, a singular point of its
//!   parametrisation), the stream travels the family to it.
//! - **A new subspace** (a new task, branch or re-solve): the stream's pose
//!   is projected onto it. Within `join_distance` and `join_angle` of it,
//!   the stream *joins*: it moves to that nearest pose within the limits
//!   (the one stretch off the subspace, state `joining`), then tracks.
//!   Farther, it is *disconnected*: it stops within the limits, the wrench
//!   is zero, and it joins only after the operator re-engages (clutch
//!   released and engaged again, or guidance disabled and enabled).
//! - **Held** (master stale, clutch released, aligning, disabled,
//!   disconnected): the stream stops within the acceleration limits (along
//!   the subspace when it is tracking one).
//! - **Time.** The stream advances by the time between master samples
//!   while following them (the published stamp is the sample's), by the
//!   tick period when held without samples; after a gap longer than
//!   [`super::MAX_SAMPLE_INTERVAL`] its velocity restarts from zero (the
//!   arm held the last target meanwhile).
//!
//! No heap allocation.

use nalgebra::{Isometry3, Matrix6, Vector3, Vector6};

use super::{since, Since};
use crate::manifold::{moved, twist_between};
use crate::solution::{Params, Solution};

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
}

impl MotionLimits {
    /// No limits: the stream is the projection.
    pub const NONE: MotionLimits = MotionLimits {
        linear_speed: 0.0,
        angular_speed: 0.0,
        linear_accel: 0.0,
        angular_accel: 0.0,
    };

    /// Each limit as a positive number or infinity.
    fn effective(&self) -> [f64; 4] {
        [
            self.linear_speed,
            self.angular_speed,
            self.linear_accel,
            self.angular_accel,
        ]
        .map(|x| if x > 0.0 { x } else { f64::INFINITY })
    }
}

impl Default for MotionLimits {
    /// A cobot's Cartesian limits for a hand-guided task: 0.25 m/s, 1 rad/s,
    /// 2.5 m/s², 10 rad/s² (the same 0.1 s to full speed, linear and
    /// angular).
    fn default() -> Self {
        MotionLimits {
            linear_speed: 0.25,
            angular_speed: 1.0,
            linear_accel: 2.5,
            angular_accel: 10.0,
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

/// Where the stream is with respect to the subspace.
#[derive(Debug, Clone, Default)]
enum Mode {
    /// The subspace changed (or the stream has none yet): join it at the
    /// next guiding step; `forced` after the operator re-engaged (joins
    /// whatever the distance).
    #[default]
    Rejoin,
    /// Forced rejoin, after a re-engagement.
    RejoinForced,
    /// On the subspace, at `Stream::params`.
    Tracking,
    /// Moving off the subspace to its pose `to` (parameters `params`).
    Joining { to: Isometry3<f64>, params: Params },
    /// Too far from the new subspace: stopped, waiting for the operator to
    /// re-engage; the distance and angle to its nearest pose.
    Disconnected { distance: f64, angle: f64 },
}

/// The stream's memory.
#[derive(Debug, Clone, Default)]
pub struct Stream {
    /// The last published target (tool frame, task frame).
    pose: Option<Isometry3<f64>>,
    /// Its parameters on the subspace (while tracking).
    params: Params,
    /// Its velocity (linear, then angular; task frame; per second).
    velocity: Vector6<f64>,
    /// Its time (s, the master samples' clock).
    clock: f64,
    mode: Mode,
    /// The projected target at the last step (for its velocity), while
    /// tracking.
    goal_prev: Option<Isometry3<f64>>,
    /// Time since the last new master sample (s).
    waiting: f64,
    /// The last master sample's time seen (a new one has another).
    last_seen: f64,
}

/// What one step of the stream gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamOut {
    /// The target to publish.
    pub pose: Isometry3<f64>,
    /// Its time minus the master sample's (s): 0 when it follows a sample.
    pub delay: f64,
    /// Joining a new subspace (off it, moving to it).
    pub joining: bool,
    /// Distance (m) and angle (rad) to the projected target, or (when
    /// disconnected) to the new subspace's nearest pose.
    pub lag: (f64, f64),
}

/// A step's timing: the master sample's time, the time since the previous
/// step, the loop period.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    /// The master sample's time (s).
    pub sample_time: f64,
    /// Time since the previous step (s).
    pub dt: f64,
    /// Loop period (s), the step after a gap.
    pub period: f64,
}

/// Step of the finite-difference Jacobian of an instance (parameter units).
const JACOBIAN_STEP: f64 = 1e-6;

/// Master samples that pause for this many loop periods while the stream
/// moves: it stops within the limits meanwhile.
const PAUSE_PERIODS: f64 = 3.0;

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

/// A stream this close (m, rad) to the pose it joins has joined.
const JOINED: f64 = 1e-9;

/// Angular weight (m per rad) of the least-squares map from a velocity to
/// parameters, when the speed limits do not give one.
const DEFAULT_LEVER: f64 = 0.25;

impl Stream {
    /// The subspace changed: join it at the next guiding step.
    pub fn rejoin(&mut self) {
        if !matches!(self.mode, Mode::RejoinForced) {
            self.mode = Mode::Rejoin;
        }
        self.goal_prev = None;
    }

    /// No target is published (no task, no solution): the arm holds the
    /// last one, so the stream restarts from rest, and joins what comes.
    pub fn stop(&mut self) {
        self.velocity = Vector6::zeros();
        self.rejoin();
    }

    /// The operator re-engaged (clutch, enable): a disconnected stream may
    /// join again.
    pub fn consent(&mut self) {
        if matches!(self.mode, Mode::Disconnected { .. }) {
            self.mode = Mode::RejoinForced;
        }
    }

    /// The next subspace is joined however far it is (the operator asked
    /// for it): as [`Self::consent`] given in advance.
    pub fn rejoin_forced(&mut self) {
        self.rejoin();
        self.mode = Mode::RejoinForced;
    }

    /// Disconnected from the subspace (too far to join it unasked).
    pub fn disconnected(&self) -> bool {
        matches!(self.mode, Mode::Disconnected { .. })
    }

    /// The last published target.
    pub fn pose(&self) -> Option<&Isometry3<f64>> {
        self.pose.as_ref()
    }

    /// The parameters a projection onto the subspace should be warm-started
    /// from when it has no track of its own (after a new subspace): the
    /// stream's own, tracking or joining.
    pub fn hint(&self) -> Option<&[f64]> {
        match &self.mode {
            Mode::Tracking if self.pose.is_some() => Some(&self.params),
            Mode::Joining { params, .. } => Some(params),
            _ => None,
        }
    }

    /// After a new subspace `sub`: the stream's pose projected onto it, and
    /// the stream tracking it (on it already), joining it (near, or the
    /// operator re-engaged) or disconnected (too far). Tool frame = mobile
    /// frame · `from_mobile`.
    pub fn settle(&mut self, sub: &Solution, from_mobile: &Isometry3<f64>, join: &JoinLimits) {
        let (Some(x), Mode::Rejoin | Mode::RejoinForced) = (self.pose, &self.mode) else {
            return;
        };
        let forced = matches!(self.mode, Mode::RejoinForced);
        self.goal_prev = None;
        self.mode = match sub.project(&(x * from_mobile.inverse()), None) {
            Some((q, m)) => {
                let to = m * from_mobile;
                let (dl, da) = separation(&x, &to);
                if dl <= JOINED && da <= JOINED {
                    self.params = q;
                    Mode::Tracking
                } else if forced || (dl <= join.distance && da <= join.angle) {
                    Mode::Joining { to, params: q }
                } else {
                    Mode::Disconnected {
                        distance: dl,
                        angle: da,
                    }
                }
            }
            None => Mode::Disconnected {
                distance: f64::INFINITY,
                angle: f64::INFINITY,
            },
        };
    }

    /// One step toward the projected target `goal` (parameters `goal_params`
    /// on `sub`, the subspace [`Self::settle`] saw), within `limits`.
    pub fn follow(
        &mut self,
        sub: &Solution,
        goal: &Isometry3<f64>,
        goal_params: &[f64],
        from_mobile: &Isometry3<f64>,
        clock: Clock,
        limits: &MotionLimits,
    ) -> StreamOut {
        if self.pose.is_none() {
            // The first target: where the projection is, at rest.
            self.start(goal, goal_params, clock.sample_time);
            return self.out(goal, clock);
        }
        let Some(h) = self.advance_clock(clock) else {
            return self.out(goal, clock);
        };
        if self.waiting > 0.0 {
            // Samples paused: the stream stops meanwhile.
            self.goal_prev = None;
            self.brake(Some(sub), from_mobile, h, limits);
            return self.out(goal, clock);
        }
        match self.mode.clone() {
            Mode::Tracking => {
                let delta = sub.param_step(&self.params, goal_params);
                let ff = match self.goal_prev {
                    Some(g) => twist_between(&g, goal) / h,
                    None => Vector6::zeros(),
                };
                self.goal_prev = Some(*goal);
                let target = Target {
                    delta: &delta,
                    pose: goal,
                    params: goal_params,
                    feed_forward: ff,
                };
                self.step_along(sub, from_mobile, Some(target), h, limits);
            }
            Mode::Joining { to, params } => {
                if self.step_in_space(Some(&to), h, limits) {
                    self.pose = Some(to);
                    self.params = params;
                    self.mode = Mode::Tracking;
                }
            }
            // Settled before (and a disconnected stream is held).
            Mode::Disconnected { .. } | Mode::Rejoin | Mode::RejoinForced => {}
        }
        self.out(goal, clock)
    }

    /// A held step (stale, clutch released, aligning, disabled): the stream
    /// stops within the limits, along `sub` when it is tracking it. `None`
    /// when there is no target yet.
    pub fn hold(
        &mut self,
        sub: Option<&Solution>,
        from_mobile: &Isometry3<f64>,
        clock: Clock,
        limits: &MotionLimits,
    ) -> Option<StreamOut> {
        self.pose?;
        self.goal_prev = None;
        if let Some(h) = self.advance_clock(clock) {
            self.brake(sub, from_mobile, h, limits);
        }
        let pose = self.pose?;
        let lag = match self.mode {
            Mode::Disconnected { distance, angle } => (distance, angle),
            _ => (0.0, 0.0),
        };
        Some(StreamOut {
            pose,
            delay: self.clock - clock.sample_time,
            joining: false,
            lag,
        })
    }

    /// One step of `h` toward rest (along `sub` while tracking it).
    fn brake(
        &mut self,
        sub: Option<&Solution>,
        from_mobile: &Isometry3<f64>,
        h: f64,
        limits: &MotionLimits,
    ) {
        if self.velocity == Vector6::zeros() {
            return;
        }
        match (sub, &self.mode) {
            (Some(sub), Mode::Tracking) => self.step_along(sub, from_mobile, None, h, limits),
            _ => {
                self.step_in_space(None, h, limits);
            }
        }
    }

    /// A step along the subspace `sub` (tool frame = mobile frame ·
    /// `from_mobile`) through its parameters, toward `target` or to rest:
    /// its instances on the piece nearest the current target.
    fn step_along(
        &mut self,
        sub: &Solution,
        from_mobile: &Isometry3<f64>,
        target: Option<Target>,
        h: f64,
        limits: &MotionLimits,
    ) {
        let Some(x) = self.pose else { return };
        let near = (x * from_mobile.inverse()).translation.vector;
        let inst = |q: &[f64]| sub.instance_near(q, &near).map(|m| m * from_mobile);
        let q = self.params.clone();
        self.step((&inst, sub.bounded_param(&q)), &q, target, h, limits);
    }

    fn start(&mut self, goal: &Isometry3<f64>, params: &[f64], time: f64) {
        self.pose = Some(*goal);
        self.params = params.iter().copied().collect();
        self.velocity = Vector6::zeros();
        self.clock = time;
        self.last_seen = time;
        self.mode = Mode::Tracking;
        self.goal_prev = Some(*goal);
    }

    /// The time this step advances the stream by (`None`: not at all), the
    /// clock moved on: to a new master sample's time; or, when samples
    /// paused for more than [`PAUSE_PERIODS`] loop periods, by the tick
    /// (the stream then stops, within the limits). After a gap the
    /// velocity restarts from zero (the arm held the last target). A new
    /// sample ends a pause (if its time is behind the clock the pause ran
    /// ahead of, the stream waits for the samples to catch up).
    fn advance_clock(&mut self, clock: Clock) -> Option<f64> {
        // A new master sample (whatever its time) ends a pause: the clock
        // no longer runs on the ticks, and the samples catch up with it.
        let new = clock.sample_time.to_bits() != self.last_seen.to_bits();
        self.last_seen = clock.sample_time;
        if new {
            self.waiting = 0.0;
        }
        match since(self.clock, clock.sample_time) {
            Since::Interval(h) => {
                self.clock = clock.sample_time;
                Some(h)
            }
            Since::Gap if clock.sample_time > self.clock => {
                self.restart(clock.sample_time);
                Some(clock.period.max(super::MIN_SAMPLE_INTERVAL))
            }
            _ if new && clock.sample_time < self.clock - super::MAX_SAMPLE_INTERVAL => {
                // The samples' clock jumped back (a restarted master, a
                // stamp from another clock): restart from rest on it.
                self.restart(clock.sample_time);
                Some(clock.period.max(super::MIN_SAMPLE_INTERVAL))
            }
            _ if new => None,
            _ => {
                self.waiting += clock.dt;
                if self.waiting > PAUSE_PERIODS * clock.period && clock.dt > 0.0 {
                    self.clock += clock.dt;
                    Some(clock.dt)
                } else {
                    None
                }
            }
        }
    }

    /// The stream's clock set to `time`, its velocity to rest.
    fn restart(&mut self, time: f64) {
        self.clock = time;
        self.waiting = 0.0;
        self.velocity = Vector6::zeros();
        self.goal_prev = None;
    }

    /// The output at this step, its lag measured to `goal`.
    fn out(&self, goal: &Isometry3<f64>, clock: Clock) -> StreamOut {
        let pose = self.pose.unwrap_or(*goal);
        StreamOut {
            pose,
            delay: self.clock - clock.sample_time,
            joining: matches!(self.mode, Mode::Joining { .. }),
            lag: separation(&pose, goal),
        }
    }

    /// A step in the pose space itself (joining `to`, or stopping when
    /// `None`): the chart at the current pose whose parameters are a twist.
    /// Whether it arrived at `to`.
    fn step_in_space(
        &mut self,
        to: Option<&Isometry3<f64>>,
        h: f64,
        limits: &MotionLimits,
    ) -> bool {
        let Some(x) = self.pose else { return false };
        let inst = |d: &[f64]| Some(moved(&x, &Vector6::from_column_slice(d)));
        let zero = [0.0; 6];
        let delta: Params = match to {
            Some(to) => twist_between(&x, to).iter().copied().collect(),
            None => zero.iter().copied().collect(),
        };
        let params: Params = delta.clone();
        let target = to.map(|pose| Target {
            delta: &delta,
            pose,
            params: &params,
            feed_forward: Vector6::zeros(),
        });
        self.step((&inst, None), &zero, target, h, limits);
        let arrived = to.is_some_and(|to| {
            let (dl, da) = separation(&self.pose.unwrap_or(x), to);
            dl <= JOINED && da <= JOINED
        });
        if to.is_none() {
            self.params.clear();
        }
        arrived
    }

    /// One limited step from parameters `q` (pose and velocity the
    /// stream's) toward `target` (or to rest when `None`), through `inst`.
    fn step<F>(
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
        let v_old = self.velocity;
        if let Some(t) = &target {
            // At once, when that is within the limits, and leaves the
            // stream moving with its target within one step's acceleration
            // (so that it can stay with it: a static target must be
            // arrived at slowly enough to stop on it).
            let v = twist_between(&x, t.pose) / h;
            if excess(&v, &v_old, h, &lim) <= 1.0
                && excess(&v, &t.feed_forward, h, &lim) <= 1.0
                && stoppable(inst, bound, t, &v, h, &lim)
            {
                self.pose = Some(*t.pose);
                self.params = t.params.iter().copied().collect();
                self.velocity = v;
                return;
            }
        } else if v_old == Vector6::zeros() {
            return;
        }
        let n = q.len();
        let Some(j) = jacobian(inst, &x, q) else {
            // No instance around the current parameters: stop here.
            self.velocity = Vector6::zeros();
            return;
        };
        let lever = if lim[0].is_finite() && lim[1].is_finite() {
            lim[0] / lim[1]
        } else {
            DEFAULT_LEVER
        };
        let wanted = match &target {
            Some(t) => {
                let mut d = Vector6::zeros();
                for (i, dq) in t.delta.iter().enumerate() {
                    d += j.column(i) * *dq;
                }
                t.feed_forward + d * reach(&d, h, &lim)
            }
            None => Vector6::zeros(),
        };
        let map = ToParams::new(&j, n, lever);
        let pinv = |w: &Vector6<f64>| map.rate(w);
        let wanted = match bound {
            Some(b) => toward_end(inst, &x, q, &j, &pinv(&wanted), &pinv(&v_old), b, h, &lim),
            None => wanted,
        };
        let (wanted, flat) = curving(inst, (&x, q), &pinv(&wanted), &wanted, lever, &lim);
        // The momentum: the current parameter rate kept, on the subspace.
        let momentum = pinv(&v_old);
        let ahead: Params = (0..n).map(|i| q[i] + momentum[i] * h).collect();
        // Its direction only (the turn of a curving subspace): at the old
        // speed, as a parametrisation that speeds up (near a range end)
        // must not carry the stream faster by itself. A straight path does
        // not turn it.
        let w = weights(lever);
        let size = |v: &Vector6<f64>| v.component_mul(&w).dot(v).sqrt();
        let turned = if flat { None } else { inst(&ahead) };
        let v_pred = match turned {
            Some(y) if v_old != Vector6::zeros() => {
                let turned = twist_between(&x, &y) / h;
                let s = size(&turned);
                if s > 0.0 {
                    turned * (size(&v_old) / s)
                } else {
                    v_old
                }
            }
            _ => v_old,
        };
        let v = limited(&wanted, &v_old, &v_pred, h, &lim);
        let mut rate = pinv(&v);
        // A candidate's score: how far its velocity is from the limited one
        // (in steps of the acceleration budget), and far worse for any
        // excess over a limit.
        let miss = |va: &Vector6<f64>| {
            let d = va - v;
            (linear(&d).norm() / (lim[2] * h)).max(angular(&d).norm() / (lim[3] * h))
        };
        let mut best: Option<Candidate> = None;
        let consider = |rate: &Vector6<f64>, scale: f64, best: &mut Option<Candidate>| {
            let qn: Params = (0..n).map(|i| q[i] + rate[i] * h * scale).collect();
            let xn = inst(&qn)?;
            let va = twist_between(&x, &xn) / h;
            let over = (excess(&va, &v_old, h, &lim) - 1.0).max(0.0);
            let score = over * EXCESS_WEIGHT + miss(&va);
            if best.as_ref().is_none_or(|b| score < b.0) {
                *best = Some((score, qn, xn, va));
            }
            Some((va, score))
        };
        let done = |best: &Option<Candidate>| best.as_ref().is_some_and(|b| b.0 <= CLOSE);
        let first = rate;
        let mut last = f64::INFINITY;
        for _ in 0..CORRECTIONS {
            let Some((va, score)) = consider(&rate, 1.0, &mut best) else {
                break;
            };
            if done(&best) || score >= last {
                break;
            }
            last = score;
            rate -= pinv(&(va - v));
        }
        if !done(&best) && v != Vector6::zeros() {
            // Where the parametrisation bends fast (near a range end, where
            // the speed of a parameter step grows without bound) the
            // corrections overshoot: the scale of the first rate whose
            // velocity reaches the limited one along it instead (the
            // speed grows with the scale), bracketed by doubling, then by
            // regula falsi (Illinois).
            let along = v.normalize();
            let gap = |sc: f64, best: &mut Option<Candidate>| {
                consider(&first, sc, best).map(|(va, _)| va.dot(&along) - v.norm())
            };
            let (mut lo, mut glo) = (0.0, -v.norm());
            let (mut hi, mut ghi) = (1.0, gap(1.0, &mut best));
            for _ in 0..BRACKET_DOUBLINGS {
                match ghi {
                    Some(g) if g >= 0.0 => break,
                    Some(g) => {
                        (lo, glo) = (hi, g);
                        hi *= 2.0;
                    }
                    // Beyond the valid region: back toward the last valid.
                    None => hi = 0.5 * (lo + hi),
                }
                ghi = gap(hi, &mut best);
            }
            if let Some(mut g_hi) = ghi.filter(|g| *g >= 0.0) {
                let (mut side, mut g_lo) = (0, glo);
                for _ in 0..SCALE_ITERATIONS {
                    if done(&best) {
                        break;
                    }
                    let mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
                    let Some(g) = gap(mid, &mut best) else { break };
                    if g < 0.0 {
                        (lo, g_lo) = (mid, g);
                        if side == -1 {
                            g_hi *= 0.5;
                        }
                        side = -1;
                    } else {
                        (hi, g_hi) = (mid, g);
                        if side == 1 {
                            g_lo *= 0.5;
                        }
                        side = 1;
                    }
                }
            }
            let feasible = |best: &Option<Candidate>| {
                best.as_ref().is_some_and(|b| b.0 <= CLOSE * EXCESS_WEIGHT)
            };
            if !feasible(&best) {
                // The scale that matches the limited velocity still exceeds a
                // limit (the path turns within the step): the feasible scale
                // nearest it along the same direction. The excess is
                // V-shaped in the scale: its least by golden section, then
                // the limit's crossing between that and `hi` by bisection.
                let excess_at = |sc: f64, best: &mut Option<Candidate>| {
                    consider(&first, sc, best)
                        .map_or(f64::INFINITY, |(va, _)| excess(&va, &v_old, h, &lim))
                };
                let g = crate::numeric::GOLDEN;
                let (mut a, mut b) = (0.0, 2.0 * hi);
                let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
                let (mut fc, mut fd) = (excess_at(c, &mut best), excess_at(d, &mut best));
                for _ in 0..SCALE_ITERATIONS {
                    if fc <= 1.0 || fd <= 1.0 {
                        break;
                    }
                    if fc <= fd {
                        (b, d, fd) = (d, c, fc);
                        c = b - g * (b - a);
                        fc = excess_at(c, &mut best);
                    } else {
                        (a, c, fc) = (c, d, fd);
                        d = a + g * (b - a);
                        fd = excess_at(d, &mut best);
                    }
                }
                let inside = if fc <= fd { c } else { d };
                if fc.min(fd) <= 1.0 {
                    let (mut lo, mut up) = (inside, hi);
                    for _ in 0..SCALE_ITERATIONS {
                        let mid = 0.5 * (lo + up);
                        if excess_at(mid, &mut best) <= 1.0 {
                            lo = mid;
                        } else {
                            up = mid;
                        }
                    }
                }
            }
        }
        match best {
            Some((_, qn, xn, va)) => {
                self.pose = Some(xn);
                self.params = qn;
                self.velocity = va;
            }
            None => self.velocity = Vector6::zeros(),
        }
    }
}

/// A candidate step: its score, parameters, pose and velocity.
type Candidate = (f64, Params, Isometry3<f64>, Vector6<f64>);

/// Where a step heads: the parameter step `delta` to the pose `pose`
/// (parameters `params`), which moves at `feed_forward`.
struct Target<'a> {
    delta: &'a [f64],
    pose: &'a Isometry3<f64>,
    params: &'a [f64],
    feed_forward: Vector6<f64>,
}

/// A parameter `(i, lo, hi)` whose range ends the subspace.
type Bound = (usize, f64, f64);

/// The stopping speed over `dist` within the acceleration `accel` in steps
/// of `h` (at `n a h` with `n` steps to go, which cover `a h² n (n + 1) /
/// 2`).
fn braking(dist: f64, accel: f64, h: f64) -> f64 {
    let ah = accel * h;
    if ah.is_finite() {
        0.5 * ah * ((1.0 + 8.0 * dist / (ah * h)).sqrt() - 1.0)
    } else {
        f64::INFINITY
    }
}

/// The pose at the end of the bounded parameter's range in direction `dir`
/// (the other parameters as in `q`), inset where the end itself rounds out
/// of the valid region.
fn end_pose<F>(inst: &F, q: &[f64], (i, lo, hi): Bound, dir: f64) -> Option<Isometry3<f64>>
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
fn stoppable<F>(
    inst: &F,
    bound: Option<Bound>,
    t: &Target,
    v: &Vector6<f64>,
    h: f64,
    lim: &[f64; 4],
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
    linear(v).norm() <= braking(dl, lim[2], h) && angular(v).norm() <= braking(da, lim[3], h)
}

/// `wanted` (parameter rate `rate`; `old` the current one) with its rate in
/// the bounded parameter `b` slowed so that the target can stop before the
/// subspace ends there (at the end it meets the family's other branch, so
/// the parametrisation's speed grows without bound: slowing down near it is
/// what keeps the stream within the limits).
#[allow(clippy::too_many_arguments)]
fn toward_end<F>(
    inst: &F,
    x: &Isometry3<f64>,
    q: &[f64],
    j: &Matrix6<f64>,
    rate: &Vector6<f64>,
    old: &Vector6<f64>,
    (i, lo, hi): Bound,
    h: f64,
    lim: &[f64; 4],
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
    let cap = |d: f64, accel: f64, norm: f64| {
        if norm > 0.0 {
            braking(d, accel, h) / norm
        } else {
            f64::INFINITY
        }
    };
    let most = cap(dl, lim[2], jl).min(cap(da, lim[3], ja));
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
fn curving<F>(
    inst: &F,
    (x, q): (&Isometry3<f64>, &[f64]),
    rate: &Vector6<f64>,
    wanted: &Vector6<f64>,
    lever: f64,
    lim: &[f64; 4],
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

/// The weights of a twist's parts in the least-squares metric: 1 on the
/// linear ones, `lever²` (m²/rad²) on the angular ones.
fn weights(lever: f64) -> Vector6<f64> {
    let a = lever * lever;
    Vector6::new(1.0, 1.0, 1.0, a, a, a)
}

/// Translational and rotational distance between two poses (m, rad).
fn separation(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

fn linear(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn angular(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// The largest ratio of the velocity `v` after `v_old` over `h` to a limit
/// (speeds and accelerations, linear and angular): ≤ 1 within them all.
fn excess(v: &Vector6<f64>, v_old: &Vector6<f64>, h: f64, lim: &[f64; 4]) -> f64 {
    let dv = v - v_old;
    [
        linear(v).norm() / lim[0],
        angular(v).norm() / lim[1],
        linear(&dv).norm() / (lim[2] * h),
        angular(&dv).norm() / (lim[3] * h),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// The scale on the displacement `d` still to go that gives the speed to
/// cover it with: the speed limit, slowed to stop at the end within the
/// acceleration limit in steps of `h` ([`braking`]), and no faster than
/// arriving in this step.
fn reach(d: &Vector6<f64>, h: f64, lim: &[f64; 4]) -> f64 {
    let part = |dist: f64, speed: f64, accel: f64| {
        if dist > 0.0 {
            speed.min(braking(dist, accel, h)).min(dist / h) / dist
        } else {
            f64::INFINITY
        }
    };
    let s = part(linear(d).norm(), lim[0], lim[2]).min(part(angular(d).norm(), lim[1], lim[3]));
    if s.is_finite() {
        s
    } else {
        1.0 / h
    }
}

/// The velocity after `v_old` over `h` nearest `wanted` within the limits:
/// `v_pred + k (wanted − v_pred)` with the largest `k` in [0, 1] that keeps
/// the change from `v_old` within the acceleration limits and the speeds
/// within the speed limits. `v_pred` is the velocity the stream's momentum
/// (its parameter rate kept) gives, on the subspace: on a curving subspace
/// it has turned from `v_old`, and blending from it rather than from
/// `v_old` keeps the result on the subspace's tangent (the turn is not
/// scaled away).
fn limited(
    wanted: &Vector6<f64>,
    v_old: &Vector6<f64>,
    v_pred: &Vector6<f64>,
    h: f64,
    lim: &[f64; 4],
) -> Vector6<f64> {
    let w = wanted - v_pred;
    let c = v_pred - v_old;
    // The largest k in [0, 1] with |u + k w| ≤ r (for u, w one part of each
    // 6-vector); where even k = 0 is outside, the k nearest inside.
    let largest = |u: Vector3<f64>, w: Vector3<f64>, r: f64| -> f64 {
        let (ww, uw, uu) = (w.norm_squared(), u.dot(&w), u.norm_squared() - r * r);
        if ww == 0.0 || !r.is_finite() {
            return 1.0;
        }
        if uu > 0.0 {
            return (-uw / ww).clamp(0.0, 1.0);
        }
        let disc = (uw * uw - ww * uu).max(0.0);
        ((-uw + disc.sqrt()) / ww).clamp(0.0, 1.0)
    };
    let k = [
        largest(linear(&c), linear(&w), lim[2] * h),
        largest(angular(&c), angular(&w), lim[3] * h),
        largest(linear(v_pred), linear(&w), lim[0]),
        largest(angular(v_pred), angular(&w), lim[1]),
    ]
    .into_iter()
    .fold(1.0, f64::min);
    v_pred + w * k
}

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
        let damping = 1e-12 * a.trace().max(1e-12);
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
