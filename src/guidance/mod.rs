//! The guidance law (paper §3.2): a pure step function, called at the loop
//! rate, that projects the master pose onto the active subspace and
//! computes a spring–damper wrench pulling the operator back into it. No
//! ROS, no heap allocation in [`step`].
//!
//! Frames: the *task* frame is the world frame of the task. The master pose
//! (master base frame) is mapped to the task frame by `master_to_task` with
//! a motion scale; it is read as the pose of the slave tool. The mobile
//! object frame is `tool · tool_to_mobile`.

mod stream;

pub use stream::{JoinLimits, MotionLimits, Stream};

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::solution::{Params, Solution};
use stream::{Clock, StreamOut};

/// Gains, limits and frames of the guidance law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceParams {
    /// Translational stiffness (N/m).
    pub stiffness_linear: f64,
    /// Rotational stiffness (N·m/rad).
    pub stiffness_angular: f64,
    /// Translational damping on the error rate (N·s/m).
    pub damping_linear: f64,
    /// Rotational damping on the error rate (N·m·s/rad).
    pub damping_angular: f64,
    /// Force saturation (N).
    pub max_force: f64,
    /// Torque saturation (N·m).
    pub max_torque: f64,
    /// Master pose older than this (s) is stale.
    pub master_timeout: f64,
    /// Ramp-down time of the wrench once stale (s).
    pub watchdog_ramp: f64,
    /// Time (s) over which the wrench blends from what it was to the new
    /// pull at every engagement: guidance enabled, the first master sample,
    /// the master back from stale, a new task, branch or re-solve.
    pub engage_ramp: f64,
    /// Cut-off (Hz) of the first-order low-pass on the error rate that the
    /// damping acts on.
    pub rate_cutoff: f64,
    /// Clutch re-engagement: 0 re-indexes the whole pose (the target
    /// continues from where it was held, whatever the master's
    /// orientation); above 0 (rad), only the translation is re-indexed and
    /// following resumes once the master's orientation is within this
    /// angle of the held target's.
    pub alignment_gate: f64,
    /// Energy tank capacity (J): the fixture may inject at most what the
    /// tank holds (it fills with what the operator dissipates into the
    /// fixture, up to this). 0: no tank.
    pub tank_capacity: f64,
    /// Most power (W) the fixture may inject into the device.
    pub tank_power_limit: f64,
    /// The device's own translational damping (N·s/m) as declared; above 0
    /// it caps the stiffness at 2 (b − B) / T (Colgate and Brown: a
    /// sampled virtual wall is passive when b > K T / 2 + B). 0: unknown,
    /// no cap.
    pub device_damping: f64,
    /// The loop period T (s) of that bound.
    pub period: f64,
    /// Limits on the published target's motion.
    pub limits: MotionLimits,
    /// How far from a new subspace the target may be and join it on its
    /// own (farther: held until the operator re-engages).
    pub join: JoinLimits,
    /// Pose of the master base frame in the task frame.
    pub master_to_task: Isometry3<f64>,
    /// Master motion scale.
    pub motion_scale: f64,
    /// Pose of the mobile object frame in the tool frame.
    pub tool_to_mobile: Isometry3<f64>,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        GuidanceParams {
            stiffness_linear: 200.0,
            stiffness_angular: 2.0,
            damping_linear: 5.0,
            damping_angular: 0.05,
            max_force: 10.0,
            max_torque: 1.0,
            master_timeout: 0.1,
            watchdog_ramp: 0.2,
            engage_ramp: 0.3,
            rate_cutoff: 30.0,
            alignment_gate: 0.0,
            tank_capacity: 5.0,
            tank_power_limit: 10.0,
            device_damping: 0.0,
            period: 1e-3,
            limits: MotionLimits::default(),
            join: JoinLimits::default(),
            master_to_task: Isometry3::identity(),
            motion_scale: 1.0,
            tool_to_mobile: Isometry3::identity(),
        }
    }
}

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
}

/// What the step remembers between ticks (warm start, ramps, last outputs).
#[derive(Debug, Clone, Default)]
pub struct Memory {
    /// The projected target's parameters (the warm start of the next).
    hint: Option<Params>,
    /// The published target's stream.
    stream: Stream,
    last_error: Option<ErrorSample>,
    last_rate: Twist,
    /// The wrench output last tick (master base frame).
    last_wrench: Twist,
    stale_for: f64,
    /// Engagement: the wrench the engage ramp starts from, and the time
    /// guided since it began (`None`: the next guiding tick engages).
    ramp_from: Twist,
    engaged_for: Option<f64>,
    /// The clutch's re-indexing, applied to the mapped master pose (task
    /// frame), and whether the clutch was released since it was set.
    offset: Isometry3<f64>,
    released: bool,
    /// The master's last sample (master base frame) and its velocity.
    last_master: Option<(Isometry3<f64>, f64)>,
    master_velocity: Twist,
    /// Energy in the tank (J); `None`: full.
    tank: Option<f64>,
}

/// The pose error at one master sample (task frame).
#[derive(Debug, Clone, Copy)]
struct ErrorSample {
    /// Translational error (m).
    linear: Vector3<f64>,
    /// Rotational error, a rotation vector (rad).
    angular: Vector3<f64>,
    /// Sample time (s).
    time: f64,
}

/// A linear and an angular vector: an error rate (m/s, rad/s) or a wrench
/// (N, N·m).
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
        self.ramp_from = from;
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
            offset: self.offset,
            released: self.released,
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
        self.ramp_from = Twist::default();
        self.engaged_for = None;
        self.stale_for = 0.0;
    }

    /// The clutch's re-indexing now (identity until the first release).
    pub fn offset(&self) -> &Isometry3<f64> {
        &self.offset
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
    /// The target's time minus the master sample's (s): 0 when it follows
    /// a sample, the time held since when it stops without one.
    pub target_delay: f64,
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
    let zero = Vector3::zeros();
    let tank_energy = mem.tank.unwrap_or(p.tank_capacity);
    let stiffness_limit = stiffness_limit(p);
    let idle = |state, held: Option<StreamOut>| Output {
        state,
        target: held.map(|h| h.pose),
        projected: None,
        force: zero,
        torque: zero,
        distance: 0.0,
        angle: 0.0,
        lag_distance: held.map_or(0.0, |h| h.lag.0),
        lag_angle: held.map_or(0.0, |h| h.lag.1),
        target_delay: held.map_or(0.0, |h| h.delay),
        tank_energy,
        stiffness_limit,
    };
    let clock = Clock {
        sample_time: input.sample_time,
        dt: input.dt.max(0.0),
        period: p.period,
    };
    let from_mobile = p.tool_to_mobile.inverse();
    if input.incompatible {
        mem.reset();
        return idle(State::Incompatible, None);
    }
    let Some(sub) = input.subspace else {
        mem.reset();
        return idle(State::Idle, None);
    };
    if !input.enabled {
        mem.last_error = None;
        mem.last_rate = Twist::default();
        mem.disengage();
        mem.stream.consent();
        let held = mem.stream.hold(Some(sub), &from_mobile, clock, &p.limits);
        return idle(State::Disabled, held);
    }
    let Some(master) = input.master else {
        mem.disengage();
        mem.stream.stop();
        return idle(State::Idle, None);
    };
    if !input.present {
        // Clutch released: no pull, the target held wherever the master goes.
        mem.released = true;
        mem.disengage();
        mem.stream.consent();
        let held = mem.stream.hold(Some(sub), &from_mobile, clock, &p.limits);
        return idle(State::Clutched, held);
    }
    if input.age > p.master_timeout {
        return stale(clock, (sub, &from_mobile), p, mem);
    }
    let raw = map_master(master, p);
    if mem.released {
        if let Some(held) = mem.stream.pose() {
            if !reindex(&raw, held, p.alignment_gate, &mut mem.offset) {
                let held = mem.stream.hold(Some(sub), &from_mobile, clock, &p.limits);
                return idle(State::Aligning, held);
            }
        }
        mem.released = false;
    }
    mem.stream.settle(sub, &from_mobile, &p.join);
    if mem.stream.disconnected() {
        // Too far from a new subspace: the target stops, the pull ramps out
        // as for a stale master (no kick).
        let held = mem.stream.hold(Some(sub), &from_mobile, clock, &p.limits);
        // The master moves meanwhile: the energy tank still bounds the
        // ramp's work on it.
        let ramp = ramp_out(clock.dt, p, mem);
        let w = send(ramp, master, input.sample_time, clock.dt, p, mem);
        return Output {
            force: w.linear,
            torque: w.angular,
            tank_energy: mem.tank.unwrap_or(p.tank_capacity),
            ..idle(State::Disconnected, held)
        };
    }
    // Engaging (first sample, back from stale or disabled, a new task):
    // blend from the wrench output last, with no error history.
    let engaged_for = match mem.engaged_for {
        Some(t) => t + clock.dt,
        None => {
            mem.ramp_from = mem.last_wrench;
            mem.last_error = None;
            0.0
        }
    };
    mem.engaged_for = Some(engaged_for);
    let tool = mem.offset * raw;
    let mobile = tool * p.tool_to_mobile;
    let hint = mem.hint.as_deref().or_else(|| mem.stream.hint());
    let Some((params, projected)) = sub.project(&mobile, hint) else {
        // No valid pose of the subspace near this one: hold, no pull.
        let held = mem.stream.hold(Some(sub), &from_mobile, clock, &p.limits);
        return idle(State::Guiding, held);
    };
    let goal = projected * from_mobile;
    let out = mem
        .stream
        .follow(sub, &goal, &params, &from_mobile, clock, &p.limits);
    mem.hint = Some(params);
    mem.stale_for = 0.0;
    // Errors in the task frame: translation, and the rotation vector taking
    // the master orientation to the projected target's.
    let error = ErrorSample {
        linear: goal.translation.vector - tool.translation.vector,
        angular: (goal.rotation * tool.rotation.inverse()).scaled_axis(),
        time: input.sample_time,
    };
    let rate = error_rate(mem, &error, p.rate_cutoff);
    let f = saturate(
        error.linear * p.stiffness_linear.min(stiffness_limit) + rate.linear * p.damping_linear,
        p.max_force,
    );
    let t = saturate(
        error.angular * p.stiffness_angular + rate.angular * p.damping_angular,
        p.max_torque,
    );
    // Into the master base frame (through the re-indexing's rotation),
    // blended in from the engage ramp's start.
    let back = p.master_to_task.rotation.inverse() * mem.offset.rotation.inverse();
    let k = if p.engage_ramp > 0.0 {
        smoothstep(engaged_for / p.engage_ramp)
    } else {
        1.0
    };
    let from = mem.ramp_from;
    let blended = Twist {
        linear: from.linear + (back * f - from.linear) * k,
        angular: from.angular + (back * t - from.angular) * k,
    };
    let w = send(blended, master, input.sample_time, clock.dt, p, mem);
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
        target_delay: out.delay,
        tank_energy: mem.tank.unwrap_or(p.tank_capacity),
        stiffness_limit,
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

/// The wrench `w` as it goes out to the master (pose `master` at
/// `sample_time`): through the energy tank (charged with the work done
/// since the last sample, then limiting what `w` may inject), remembered
/// as the wrench output last.
fn send(
    w: Twist,
    master: &Isometry3<f64>,
    sample_time: f64,
    dt: f64,
    p: &GuidanceParams,
    mem: &mut Memory,
) -> Twist {
    let v = master_velocity(mem, master, sample_time, p);
    let w = passive(w, &v, dt, p, mem);
    mem.last_wrench = w;
    w
}

/// The master's velocity (master base frame) from its samples (zero at
/// the first and after a gap, the last again for a repeated sample); at
/// each new sample the tank is charged with the exact work the wrench
/// output since the previous one did on the device (a wrench held between
/// ticks does `w · Δx`), positive work drawing from it, negative filling it
/// up to its capacity.
fn master_velocity(mem: &mut Memory, x: &Isometry3<f64>, time: f64, p: &GuidanceParams) -> Twist {
    match mem.last_master.map(|(last, t0)| (last, since(t0, time))) {
        Some((_, Since::Same)) => {}
        Some((last, after)) => {
            let dx = x.translation.vector - last.translation.vector;
            let dr = (x.rotation * last.rotation.inverse()).scaled_axis();
            if p.tank_capacity > 0.0 {
                let work = mem.last_wrench.linear.dot(&dx) + mem.last_wrench.angular.dot(&dr);
                let energy = mem.tank.get_or_insert(p.tank_capacity);
                *energy = (*energy - work).min(p.tank_capacity);
            }
            mem.master_velocity = match after {
                Since::Interval(h) => Twist {
                    linear: dx / h,
                    angular: dr / h,
                },
                _ => Twist::default(),
            };
            mem.last_master = Some((*x, time));
        }
        None => {
            mem.master_velocity = Twist::default();
            mem.last_master = Some((*x, time));
        }
    }
    mem.master_velocity
}

/// The energy tank's limit on the wrench: the power `w · v` it would
/// inject at the master's velocity is kept within the power limit and
/// within what the tank holds over this tick (none when it is empty); the
/// wrench is scaled down to fit. Wrenches that take energy from the device
/// pass.
fn passive(w: Twist, v: &Twist, dt: f64, p: &GuidanceParams, mem: &Memory) -> Twist {
    if p.tank_capacity <= 0.0 {
        return w;
    }
    let energy = mem.tank.unwrap_or(p.tank_capacity).max(0.0);
    let power = w.linear.dot(&v.linear) + w.angular.dot(&v.angular);
    if power <= 0.0 {
        return w;
    }
    let by_energy = if dt > 0.0 { energy / dt } else { f64::INFINITY };
    let allowed = p.tank_power_limit.max(0.0).min(by_energy);
    let scale = if energy <= 0.0 {
        0.0
    } else if power > allowed {
        allowed / power
    } else {
        1.0
    };
    Twist {
        linear: w.linear * scale,
        angular: w.angular * scale,
    }
}

/// Re-indexes the clutch so that the master pose `raw` (task frame) maps
/// onto the `held` target: the whole pose when `gate` is 0, else the
/// translation only, once the orientations are within `gate` (rad; false
/// while they are not).
fn reindex(
    raw: &Isometry3<f64>,
    held: &Isometry3<f64>,
    gate: f64,
    offset: &mut Isometry3<f64>,
) -> bool {
    if gate <= 0.0 {
        *offset = held * raw.inverse();
        return true;
    }
    if raw.rotation.angle_to(&held.rotation) > gate {
        return false;
    }
    *offset = Isometry3::from_parts(
        Translation3::from(held.translation.vector - raw.translation.vector),
        nalgebra::UnitQuaternion::identity(),
    );
    true
}

/// The master pose is stale: the target held (stopping within the limits),
/// the last wrench ramped down to zero over `watchdog_ramp`.
fn stale(
    clock: Clock,
    (sub, from_mobile): (&Solution, &Isometry3<f64>),
    p: &GuidanceParams,
    mem: &mut Memory,
) -> Output {
    let Twist {
        linear: force,
        angular: torque,
    } = ramp_out(clock.dt, p, mem);
    let held = mem.stream.hold(Some(sub), from_mobile, clock, &p.limits);
    Output {
        state: State::StaleInput,
        target: held.map(|h| h.pose),
        projected: None,
        force,
        torque,
        distance: 0.0,
        angle: 0.0,
        lag_distance: 0.0,
        lag_angle: 0.0,
        target_delay: held.map_or(0.0, |h| h.delay),
        tank_energy: mem.tank.unwrap_or(p.tank_capacity),
        stiffness_limit: stiffness_limit(p),
    }
}

/// The wrench ramped out from what it was over `watchdog_ramp` (the
/// master stale, or the target disconnected): the wrench this tick.
fn ramp_out(dt: f64, p: &GuidanceParams, mem: &mut Memory) -> Twist {
    mem.stale_for += dt;
    let k = if p.watchdog_ramp > 0.0 {
        (1.0 - mem.stale_for / p.watchdog_ramp).clamp(0.0, 1.0)
    } else {
        0.0
    };
    mem.last_error = None;
    mem.last_rate = Twist::default();
    // Fresh samples (or a join) again will engage, from the wrench then.
    mem.engaged_for = None;
    if mem.stale_for <= dt {
        mem.ramp_from = mem.last_wrench;
    }
    mem.last_wrench = Twist {
        linear: mem.ramp_from.linear * k,
        angular: mem.ramp_from.angular * k,
    };
    mem.last_wrench
}

/// The error rate, low-passed at `cutoff` Hz: taken over the time between
/// master samples (not ticks), the last rate again for a repeated (or too
/// close) sample, and zero at the first sample or after a gap longer than
/// [`MAX_SAMPLE_INTERVAL`]. Remembers `e` when it is a new sample.
fn error_rate(mem: &mut Memory, e: &ErrorSample, cutoff: f64) -> Twist {
    let after = mem.last_error.map(|last| (last, since(last.time, e.time)));
    let rate = match after {
        Some((last, Since::Interval(h))) => {
            // First-order low-pass: a = h / (τ + h), τ = 1 / (2π f_c).
            let a = if cutoff > 0.0 {
                h / (1.0 / (std::f64::consts::TAU * cutoff) + h)
            } else {
                1.0
            };
            let raw_linear = (e.linear - last.linear) / h;
            let raw_angular = (e.angular - last.angular) / h;
            Twist {
                linear: mem.last_rate.linear + (raw_linear - mem.last_rate.linear) * a,
                angular: mem.last_rate.angular + (raw_angular - mem.last_rate.angular) * a,
            }
        }
        Some((_, Since::Same)) => mem.last_rate,
        // The first sample, or one after a gap.
        _ => Twist::default(),
    };
    if !matches!(after, Some((_, Since::Same))) {
        mem.last_error = Some(*e);
    }
    mem.last_rate = rate;
    rate
}
