//! The guidance law (paper §3.2): a pure step function, called at the loop
//! rate, that projects the master pose onto the active subspace and
//! computes a spring–damper wrench pulling the operator back into it. No
//! ROS, no heap allocation in [`step`].
//!
//! Frames: the *task* frame is the world frame of the task. The master pose
//! (master base frame) is mapped to the task frame by `master_to_task` with
//! a motion scale; it is read as the pose of the slave tool. The mobile
//! object frame is `tool · tool_to_mobile`.

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::solution::{Params, Solution};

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
    /// Time since the previous tick (s).
    pub dt: f64,
    /// Time of the master sample (s, any fixed origin: its header stamp,
    /// or its arrival). The error rate is taken between samples, not
    /// between ticks, so irregular arrival does not spike the damping.
    pub sample_time: f64,
}

/// What the step remembers between ticks (warm start, ramp, last outputs).
#[derive(Debug, Clone, Default)]
pub struct Memory {
    hint: Option<Params>,
    last_target: Option<Isometry3<f64>>,
    last_error: Option<ErrorSample>,
    last_rate: Twist,
    last_wrench: Twist,
    stale_for: f64,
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
    /// Forgets the warm start (after a task change).
    pub fn reset(&mut self) {
        *self = Memory::default();
    }
}

/// One tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// State.
    pub state: State,
    /// Target pose of the slave tool in the task frame, when there is one.
    pub target: Option<Isometry3<f64>>,
    /// Force on the master, master base frame (N).
    pub force: Vector3<f64>,
    /// Torque on the master, master base frame (N·m).
    pub torque: Vector3<f64>,
    /// Translational distance of the master from the subspace (m).
    pub distance: f64,
    /// Rotational distance (rad).
    pub angle: f64,
}

/// Samples closer than this (s) are not differentiated.
pub const MIN_SAMPLE_INTERVAL: f64 = 1e-4;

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
///     dt: 1e-3,
///     sample_time: 0.0,
/// };
/// let out = step(&input, &GuidanceParams::default(), &mut Memory::default());
/// assert_eq!(out.state, State::Guiding);
/// let target = out.target.unwrap();
/// assert!(target.translation.z.abs() < 1e-12); // on the table
/// assert!(out.force.z < 0.0); // pulled down toward it
/// ```
pub fn step(input: &Input, p: &GuidanceParams, mem: &mut Memory) -> Output {
    let zero = Vector3::zeros();
    let idle = |state, target| Output {
        state,
        target,
        force: zero,
        torque: zero,
        distance: 0.0,
        angle: 0.0,
    };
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
        mem.last_wrench = Twist::default();
        return idle(State::Disabled, mem.last_target);
    }
    let Some(master) = input.master else {
        return idle(State::Idle, None);
    };
    if input.age > p.master_timeout {
        return stale(input.dt, p, mem);
    }
    mem.stale_for = 0.0;
    let tool = map_master(master, p);
    let mobile = tool * p.tool_to_mobile;
    let Some((params, projected)) = sub.project(&mobile, mem.hint.as_deref()) else {
        // No valid pose of the subspace near this one: hold, no pull.
        return idle(State::Guiding, mem.last_target);
    };
    mem.hint = Some(params);
    let target = projected * p.tool_to_mobile.inverse();
    mem.last_target = Some(target);
    // Errors in the task frame: translation, and the rotation vector taking
    // the master orientation to the target's.
    let error = ErrorSample {
        linear: target.translation.vector - tool.translation.vector,
        angular: (target.rotation * tool.rotation.inverse()).scaled_axis(),
        time: input.sample_time,
    };
    let rate = error_rate(mem, &error);
    let f = saturate(
        error.linear * p.stiffness_linear + rate.linear * p.damping_linear,
        p.max_force,
    );
    let t = saturate(
        error.angular * p.stiffness_angular + rate.angular * p.damping_angular,
        p.max_torque,
    );
    // Into the master base frame.
    let back = p.master_to_task.rotation.inverse();
    let (force, torque) = (back * f, back * t);
    mem.last_wrench = Twist {
        linear: force,
        angular: torque,
    };
    Output {
        state: State::Guiding,
        target: Some(target),
        force,
        torque,
        distance: error.linear.norm(),
        angle: error.angular.norm(),
    }
}

/// The master pose is stale: hold the target, ramp the last wrench down to
/// zero over `watchdog_ramp`.
fn stale(dt: f64, p: &GuidanceParams, mem: &mut Memory) -> Output {
    mem.stale_for += dt.max(0.0);
    let k = if p.watchdog_ramp > 0.0 {
        (1.0 - mem.stale_for / p.watchdog_ramp).clamp(0.0, 1.0)
    } else {
        0.0
    };
    mem.last_error = None;
    mem.last_rate = Twist::default();
    Output {
        state: State::StaleInput,
        target: mem.last_target,
        force: mem.last_wrench.linear * k,
        torque: mem.last_wrench.angular * k,
        distance: 0.0,
        angle: 0.0,
    }
}

/// The error rate: over the time between master samples (not ticks), the
/// last rate again for a repeated (or too close) sample, zero at the first.
/// Remembers `e` when it is a new sample.
fn error_rate(mem: &mut Memory, e: &ErrorSample) -> Twist {
    let new_sample = |last: &ErrorSample| e.time > last.time + MIN_SAMPLE_INTERVAL;
    let rate = match mem.last_error {
        Some(last) if new_sample(&last) => {
            let h = e.time - last.time;
            Twist {
                linear: (e.linear - last.linear) / h,
                angular: (e.angular - last.angular) / h,
            }
        }
        Some(_) => mem.last_rate,
        None => Twist::default(),
    };
    if mem.last_error.is_none_or(|last| new_sample(&last)) {
        mem.last_error = Some(*e);
    }
    mem.last_rate = rate;
    rate
}
