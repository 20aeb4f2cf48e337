//! The published target stream (issue #16): what the slave arm is told to
//! go to, every tick. It follows the projected target (the law's nearest
//! pose on the subspace) within speed and acceleration limits, and it moves
//! *along* the subspace: its state is a point of the subspace's
//! parameters, each step a change of those parameters, each published pose
//! an instance of them, so every target satisfies the task.
//!
//! Rules (README "Slave-safe targets"):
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

/// A step's timing: the master sample's time, the tick period, whether the
/// master sample is new.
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

/// Corrections of the parameter velocity until the instance's own velocity
/// is the limited one.
const CORRECTIONS: usize = 3;

/// Halvings of a step that still exceeds a limit after the corrections.
const SHRINKS: usize = 10;

/// A step is within the limits when it exceeds none by more than this
/// fraction (rounding of the corrections).
const LIMIT_SLACK: f64 = 1e-6;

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
        let Some(x) = self.pose else {
            // The first target: where the projection is, at rest.
            self.start(goal, goal_params, clock.sample_time);
            return self.out(goal, clock);
        };
        let Some(h) = self.advance_clock(clock, false) else {
            return self.out(goal, clock);
        };
        match self.mode.clone() {
            Mode::Tracking => {
                let near = (x * from_mobile.inverse()).translation.vector;
                let inst = |q: &[f64]| sub.instance_near(q, &near).map(|m| m * from_mobile);
                let delta = sub.param_step(&self.params, goal_params);
                let ff = match self.goal_prev {
                    Some(g) => twist_between(&g, goal) / h,
                    None => Vector6::zeros(),
                };
                self.goal_prev = Some(*goal);
                let target = Some(Target {
                    delta: &delta,
                    pose: goal,
                    params: goal_params,
                    feed_forward: ff,
                });
                let q = self.params.clone();
                self.step(&inst, &q, target, h, limits);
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
        let x = self.pose?;
        self.goal_prev = None;
        if self.velocity != Vector6::zeros() {
            if let Some(h) = self.advance_clock(clock, true) {
                match (sub, &self.mode) {
                    (Some(sub), Mode::Tracking) => {
                        let near = (x * from_mobile.inverse()).translation.vector;
                        let inst = |q: &[f64]| sub.instance_near(q, &near).map(|m| m * from_mobile);
                        let q = self.params.clone();
                        self.step(&inst, &q, None, h, limits);
                    }
                    _ => {
                        self.step_in_space(None, h, limits);
                    }
                }
            }
        } else {
            self.advance_clock(clock, true);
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

    fn start(&mut self, goal: &Isometry3<f64>, params: &[f64], time: f64) {
        self.pose = Some(*goal);
        self.params = params.iter().copied().collect();
        self.velocity = Vector6::zeros();
        self.clock = time;
        self.mode = Mode::Tracking;
        self.goal_prev = Some(*goal);
    }

    /// The time this step advances the stream by (`None`: not at all), and
    /// the clock moved on: to a new master sample's time, or (held, no new
    /// sample) by the tick. After a gap the velocity restarts from zero.
    fn advance_clock(&mut self, clock: Clock, held: bool) -> Option<f64> {
        match since(self.clock, clock.sample_time) {
            Since::Interval(h) => {
                self.clock = clock.sample_time;
                Some(h)
            }
            Since::Gap if clock.sample_time > self.clock => {
                self.clock = clock.sample_time;
                self.velocity = Vector6::zeros();
                self.goal_prev = None;
                Some(clock.period.max(super::MIN_SAMPLE_INTERVAL))
            }
            _ if held && clock.dt > 0.0 => {
                self.clock += clock.dt;
                Some(clock.dt)
            }
            _ => None,
        }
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
    fn step_in_space(&mut self, to: Option<&Isometry3<f64>>, h: f64, limits: &MotionLimits) -> bool {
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
        self.step(&inst, &zero, target, h, limits);
        let arrived = to.is_some_and(|to| {
            let (dl, da) = separation(&self.pose.unwrap_or(x), to);
            dl <= JOINED && da <= JOINED
        });
        if !to.is_some() {
            self.params.clear();
        }
        arrived
    }

    /// One limited step from parameters `q` (pose and velocity the
    /// stream's) toward `target` (or to rest when `None`), through `inst`.
    fn step<F>(&mut self, inst: &F, q: &[f64], target: Option<Target>, h: f64, limits: &MotionLimits)
    where
        F: Fn(&[f64]) -> Option<Isometry3<f64>>,
    {
        let Some(x) = self.pose else { return };
        let lim = limits.effective();
        let v_old = self.velocity;
        if let Some(t) = &target {
            // At once, when that is within the limits.
            let v = twist_between(&x, t.pose) / h;
            if excess(&v, &v_old, h, &lim) <= 1.0 {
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
        let v = limited(&wanted, &v_old, h, &lim);
        let pinv = |w: &Vector6<f64>| to_params(&j, n, w, lever);
        let mut rate = pinv(&v);
        let mut best: Option<Candidate> = None;
        let consider = |rate: &Vector6<f64>, scale: f64, best: &mut Option<Candidate>| {
            let qn: Params = (0..n).map(|i| q[i] + rate[i] * h * scale).collect();
            let xn = inst(&qn)?;
            let va = twist_between(&x, &xn) / h;
            let e = excess(&va, &v_old, h, &lim);
            if best.as_ref().is_none_or(|b| e < b.0) {
                *best = Some((e, qn, xn, va));
            }
            Some((va, e))
        };
        for _ in 0..CORRECTIONS {
            let Some((va, e)) = consider(&rate, 1.0, &mut best) else {
                break;
            };
            if e <= 1.0 + LIMIT_SLACK {
                break;
            }
            rate -= pinv(&(va - v));
        }
        let mut scale = 1.0;
        for _ in 0..SHRINKS {
            if best.as_ref().is_some_and(|b| b.0 <= 1.0 + LIMIT_SLACK) {
                break;
            }
            scale *= 0.5;
            consider(&rate, scale, &mut best);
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

/// A candidate step: its excess over the limits, parameters, pose and
/// velocity.
type Candidate = (f64, Params, Isometry3<f64>, Vector6<f64>);

/// Where a step heads: the parameter step `delta` to the pose `pose`
/// (parameters `params`), which moves at `feed_forward`.
struct Target<'a> {
    delta: &'a [f64],
    pose: &'a Isometry3<f64>,
    params: &'a [f64],
    feed_forward: Vector6<f64>,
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
/// acceleration limit, and no faster than arriving in this step.
fn reach(d: &Vector6<f64>, h: f64, lim: &[f64; 4]) -> f64 {
    let part = |dist: f64, speed: f64, accel: f64| {
        if dist > 0.0 {
            speed.min((2.0 * accel * dist).sqrt()).min(dist / h) / dist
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

/// `wanted` velocity limited after `v_old` over `h`: its change scaled to
/// the acceleration limits, then itself to the speed limits (one factor for
/// the linear and angular parts, so it keeps its direction in the
/// subspace's tangent space).
fn limited(wanted: &Vector6<f64>, v_old: &Vector6<f64>, h: f64, lim: &[f64; 4]) -> Vector6<f64> {
    let fit = |n: f64, max: f64| if n > max { max / n } else { 1.0 };
    let dv = wanted - v_old;
    let k = fit(linear(&dv).norm(), lim[2] * h).min(fit(angular(&dv).norm(), lim[3] * h));
    let v = v_old + dv * k;
    let m = fit(linear(&v).norm(), lim[0]).min(fit(angular(&v).norm(), lim[1]));
    v * m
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

/// The parameter rate (first `n` entries) whose instance velocity is
/// nearest `v` (weighted least squares: angular parts weighted by `lever`
/// m/rad; damped where the Jacobian loses rank).
fn to_params(j: &Matrix6<f64>, n: usize, v: &Vector6<f64>, lever: f64) -> Vector6<f64> {
    let w = Vector6::new(1.0, 1.0, 1.0, lever * lever, lever * lever, lever * lever);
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
    let b = jw.transpose() * v;
    let mut rhs = b;
    for i in n..6 {
        rhs[i] = 0.0;
    }
    match a.cholesky() {
        Some(c) => c.solve(&rhs),
        None => Vector6::zeros(),
    }
}
