//! The guidance law's gains, limits and frames.

use nalgebra::Isometry3;

use super::{JoinLimits, MotionLimits};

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
