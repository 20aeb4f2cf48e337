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

mod limits;
mod mode;
mod step;

use nalgebra::{Isometry3, Vector6};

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
}

/// Where a step heads: the parameter step `delta` to the pose `pose`
/// (parameters `params`), which moves at `feed_forward`.
pub(super) struct Target<'a> {
    pub(super) delta: &'a [f64],
    pub(super) pose: &'a Isometry3<f64>,
    pub(super) params: &'a [f64],
    pub(super) feed_forward: Vector6<f64>,
}
