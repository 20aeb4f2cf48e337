//! The published target stream (issue #16): what the slave arm is told to
//! go to, every tick. It follows the projected target (the law's nearest
//! pose on the subspace) within speed and acceleration limits, and it moves
//! *along* the subspace: its state is a point of the subspace's
//! parameters, each step a change of those parameters, each published pose
//! an instance of them, so every target satisfies the task.
//!
//! Rules (docs/guidance.md, "Slave-safe targets"):
//! - **One trajectory, one step per period.** The stream advances by
//!   exactly one loop period each time it is told to (once per period, at
//!   the tick or at the master sample that came first in it), whatever the
//!   master samples did: their times only give the goal's velocity. So the
//!   published targets, one per period, are samples of one trajectory on a
//!   regular grid, and a consumer that takes one per cycle sees every limit
//!   kept; no step catches up a missed one.
//! - **Limits** are norms of the speed, acceleration and jerk, linear and
//!   angular, on that grid: the velocity, the acceleration it took, and
//!   that acceleration's change, per step.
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
//!   disconnected): the stream stops within the limits (along the subspace
//!   when it is tracking one). Master samples that pause for more than
//!   [`PAUSE_PERIODS`] periods stop moving the goal: the stream comes to
//!   rest on the last one.
//!
//! No heap allocation.

mod limits;
mod mode;
mod step;

use nalgebra::{Isometry3, Vector6};

use super::{since, Since};
use crate::manifold::{moved, twist_between};
use crate::solution::{Params, Solution};
use limits::separation;
pub use limits::{JoinLimits, MotionLimits};
use mode::{Mode, JOINED};

/// The stream's memory.
#[derive(Debug, Clone, Default)]
pub struct Stream {
    /// The last published target (tool frame, task frame).
    pose: Option<Isometry3<f64>>,
    /// Its parameters on the subspace (while tracking).
    params: Params,
    /// Its velocity (linear, then angular; task frame; per second).
    velocity: Vector6<f64>,
    /// The acceleration its last step took (per second²).
    accel: Vector6<f64>,
    mode: Mode,
    /// The projected target at the last new master sample, and that
    /// sample's time (for the goal's velocity), while tracking.
    goal_prev: Option<(Isometry3<f64>, f64)>,
    /// The goal's velocity between the last two master samples (zero once
    /// they pause).
    feed_forward: Vector6<f64>,
    /// Time since the last new master sample (s, in steps).
    waiting: f64,
    /// The last master sample's time seen (a new one has another).
    last_seen: f64,
}

/// Master samples that pause for this many loop periods stop moving the
/// goal (its velocity is taken as zero).
const PAUSE_PERIODS: f64 = 3.0;

/// Speeds (per second) and accelerations (per second²) below this are rest.
const REST: f64 = 1e-12;

/// When the stream advances: once per loop period, at its first step (a
/// master sample's wake-up, or the tick that ends the period when none
/// came), so that one target goes out per period whatever the samples do.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pacer {
    /// The stream advanced in the current period.
    advanced: bool,
}

impl Pacer {
    /// A step at a master sample's wake-up: it advances the stream unless
    /// a step in this period did.
    pub fn on_input(&mut self) -> bool {
        !std::mem::replace(&mut self.advanced, true)
    }

    /// The step at the tick that ends a period: it advances the stream
    /// unless a sample did in this period; the next period starts.
    pub fn on_tick(&mut self) -> bool {
        !std::mem::replace(&mut self.advanced, false)
    }
}

/// What one step of the stream gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamOut {
    /// The target to publish.
    pub pose: Isometry3<f64>,
    /// It moves (or accelerates): the next target follows it by one
    /// period on the trajectory.
    pub moving: bool,
    /// Joining a new subspace (off it, moving to it).
    pub joining: bool,
    /// Distance (m) and angle (rad) to the projected target, or (when
    /// disconnected) to the new subspace's nearest pose.
    pub lag: (f64, f64),
}

/// A step's timing: the master sample's time, whether the stream advances
/// this step, the loop period (its step).
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    /// The master sample's time (s).
    pub sample_time: f64,
    /// Time since the previous step (s: the guidance law's ramps and
    /// energy tank; the stream itself steps by `period`).
    pub dt: f64,
    /// The stream advances by one period (else it only sees the goal).
    pub advance: bool,
    /// Loop period (s): the stream's step.
    pub period: f64,
}

impl Stream {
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
            return self.out(goal);
        }
        self.see_goal(goal, clock);
        if !clock.advance {
            return self.out(goal);
        }
        let h = clock.period;
        match self.mode.clone() {
            Mode::Tracking => {
                let delta = sub.param_step(&self.params, goal_params);
                let target = Target {
                    delta: &delta,
                    pose: goal,
                    params: goal_params,
                    feed_forward: self.feed_forward,
                };
                self.step_along(sub, from_mobile, Some(target), h, limits);
            }
            Mode::Joining { to, params } => {
                if self.step_in_space(Some(&to), h, limits) {
                    self.pose = Some(to);
                    self.params = params;
                    self.mode = Mode::Tracking;
                    self.goal_prev = None;
                }
            }
            // Settled before (and a disconnected stream is held).
            Mode::Disconnected { .. } | Mode::Rejoin | Mode::RejoinForced => {}
        }
        self.out(goal)
    }

    /// The goal's velocity from the master samples: between the last two
    /// (over their own times), zero after a gap or once they pause for
    /// [`PAUSE_PERIODS`] periods of steps.
    fn see_goal(&mut self, goal: &Isometry3<f64>, clock: Clock) {
        let new = clock.sample_time.to_bits() != self.last_seen.to_bits();
        self.last_seen = clock.sample_time;
        if new {
            self.feed_forward = match self.goal_prev {
                Some((g, t)) => match since(t, clock.sample_time) {
                    Since::Interval(dt) => twist_between(&g, goal) / dt,
                    _ => Vector6::zeros(),
                },
                None => Vector6::zeros(),
            };
            self.goal_prev = Some((*goal, clock.sample_time));
            self.waiting = 0.0;
        } else if clock.advance {
            self.waiting += clock.period;
            if self.waiting > PAUSE_PERIODS * clock.period {
                self.feed_forward = Vector6::zeros();
            }
        }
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
        self.feed_forward = Vector6::zeros();
        if clock.advance {
            self.brake(sub, from_mobile, clock.period, limits);
        }
        let pose = self.pose?;
        let lag = match self.mode {
            Mode::Disconnected { distance, angle } => (distance, angle),
            _ => (0.0, 0.0),
        };
        Some(StreamOut {
            pose,
            moving: self.moving(),
            joining: false,
            lag,
        })
    }

    /// The stream moves or accelerates.
    pub fn moving(&self) -> bool {
        self.velocity.amax() > REST || self.accel.amax() > REST
    }

    /// One step of `h` toward rest (along `sub` while tracking it).
    fn brake(
        &mut self,
        sub: Option<&Solution>,
        from_mobile: &Isometry3<f64>,
        h: f64,
        limits: &MotionLimits,
    ) {
        if !self.moving() {
            self.velocity = Vector6::zeros();
            self.accel = Vector6::zeros();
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
        self.accel = Vector6::zeros();
        self.feed_forward = Vector6::zeros();
        self.last_seen = time;
        self.waiting = 0.0;
        self.mode = Mode::Tracking;
        self.goal_prev = Some((*goal, time));
    }

    /// The output at this step, its lag measured to `goal`.
    fn out(&self, goal: &Isometry3<f64>) -> StreamOut {
        let pose = self.pose.unwrap_or(*goal);
        StreamOut {
            pose,
            moving: self.moving(),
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
}

/// Where a step heads: the parameter step `delta` to the pose `pose`
/// (parameters `params`), which moves at `feed_forward`.
pub(super) struct Target<'a> {
    pub(super) delta: &'a [f64],
    pub(super) pose: &'a Isometry3<f64>,
    pub(super) params: &'a [f64],
    pub(super) feed_forward: Vector6<f64>,
}
