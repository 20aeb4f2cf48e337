//! The guidance law (paper §3.2): a pure step function, called at the loop
//! rate, that projects the master pose onto the active subspace and
//! computes a spring–damper wrench pulling the operator back into it. No
//! ROS, no heap allocation in [`step`].
//!
//! The step ([`step`]) decides the tick's state from its input, then
//! follows the master: the law's spring–damper pull toward the projection,
//! through the engage ramp (`ramps.rs`) and the energy tank (`tank.rs`),
//! with one held exit for every state that stops the target. Its memory
//! ([`Memory`]) is made of named parts: the clutch (`clutch.rs`), the two
//! ramps, the tank, the error filter (`filter.rs`), the master's velocity
//! (`velocity.rs`) and the published target's stream (`stream/`).
//!
//! Frames: the *task* frame is the world frame of the task. The master pose
//! (master base frame) is mapped to the task frame by `master_to_task` with
//! a motion scale; it is read as the pose of the slave tool. The mobile
//! object frame is `tool · tool_to_mobile`.

mod clutch;
mod filter;
mod params;
mod ramps;
mod stream;
mod tank;
mod velocity;

pub use params::GuidanceParams;
pub use stream::{JoinLimits, MotionLimits, Pacer, Stream};

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::solution::{Params, Solution};
use clutch::Clutch;
use filter::{ErrorFilter, ErrorSample};
use ramps::{EngageRamp, StaleRamp};
use stream::Clock;
use tank::Tank;
use velocity::MasterVelocity;

/// State of the guidance, as in `pmf_msgs/GuidanceStatus`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// No task, or no master pose yet.
    Idle,
    /// Projecting and pulling.
    Guiding,
    /// The master pose is stale: the target is held, the wrench ramps down.
    StaleInput,
    /// Guidance disabled: zero wrench.
    Disabled,
    /// The active task has no solution: zero wrench.
    Incompatible,
    /// The operator released the clutch: zero wrench, the target held
    /// while the master moves.
    Clutched,
    /// Clutch engaged again, waiting for the master's orientation to come
    /// within the alignment gate: zero wrench, the target held.
    Aligning,
    /// A new subspace (task, branch, re-solve) near the target: the target
    /// moves to it within the limits (off it until it arrives), pulling.
    Joining,
    /// A new subspace too far from the target to join unasked: the target
    /// stops, zero wrench, until the operator re-engages (clutch or
    /// enable).
    Disconnected,
}

impl State {
    /// Wire code.
    pub fn code(self) -> u8 {
        match self {
            State::Idle => 0,
            State::Guiding => 1,
            State::StaleInput => 2,
            State::Disabled => 3,
            State::Incompatible => 4,
            State::Clutched => 5,
            State::Aligning => 6,
            State::Joining => 7,
            State::Disconnected => 8,
        }
    }

    /// Name.
    pub fn text(self) -> &'static str {
        match self {
            State::Idle => "idle",
            State::Guiding => "guiding",
            State::StaleInput => "stale_input",
            State::Disabled => "disabled",
            State::Incompatible => "incompatible",
            State::Clutched => "clutch_released",
            State::Aligning => "aligning",
            State::Joining => "joining",
            State::Disconnected => "disconnected",
        }
    }
}

/// What the step knows this tick.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// Latest master pose in the master base frame, if any.
    pub master: Option<&'a Isometry3<f64>>,
    /// Its age (s).
    pub age: f64,
    /// The active subspace (the chosen solution), if any.
    pub subspace: Option<&'a Solution>,
    /// A task is active but has no solution.
    pub incompatible: bool,
    /// Guidance enabled.
    pub enabled: bool,
    /// The operator is present (the clutch is engaged).
    pub present: bool,
    /// Time since the previous tick (s).
    pub dt: f64,
    /// Time of the master sample (s, any fixed origin: its header stamp,
    /// or its arrival). The error rate is taken between samples, not
    /// between ticks, so irregular arrival does not spike the damping.
    pub sample_time: f64,
    /// The target stream advances by one period at this step (once per
    /// period: at the tick, or at the master sample that came first in
    /// it); else it only sees the new goal.
    pub advance: bool,
}

/// What the step remembers between ticks: the warm start, the target
/// stream, and the law's parts (the error filter, the two ramps, the
/// clutch, the master's velocity, the energy tank).
#[derive(Debug, Clone, Default)]
pub struct Memory {
    /// The projected target's parameters (the warm start of the next).
    hint: Option<Params>,
    /// The published target's stream.
    stream: Stream,
    error: ErrorFilter,
    /// The wrench output last tick (master base frame).
    last_wrench: Twist,
    engage_ramp: EngageRamp,
    stale_ramp: StaleRamp,
    clutch: Clutch,
    master_velocity: MasterVelocity,
    tank: Tank,
}

/// A linear and an angular vector: an error rate (m/s, rad/s), a
/// displacement (m, rad) or a wrench (N, N·m).
#[derive(Debug, Clone, Copy, Default)]
struct Twist {
    linear: Vector3<f64>,
    angular: Vector3<f64>,
}

impl Memory {
    /// The free parameters of the last projected target on the subspace
    /// (empty before the first, and after a new task or a reset).
    pub fn parameters(&self) -> &[f64] {
        self.hint.as_deref().unwrap_or(&[])
    }

    /// Forgets everything but the clutch's re-indexing, the energy tank (a
    /// task switch must not refill it) and the last published target (the
    /// arm is there): no task (the next pull ramps in from zero, the next
    /// target joins what comes from the last, at rest).
    pub fn reset(&mut self) {
        self.clear();
        self.stream.stop();
    }

    /// A new task, branch or re-solve: forgets the warm start, the target
    /// and the error history, and starts an engage ramp from the wrench
    /// output last (so the pull changes smoothly, not in one tick).
    pub fn engage(&mut self) {
        let from = self.last_wrench;
        self.clear();
        self.stream.rejoin();
        self.engage_ramp.start_from(from);
        self.stale_ramp.rebase(from);
        self.last_wrench = from;
    }

    /// [`Self::engage`] on a subspace the operator asked for (a sequence's
    /// next step): the target joins it within the motion limits however
    /// far it is.
    pub fn engage_joinable(&mut self) {
        self.engage();
        self.stream.rejoin_forced();
    }

    /// Forgets everything but the clutch's re-indexing, the energy tank and
    /// the target stream (as it is).
    fn clear(&mut self) {
        *self = Memory {
            clutch: self.clutch,
            tank: self.tank,
            stream: std::mem::take(&mut self.stream),
            ..Memory::default()
        };
    }

    /// No pull goes out (disabled, no master, clutch released): the wrench
    /// is zero, the next guiding tick engages from zero and a stale ramp
    /// starts afresh (from zero, not from a wrench before this).
    fn disengage(&mut self) {
        self.last_wrench = Twist::default();
        self.engage_ramp.start_from(Twist::default());
        self.stale_ramp = StaleRamp::default();
    }

    /// The clutch's re-indexing now (identity until the first release).
    pub fn offset(&self) -> &Isometry3<f64> {
        self.clutch.offset()
    }
}

/// One tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// State.
    pub state: State,
    /// Target pose of the slave tool in the task frame, when there is one:
    /// the published stream, within the motion limits.
    pub target: Option<Isometry3<f64>>,
    /// The projected target (the law's nearest pose on the subspace, which
    /// the wrench pulls toward), when there is one.
    pub projected: Option<Isometry3<f64>>,
    /// The target's distance (m) and angle (rad) to the projected target;
    /// when disconnected, to the new subspace's nearest pose.
    pub lag_distance: f64,
    /// See [`Self::lag_distance`].
    pub lag_angle: f64,
    /// The target moves (or accelerates): the next one follows it by one
    /// period on the trajectory (stamps advance by the period); at rest the
    /// target may be stamped with the clock.
    pub target_moving: bool,
    /// Force on the master, master base frame (N).
    pub force: Vector3<f64>,
    /// Torque on the master, master base frame (N·m).
    pub torque: Vector3<f64>,
    /// Translational distance of the master from the subspace (m).
    pub distance: f64,
    /// Rotational distance (rad).
    pub angle: f64,
    /// Energy left in the tank (J; the capacity when there is no tank).
    pub tank_energy: f64,
    /// The stiffness cap from the declared device damping (N/m; infinite
    /// when none is declared).
    pub stiffness_limit: f64,
}

/// Samples closer than this (s) are not differentiated.
pub const MIN_SAMPLE_INTERVAL: f64 = 1e-4;

/// Samples further apart than this (s) are not differentiated either: the
/// error rate starts again from zero (a gap in the stream is not a speed).
pub const MAX_SAMPLE_INTERVAL: f64 = 0.05;

/// How a master sample at `time` follows the previous one, at `last`.
enum Since {
    /// The same sample again (or one closer than [`MIN_SAMPLE_INTERVAL`]).
    Same,
    /// A new sample this long after it (s): differentiated over it.
    Interval(f64),
    /// A new sample after more than [`MAX_SAMPLE_INTERVAL`]: not
    /// differentiated.
    Gap,
}

fn since(last: f64, time: f64) -> Since {
    if time <= last + MIN_SAMPLE_INTERVAL {
        Since::Same
    } else if time - last <= MAX_SAMPLE_INTERVAL {
        Since::Interval(time - last)
    } else {
        Since::Gap
    }
}

/// The smooth ramp 3s² − 2s³ for s in [0, 1]: zero slope at both ends,
/// slope at most 1.5.
fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// The master pose mapped to the task frame (scaled translation).
pub fn map_master(x: &Isometry3<f64>, p: &GuidanceParams) -> Isometry3<f64> {
    let scaled = Isometry3::from_parts(
        Translation3::from(x.translation.vector * p.motion_scale),
        x.rotation,
    );
    p.master_to_task * scaled
}

fn saturate(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max && n > 0.0 {
        v * (max / n)
    } else {
        v
    }
}

/// One guidance tick: the target on the subspace nearest to the master's
/// pose, and the saturated spring–damper wrench that pulls the master
/// toward it (zero when disabled, idle or incompatible; ramped down when the
/// master pose is stale).
///
/// ```
/// use nalgebra::{Isometry3, Point3, Vector3};
/// use pmf::guidance::{step, GuidanceParams, Input, Memory, State};
/// use pmf::{solve, Constraint, Element, Plane, Problem, Relation};
///
/// // The mobile origin on the table plane z = 0.
/// let table = Plane::new(Point3::origin(), Vector3::z()).unwrap();
/// let problem = Problem {
///     mobile: vec![Element::Point(Point3::origin())],
///     fixed: vec![Element::Plane(table)],
///     constraints: vec![Constraint::new(Relation::Coincident, 0, 0, 0.0)],
/// };
/// let report = solve(&problem).unwrap();
/// let master = Isometry3::translation(0.3, 0.1, 0.02); // 2 cm above the table
/// let input = Input {
///     master: Some(&master),
///     age: 0.0,
///     subspace: report.solutions.first(),
///     incompatible: false,
///     enabled: true,
///     present: true,
///     dt: 1e-3,
///     sample_time: 0.0,
///     advance: true,
/// };
/// // The pull blends in over the engage ramp (0.3 s): step through it.
/// let (gp, mut mem) = (GuidanceParams::default(), Memory::default());
/// let mut out = step(&input, &gp, &mut mem);
/// assert_eq!(out.force.z, 0.0); // no kick at engagement
/// for _ in 0..300 {
///     out = step(&input, &gp, &mut mem);
/// }
/// assert_eq!(out.state, State::Guiding);
/// let target = out.target.unwrap();
/// assert!(target.translation.z.abs() < 1e-12); // on the table
/// assert!(out.force.z < 0.0); // pulled down toward it
/// ```
pub fn step(input: &Input, p: &GuidanceParams, mem: &mut Memory) -> Output {
    let clock = Clock {
        sample_time: input.sample_time,
        dt: input.dt.max(0.0),
        advance: input.advance,
        period: p.period,
    };
    let from_mobile = p.tool_to_mobile.inverse();
    let held = |state, wrench, mem: &mut Memory| held(state, wrench, clock, &from_mobile, p, mem);
    match decide(input, p, mem) {
        Decision::Off(state) => off(state, p, mem),
        Decision::Hold(state, sub) => held((state, sub), Twist::default(), mem),
        Decision::Stale(sub) => {
            let ramp = ramp_out(clock.dt, p, mem);
            Output {
                lag_distance: 0.0,
                lag_angle: 0.0,
                ..held((State::StaleInput, sub), ramp, mem)
            }
        }
        Decision::Follow(sub, master) => follow((sub, master), clock, &from_mobile, p, mem),
    }
}

/// What a tick does, decided from its input before any law applies.
enum Decision<'a> {
    /// No target and no pull: no task, an incompatible one, no master yet.
    Off(State),
    /// The target held on the subspace, no pull: guidance disabled, the
    /// clutch released.
    Hold(State, &'a Solution),
    /// The master pose is stale: the target held, the pull ramped out.
    Stale(&'a Solution),
    /// The master is followed on the subspace.
    Follow(&'a Solution, &'a Isometry3<f64>),
}

/// Decides the tick from its input, with what leaving guidance means for
/// the memory (forgotten with the task, the pull disengaged, the stream
/// stopped, the clutch released).
fn decide<'a>(input: &Input<'a>, p: &GuidanceParams, mem: &mut Memory) -> Decision<'a> {
    if input.incompatible {
        mem.reset();
        return Decision::Off(State::Incompatible);
    }
    let Some(sub) = input.subspace else {
        mem.reset();
        return Decision::Off(State::Idle);
    };
    if !input.enabled {
        mem.error.reset();
        mem.disengage();
        mem.stream.consent();
        return Decision::Hold(State::Disabled, sub);
    }
    let Some(master) = input.master else {
        mem.disengage();
        mem.stream.stop();
        return Decision::Off(State::Idle);
    };
    if !input.present {
        // Clutch released: no pull, the target held wherever the master goes.
        mem.clutch.release();
        mem.disengage();
        mem.stream.consent();
        return Decision::Hold(State::Clutched, sub);
    }
    if input.age > p.master_timeout {
        return Decision::Stale(sub);
    }
    Decision::Follow(sub, master)
}

/// The output without a target or a pull.
fn off(state: State, p: &GuidanceParams, mem: &Memory) -> Output {
    Output {
        state,
        target: None,
        projected: None,
        force: Vector3::zeros(),
        torque: Vector3::zeros(),
        distance: 0.0,
        angle: 0.0,
        lag_distance: 0.0,
        lag_angle: 0.0,
        target_moving: false,
        tank_energy: mem.tank.energy(p.tank_capacity),
        stiffness_limit: stiffness_limit(p),
    }
}

/// The one held exit: the target stops within the limits (along `sub` when
/// it tracks it; none before the first), `wrench` goes out (zero, or a
/// ramp out).
fn held(
    (state, sub): (State, &Solution),
    wrench: Twist,
    clock: Clock,
    from_mobile: &Isometry3<f64>,
    p: &GuidanceParams,
    mem: &mut Memory,
) -> Output {
    let held = mem.stream.hold(Some(sub), from_mobile, clock, &p.limits);
    Output {
        target: held.map(|h| h.pose),
        force: wrench.linear,
        torque: wrench.angular,
        lag_distance: held.map_or(0.0, |h| h.lag.0),
        lag_angle: held.map_or(0.0, |h| h.lag.1),
        target_moving: held.is_some_and(|h| h.moving),
        ..off(state, p, mem)
    }
}

/// Following the master on `sub`: re-indexed after the clutch (held while
/// aligning), the target joining a new subspace or disconnected from it
/// (held, the pull ramped out), else the law's pull toward the projection,
/// through the engage ramp and the energy tank.
fn follow(
    (sub, master): (&Solution, &Isometry3<f64>),
    clock: Clock,
    from_mobile: &Isometry3<f64>,
    p: &GuidanceParams,
    mem: &mut Memory,
) -> Output {
    let held =
        |state, wrench, mem: &mut Memory| held((state, sub), wrench, clock, from_mobile, p, mem);
    let raw = map_master(master, p);
    if !mem.clutch.engage(&raw, mem.stream.pose(), p.alignment_gate) {
        return held(State::Aligning, Twist::default(), mem);
    }
    mem.stream.settle(sub, from_mobile, &p.join);
    if mem.stream.disconnected() {
        // Too far from a new subspace: the target stops, the pull ramps out
        // as for a stale master (no kick); the master moves meanwhile, so
        // the energy tank still bounds the ramp's work on it.
        let ramp = ramp_out(clock.dt, p, mem);
        let w = send(ramp, master, clock, p, mem);
        return held(State::Disconnected, w, mem);
    }
    // Engaging (first sample, back from stale or disabled, a new task):
    // blend from the wrench output last, with no error history; a stale
    // ramp that resumes continues from there.
    if mem.engage_ramp.advance(clock.dt, mem.last_wrench) {
        mem.error.restart();
        mem.stale_ramp.rebase(mem.last_wrench);
    }
    let tool = mem.clutch.offset() * raw;
    let mobile = tool * p.tool_to_mobile;
    let hint = mem.hint.as_deref().or_else(|| mem.stream.hint());
    let Some((params, projected)) = sub.project(&mobile, hint) else {
        // No valid pose of the subspace near this one: hold, no pull.
        return held(State::Guiding, Twist::default(), mem);
    };
    let goal = projected * from_mobile;
    let out = mem
        .stream
        .follow(sub, &goal, &params, from_mobile, clock, &p.limits);
    mem.hint = Some(params);
    mem.stale_ramp.reset();
    // Errors in the task frame: translation, and the rotation vector taking
    // the master orientation to the projected target's.
    let error = ErrorSample {
        linear: goal.translation.vector - tool.translation.vector,
        angular: (goal.rotation * tool.rotation.inverse()).scaled_axis(),
        time: clock.sample_time,
    };
    let rate = mem.error.rate(&error, p.rate_cutoff);
    let pull = law(&error, &rate, p);
    // Into the master base frame (through the re-indexing's rotation),
    // blended in from the engage ramp's start.
    let back = p.master_to_task.rotation.inverse() * mem.clutch.offset().rotation.inverse();
    let pull = Twist {
        linear: back * pull.linear,
        angular: back * pull.angular,
    };
    let w = send(
        mem.engage_ramp.blend(pull, p.engage_ramp),
        master,
        clock,
        p,
        mem,
    );
    Output {
        state: if out.joining {
            State::Joining
        } else {
            State::Guiding
        },
        target: Some(out.pose),
        projected: Some(goal),
        force: w.linear,
        torque: w.angular,
        distance: error.linear.norm(),
        angle: error.angular.norm(),
        lag_distance: out.lag.0,
        lag_angle: out.lag.1,
        target_moving: out.moving,
        tank_energy: mem.tank.energy(p.tank_capacity),
        stiffness_limit: stiffness_limit(p),
    }
}

/// The spring–damper pull on the pose `error` and its `rate` (task frame),
/// each part saturated; the translational stiffness within the device's
/// cap.
fn law(error: &ErrorSample, rate: &Twist, p: &GuidanceParams) -> Twist {
    Twist {
        linear: saturate(
            error.linear * p.stiffness_linear.min(stiffness_limit(p))
                + rate.linear * p.damping_linear,
            p.max_force,
        ),
        angular: saturate(
            error.angular * p.stiffness_angular + rate.angular * p.damping_angular,
            p.max_torque,
        ),
    }
}

/// The stiffness cap 2 (b − B) / T for a declared device damping b (never
/// below zero), or infinity.
fn stiffness_limit(p: &GuidanceParams) -> f64 {
    if p.device_damping > 0.0 && p.period > 0.0 {
        (2.0 * (p.device_damping - p.damping_linear) / p.period).max(0.0)
    } else {
        f64::INFINITY
    }
}

/// The wrench `w` as it goes out to the master (pose `master` at the
/// clock's sample time): through the energy tank (charged with the exact
/// work the wrench output since the previous sample did on the device, a
/// wrench held between ticks doing `w · Δx`; then limiting what `w` may
/// inject), remembered as the wrench output last.
fn send(
    w: Twist,
    master: &Isometry3<f64>,
    clock: Clock,
    p: &GuidanceParams,
    mem: &mut Memory,
) -> Twist {
    if let Some(d) = mem.master_velocity.sample(master, clock.sample_time) {
        if p.tank_capacity > 0.0 {
            let last = mem.last_wrench;
            let work = last.linear.dot(&d.linear) + last.angular.dot(&d.angular);
            mem.tank.charge(work, p.tank_capacity);
        }
    }
    let v = mem.master_velocity.velocity();
    let w = mem
        .tank
        .limit(w, &v, clock.dt, p.tank_capacity, p.tank_power_limit);
    mem.last_wrench = w;
    w
}

/// The wrench ramped out from what it was over `watchdog_ramp` (the
/// master stale, or the target disconnected): the wrench this tick. The
/// error history goes, and fresh samples (or a join) again will engage,
/// from the wrench then.
fn ramp_out(dt: f64, p: &GuidanceParams, mem: &mut Memory) -> Twist {
    mem.error.reset();
    mem.engage_ramp.restart();
    mem.last_wrench = mem.stale_ramp.step(dt, p.watchdog_ramp, mem.last_wrench);
    mem.last_wrench
}
