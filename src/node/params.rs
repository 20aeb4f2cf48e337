//! The node's parameters, from one table ([`node_params!`]): each row gives
//! the typed field of [`NodeParams`], its default, unit, range, meaning and
//! whether it may change at run time. From the table come the struct, the
//! defaults, the ROS declarations, validation (at start-up and on every set,
//! with a message that names the parameter) and the table in docs/node.md — the Rust
//! form of MoveIt Servo's `generate_parameter_library`.
//!
//! Loaded from `config/pmf_node.yaml` (ROS parameters file layout).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use ros2_client::parameters::{NumericRange, ParameterDescriptor};
use ros2_client::ParameterValue;

use super::bus::Middleware;
use super::qos_overrides;
use pmf::guidance::{GuidanceParams, JoinLimits, MotionLimits};
use pmf::task::QUATERNION_NORM_TOL;

/// Longest string parameter (bytes): a path or a topic name, never more.
pub const MAX_STRING_BYTES: usize = 4096;

/// A pose parameter: `[x, y, z, qx, qy, qz, qw]` (metres, unit quaternion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseParam(pub [f64; 7]);

impl PoseParam {
    /// The identity pose.
    pub const IDENTITY: PoseParam = PoseParam([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);

    /// As an isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        let a = self.0;
        Isometry3::from_parts(
            Translation3::new(a[0], a[1], a[2]),
            UnitQuaternion::new_normalize(Quaternion::new(a[6], a[3], a[4], a[5])),
        )
    }
}

/// The range a numeric parameter must lie in (inclusive), in its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range(pub f64, pub f64);

/// A parameter type: how it crosses the ROS parameter interface.
pub trait ParamType: Sized + Clone {
    /// Type name in messages and docs/node.md.
    const KIND: &'static str;
    /// As a ROS parameter value.
    fn to_value(&self) -> ParameterValue;
    /// From a ROS parameter value (an integer is accepted for a double):
    /// `Err` names what is wrong.
    fn from_value(v: &ParameterValue, range: Option<Range>, unit: &str) -> Result<Self, String>;
    /// As written in the table in docs/node.md.
    fn show(&self) -> String;
}

fn kind_of(v: &ParameterValue) -> &'static str {
    match v {
        ParameterValue::Boolean(_) => "bool",
        ParameterValue::Integer(_) => "integer",
        ParameterValue::Double(_) => "double",
        ParameterValue::String(_) => "string",
        ParameterValue::DoubleArray(_) => "double array",
        ParameterValue::StringArray(_) => "string array",
        _ => "other",
    }
}

fn wrong_kind<T: ParamType>(v: &ParameterValue) -> String {
    format!("must be a {}, got a {}", T::KIND, kind_of(v))
}

impl ParamType for f64 {
    const KIND: &'static str = "double";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::Double(*self)
    }
    fn from_value(v: &ParameterValue, range: Option<Range>, unit: &str) -> Result<Self, String> {
        let x = match v {
            ParameterValue::Double(x) => *x,
            ParameterValue::Integer(i) => *i as f64,
            other => return Err(wrong_kind::<f64>(other)),
        };
        match range {
            Some(Range(lo, hi)) if !(x.is_finite() && x >= lo && x <= hi) => {
                Err(format!("= {x} is out of range [{lo}, {hi}] {unit}"))
            }
            _ => Ok(x),
        }
    }
    fn show(&self) -> String {
        format!("{self}")
    }
}

impl ParamType for bool {
    const KIND: &'static str = "bool";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::Boolean(*self)
    }
    fn from_value(v: &ParameterValue, _: Option<Range>, _: &str) -> Result<Self, String> {
        match v {
            ParameterValue::Boolean(b) => Ok(*b),
            other => Err(wrong_kind::<bool>(other)),
        }
    }
    fn show(&self) -> String {
        format!("{self}")
    }
}

impl ParamType for String {
    const KIND: &'static str = "string";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::String(self.clone())
    }
    fn from_value(v: &ParameterValue, _: Option<Range>, _: &str) -> Result<Self, String> {
        match v {
            ParameterValue::String(s) if s.len() > MAX_STRING_BYTES => Err(format!(
                "is {} bytes long, more than the limit of {MAX_STRING_BYTES}",
                s.len()
            )),
            ParameterValue::String(s) => Ok(s.clone()),
            other => Err(wrong_kind::<String>(other)),
        }
    }
    fn show(&self) -> String {
        format!("`\"{self}\"`")
    }
}

impl ParamType for PoseParam {
    const KIND: &'static str = "double array";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::DoubleArray(self.0.to_vec())
    }
    fn from_value(v: &ParameterValue, _: Option<Range>, _: &str) -> Result<Self, String> {
        let ParameterValue::DoubleArray(a) = v else {
            return Err(wrong_kind::<PoseParam>(v));
        };
        let a: [f64; 7] = a
            .as_slice()
            .try_into()
            .ok()
            .filter(|a: &[f64; 7]| a.iter().all(|x| x.is_finite()))
            .ok_or_else(|| format!("must be 7 finite numbers, got {a:?}"))?;
        let n = (a[3] * a[3] + a[4] * a[4] + a[5] * a[5] + a[6] * a[6]).sqrt();
        if (n - 1.0).abs() > QUATERNION_NORM_TOL {
            return Err(format!(": quaternion (elements 3..7) has norm {n}, not 1"));
        }
        Ok(PoseParam(a))
    }
    fn show(&self) -> String {
        format!("{:?}", self.0)
    }
}

impl ParamType for i64 {
    const KIND: &'static str = "integer";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::Integer(*self)
    }
    fn from_value(v: &ParameterValue, range: Option<Range>, unit: &str) -> Result<Self, String> {
        let ParameterValue::Integer(i) = v else {
            return Err(wrong_kind::<i64>(v));
        };
        match range {
            Some(Range(lo, hi)) if !((*i as f64) >= lo && (*i as f64) <= hi) => {
                Err(format!("= {i} is out of range [{lo}, {hi}] {unit}"))
            }
            _ => Ok(*i),
        }
    }
    fn show(&self) -> String {
        format!("{self}")
    }
}

/// Fixed objects mapped to TF frames: `object=frame` entries (a string
/// array on the ROS side), objects unique.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameMap(pub Vec<(String, String)>);

impl FrameMap {
    /// The frame of fixed object `object`, if it is mapped.
    pub fn frame_of(&self, object: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(o, _)| o == object)
            .map(|(_, f)| f.as_str())
    }

    /// As `object=frame` strings.
    pub fn entries(&self) -> Vec<String> {
        self.0.iter().map(|(o, f)| format!("{o}={f}")).collect()
    }
}

/// Most entries of a string array parameter.
pub const MAX_ARRAY_ENTRIES: usize = 1024;

impl ParamType for FrameMap {
    const KIND: &'static str = "string array";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::StringArray(self.entries())
    }
    fn from_value(v: &ParameterValue, _: Option<Range>, _: &str) -> Result<Self, String> {
        let entries: &[String] = match v {
            ParameterValue::StringArray(a) => a,
            // An empty YAML list or `[]` arrives without an element type.
            ParameterValue::DoubleArray(a) if a.is_empty() => &[],
            other => return Err(wrong_kind::<FrameMap>(other)),
        };
        if entries.len() > MAX_ARRAY_ENTRIES {
            return Err(format!(
                "has {} entries, more than the limit of {MAX_ARRAY_ENTRIES}",
                entries.len()
            ));
        }
        let mut map = FrameMap::default();
        for (i, e) in entries.iter().enumerate() {
            let pair = e
                .split_once('=')
                .map(|(o, f)| (o.trim(), f.trim()))
                .filter(|(o, f)| !o.is_empty() && !f.is_empty() && !f.contains('='));
            let Some((object, frame)) = pair else {
                return Err(format!(
                    "[{i}] = '{e}' is not 'object=frame' (a fixed object id, '=', a TF frame id)"
                ));
            };
            if e.len() > MAX_STRING_BYTES {
                return Err(format!("[{i}] is longer than {MAX_STRING_BYTES} bytes"));
            }
            if map.frame_of(object).is_some() {
                return Err(format!("[{i}]: object '{object}' is mapped twice"));
            }
            map.0.push((object.to_string(), frame.to_string()));
        }
        Ok(map)
    }
    fn show(&self) -> String {
        format!("{:?}", self.entries())
    }
}

/// How services correlate a reply with its request on the wire (the
/// `service_mapping` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServiceMapping {
    /// The request's sample identity in the inline QoS (rmw_fastrtps, and
    /// rmw_connextdds in its extended mode).
    Enhanced,
    /// A 16-byte header in the payload (rmw_cyclonedds).
    Cyclone,
}

impl ServiceMapping {
    /// ros2-client's name for it.
    pub fn ros2_client(self) -> ros2_client::dds::ServiceMapping {
        match self {
            ServiceMapping::Enhanced => ros2_client::dds::ServiceMapping::Enhanced,
            ServiceMapping::Cyclone => ros2_client::dds::ServiceMapping::Cyclone,
        }
    }

    /// As the parameter spells it.
    pub fn name(self) -> &'static str {
        match self {
            ServiceMapping::Enhanced => "enhanced",
            ServiceMapping::Cyclone => "cyclone",
        }
    }
}

impl ParamType for ServiceMapping {
    const KIND: &'static str = "string";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::String(self.name().into())
    }
    fn from_value(v: &ParameterValue, _: Option<Range>, _: &str) -> Result<Self, String> {
        match v {
            ParameterValue::String(s) if s == "enhanced" => Ok(ServiceMapping::Enhanced),
            ParameterValue::String(s) if s == "cyclone" => Ok(ServiceMapping::Cyclone),
            ParameterValue::String(s) => Err(format!(
                "= '{}' is neither 'enhanced' nor 'cyclone'",
                s.chars().take(64).collect::<String>()
            )),
            other => Err(wrong_kind::<ServiceMapping>(other)),
        }
    }
    fn show(&self) -> String {
        format!("`\"{}\"`", self.name())
    }
}

/// One parameter's definition (for declaration and docs/node.md).
#[derive(Debug, Clone)]
pub struct ParamDef {
    /// Name.
    pub name: &'static str,
    /// Type name.
    pub kind: &'static str,
    /// Unit ("" when none).
    pub unit: &'static str,
    /// Valid range for numbers (inclusive); array parameters state their
    /// length in the unit.
    pub range: Option<Range>,
    /// Meaning.
    pub doc: &'static str,
    /// Can it change while running (otherwise: read at start-up).
    pub dynamic: bool,
}

/// Declares [`NodeParams`] from one table: `name: Type = default, "unit",
/// range, dynamic|startup, "meaning";`.
macro_rules! node_params {
    ($( $name:ident : $ty:ty = $default:expr, $unit:literal, $range:expr, $when:ident, $doc:literal; )*) => {
        /// Every parameter of the node, typed. Defaults are the table's.
        #[derive(Debug, Clone, PartialEq)]
        pub struct NodeParams {
            $( #[doc = $doc] #[doc = concat!("Unit: ", $unit, ".")] pub $name: $ty, )*
        }

        impl Default for NodeParams {
            fn default() -> Self {
                NodeParams { $( $name: $default, )* }
            }
        }

        /// The definitions, in table order.
        pub const DEFINITIONS: &[ParamDef] = &[
            $( ParamDef {
                name: stringify!($name),
                kind: <$ty as ParamType>::KIND,
                unit: $unit,
                range: $range,
                doc: $doc,
                dynamic: node_params!(@dynamic $when),
            }, )*
        ];

        impl NodeParams {
            /// Sets parameter `name` from a ROS value, checking its type and
            /// range; the error names the parameter.
            pub fn set(&mut self, name: &str, value: &ParameterValue) -> Result<(), String> {
                match name {
                    $( stringify!($name) => {
                        let range: Option<Range> = $range;
                        self.$name = <$ty as ParamType>::from_value(value, range, $unit)
                            .map_err(|e| format!("parameter '{name}' {e}"))?;
                        Ok(())
                    } )*
                    // Kept apart ([`QosOverrides`]), read at start-up.
                    n if n.starts_with(qos_overrides::PREFIX) => Ok(()),
                    _ => Err(format!("unknown parameter '{name}'")),
                }
            }

            /// Every parameter as a ROS value, in table order.
            pub fn values(&self) -> Vec<(&'static str, ParameterValue)> {
                vec![ $( (stringify!($name), self.$name.to_value()), )* ]
            }

            /// Each parameter's value as written in docs/node.md.
            fn shown(&self) -> Vec<String> {
                vec![ $( self.$name.show(), )* ]
            }
        }
    };
    (@dynamic dynamic) => { true };
    (@dynamic startup) => { false };
}

const fn r(lo: f64, hi: f64) -> Option<Range> {
    Some(Range(lo, hi))
}

node_params! {
    task_file: String = String::new(), "", None, startup,
        "Task (YAML, same format as the CLI) made active at start-up; empty: none. Relative paths are relative to the working directory.";
    frame_id: String = "world".into(), "", None, startup,
        "Frame of the task (world) frame, used in published headers.";
    master_pose_topic: String = "master_pose".into(), "", None, startup,
        "geometry_msgs/PoseStamped of the master (operator) device.";
    master_frame_id: String = String::new(), "", None, dynamic,
        "Expected header.frame_id of master poses; others are dropped and counted. Empty: accept any.";
    fixed_pose_topic: String = "fixed_object_poses".into(), "", None, startup,
        "geometry_msgs/PoseStamped of fixed objects; header.frame_id names the object.";
    target_pose_topic: String = "target_pose".into(), "", None, startup,
        "geometry_msgs/PoseStamped: projected target pose of the slave tool.";
    wrench_topic: String = "guidance_wrench".into(), "", None, startup,
        "geometry_msgs/WrenchStamped: guidance wrench for the master, in the master frame.";
    status_topic: String = "guidance_status".into(), "", None, startup,
        "pmf_msgs/GuidanceStatus.";
    marker_topic: String = "subspace_markers".into(), "", None, startup,
        "visualization_msgs/MarkerArray of the active subspace.";
    operator_present_topic: String = "operator_present".into(), "", None, startup,
        "std_msgs/Bool: the clutch (dead-man). False: zero wrench, the target held while the master moves; true again: re-indexed, the target continues from where it was.";
    loop_rate_hz: f64 = 1000.0, "Hz", r(1.0, 10000.0), startup,
        "Guidance loop rate: the watchdog and keep-alive (stale ramp, status, publishing when no input comes).";
    publish_on_input: bool = true, "", None, startup,
        "Event-driven output: a new master sample is projected and its target and wrench published at once, not at the next tick.";
    status_rate_hz: f64 = 20.0, "Hz", r(0.1, 1000.0), startup,
        "Status rate (guidance_status).";
    diagnostics_period_s: f64 = 1.0, "s", r(0.01, 60.0), startup,
        "Period of /diagnostics (diagnostic_updater's default): the guidance, TF placement, and the loop's and the master input's rates as FrequencyStatus reports them; sent on the first status tick at or after each period.";
    master_timeout_s: f64 = 0.1, "s", r(0.001, 10.0), dynamic,
        "Master pose older than this is stale: the wrench ramps to zero.";
    watchdog_ramp_s: f64 = 0.2, "s", r(0.0, 10.0), dynamic,
        "Time for the wrench to ramp to zero once the master pose is stale.";
    engage_ramp_s: f64 = 0.3, "s", r(0.0, 10.0), dynamic,
        "Time for the wrench to blend from what it was to the new pull at every engagement (enable, first sample, master back from stale, new task, branch or re-solve): no kick.";
    alignment_gate_rad: f64 = 0.0, "rad", r(0.0, 3.15), dynamic,
        "Clutch re-engagement: 0 re-indexes the whole pose; above 0, only the translation, and following resumes once the master's orientation is within this angle of the held target's.";
    tank_capacity_j: f64 = 5.0, "J", r(0.0, 1000.0), dynamic,
        "Energy tank: the fixture injects into the device at most what the tank holds; it fills with what the operator dissipates into the fixture, up to this. 0: no tank.";
    tank_power_limit_w: f64 = 10.0, "W", r(0.0, 1.0e4), dynamic,
        "Most power the fixture may inject into the device.";
    device_damping: f64 = 0.0, "N·s/m", r(0.0, 1.0e4), dynamic,
        "The device's own translational damping b; above 0 it caps stiffness_linear at 2 (b − damping_linear) / loop period (Colgate and Brown). 0: unknown, no cap.";
    rate_cutoff_hz: f64 = 30.0, "Hz", r(0.0, 1000.0), dynamic,
        "Cut-off of the low-pass on the error rate the damping acts on (0: unfiltered); the rate restarts from zero after a gap of 50 ms.";
    target_max_linear_speed: f64 = 0.25, "m/s", r(0.0, 100.0), dynamic,
        "Largest speed of the published target (0: no limit); it moves toward the projected target along the subspace within the six target_max_* limits, as norms on the grid of its targets (one per loop period).";
    target_max_angular_speed: f64 = 0.8, "rad/s", r(0.0, 1000.0), dynamic,
        "Largest angular speed of the published target (0: no limit).";
    target_max_linear_accel: f64 = 1.0, "m/s²", r(0.0, 1.0e4), dynamic,
        "Largest acceleration of the published target (0: no limit).";
    target_max_angular_accel: f64 = 2.0, "rad/s²", r(0.0, 1.0e5), dynamic,
        "Largest angular acceleration of the published target (0: no limit); the FR3's joints allow 10 rad/s², which a turn of the flange nearly spends on one wrist joint, and the elbow takes the linear and angular parts together.";
    target_max_linear_jerk: f64 = 500.0, "m/s³", r(0.0, 1.0e6), dynamic,
        "Largest jerk of the published target (0: no limit); the FR3 allows 4500 at the flange and 5000 rad/s³ per joint, which the elbow reaches first.";
    target_max_angular_jerk: f64 = 1000.0, "rad/s³", r(0.0, 1.0e7), dynamic,
        "Largest angular jerk of the published target (0: no limit); the FR3 allows 8500 at the flange and 5000 rad/s³ per joint.";
    join_distance_m: f64 = 0.02, "m", r(0.0, 10.0), dynamic,
        "A new subspace (task, branch, re-solve) within this of the target (and join_angle_rad) is joined within the limits; farther, the target stops and waits for the operator to re-engage (clutch or enable).";
    join_angle_rad: f64 = 0.1, "rad", r(0.0, 3.15), dynamic,
        "See join_distance_m: the rotational distance.";
    stiffness_linear: f64 = 200.0, "N/m", r(0.0, 1.0e5), dynamic,
        "Spring gain of the translational pull toward the subspace.";
    stiffness_angular: f64 = 2.0, "N·m/rad", r(0.0, 1.0e3), dynamic,
        "Spring gain of the rotational pull.";
    damping_linear: f64 = 5.0, "N·s/m", r(0.0, 1.0e4), dynamic,
        "Damping of the translational pull (on the approach speed).";
    damping_angular: f64 = 0.05, "N·m·s/rad", r(0.0, 1.0e2), dynamic,
        "Damping of the rotational pull.";
    max_force: f64 = 10.0, "N", r(0.0, 1.0e3), dynamic,
        "Saturation of the force norm.";
    max_torque: f64 = 1.0, "N·m", r(0.0, 1.0e2), dynamic,
        "Saturation of the torque norm.";
    motion_scale: f64 = 1.0, "", r(1.0e-3, 1.0e3), dynamic,
        "Scale from master motion to task-frame motion.";
    master_to_task: PoseParam = PoseParam::IDENTITY, "m, quaternion x y z w", None, dynamic,
        "Pose of the master base frame in the task frame.";
    tool_to_mobile: PoseParam = PoseParam::IDENTITY, "m, quaternion x y z w", None, dynamic,
        "Grasp: pose of the mobile object frame in the slave tool frame.";
    use_sim_time: bool = false, "", None, dynamic,
        "Stamp what the node writes (status, diagnostics, markers, TF, and targets and wrenches of a master that stamps nothing) with the latest /clock (rosgraph_msgs/Clock) instead of the wall clock; zero stamps and a warning in the status until the first /clock. The loop keeps its period on the steady clock, and staleness is measured on arrival time.";
    sensor_data_qos: bool = true, "", None, startup,
        "The master pose subscription best effort with depth 5 (it takes best-effort and reliable writers); false: reliable, depth 100. The target and the wrench are always published reliable, depth 10, without blocking the loop (reliable and best-effort readers both match).";
    guidance_enabled: bool = true, "", None, dynamic,
        "Guidance on at start-up (also the enable_guidance service).";
    fixed_object_frames: FrameMap = FrameMap::default(), "", None, dynamic,
        "Fixed objects whose pose comes from TF, as 'object=frame' entries: each mapped object of the active task is placed at the frame's pose in frame_id (chains of /tf and /tf_static composed) and the task re-solved when it changes. An unknown frame or a chain that does not connect is reported in the status, /diagnostics and the log. Empty: none (poses from the task and fixed_pose_topic).";
    target_frame_id: String = "pmf_target".into(), "", None, startup,
        "The target pose is also broadcast on /tf as this frame (child of frame_id). Empty: not broadcast.";
    service_mapping: ServiceMapping = ServiceMapping::Enhanced, "", None, startup,
        "How every service of the node (its own and the parameter services) pairs replies with requests: 'enhanced' for rmw_fastrtps clients (rclpy and rclcpp on Fast DDS, the ROS 2 default), 'cyclone' for rmw_cyclonedds clients. Topics work with both.";
    middleware: Middleware = Middleware::Auto, "", None, startup,
        "The transport: 'dds' (RTPS, as rmw_fastrtps and rmw_cyclonedds), 'zenoh' (rmw_zenoh's protocol: a peer of the Zenoh router at tcp/localhost:7447 unless ZENOH_SESSION_CONFIG_URI or ZENOH_CONFIG_OVERRIDE say otherwise), or 'auto': zenoh when RMW_IMPLEMENTATION=rmw_zenoh_cpp, dds otherwise.";
    target_frame_decimation: i64 = 10, "", r(1.0, 1000.0), startup,
        "Broadcast every Nth published target on /tf (1: every target, the loop rate; 10 at 1 kHz: 100 Hz).";
    max_incoming_message_bytes: i64 = 1_048_576, "bytes", r(65_536.0, 1.0e9), startup,
        "Largest message or request the node takes from DDS: a larger one is refused before it is assembled, so none of it is held (the sample is marked not available, which ends its repair, and logged once). A valid request, even a task at every limit (64 constraints, 256 elements, 256-byte names), is a few hundred kB.";
}

impl From<&NodeParams> for GuidanceParams {
    fn from(p: &NodeParams) -> Self {
        GuidanceParams {
            stiffness_linear: p.stiffness_linear,
            stiffness_angular: p.stiffness_angular,
            damping_linear: p.damping_linear,
            damping_angular: p.damping_angular,
            max_force: p.max_force,
            max_torque: p.max_torque,
            master_timeout: p.master_timeout_s,
            watchdog_ramp: p.watchdog_ramp_s,
            engage_ramp: p.engage_ramp_s,
            rate_cutoff: p.rate_cutoff_hz,
            alignment_gate: p.alignment_gate_rad,
            tank_capacity: p.tank_capacity_j,
            tank_power_limit: p.tank_power_limit_w,
            device_damping: p.device_damping,
            period: 1.0 / p.loop_rate_hz,
            limits: MotionLimits {
                linear_speed: p.target_max_linear_speed,
                angular_speed: p.target_max_angular_speed,
                linear_accel: p.target_max_linear_accel,
                angular_accel: p.target_max_angular_accel,
                linear_jerk: p.target_max_linear_jerk,
                angular_jerk: p.target_max_angular_jerk,
            },
            join: JoinLimits {
                distance: p.join_distance_m,
                angle: p.join_angle_rad,
            },
            master_to_task: p.master_to_task.isometry(),
            motion_scale: p.motion_scale,
            tool_to_mobile: p.tool_to_mobile.isometry(),
        }
    }
}

/// Checks `value` for parameter `name` without applying it (the ROS
/// parameter validator): the message names the parameter. Once the node
/// runs (`running`), a start-up-only parameter is refused (it would be
/// reported set and change nothing): set it in the parameters file.
pub fn validate(
    current: &NodeParams,
    name: &str,
    value: &ParameterValue,
    running: bool,
) -> Result<(), String> {
    if name.starts_with(qos_overrides::PREFIX) {
        if running {
            return Err(format!(
                "parameter '{name}' is read at start-up only (a QoS override); set it in the parameters file and restart"
            ));
        }
        return qos_overrides::check(name, value);
    }
    if let Some(d) = DEFINITIONS.iter().find(|d| d.name == name) {
        if running && !d.dynamic {
            return Err(format!(
                "parameter '{name}' is read at start-up only; set it in the parameters file and restart"
            ));
        }
    }
    current.clone().set(name, value)
}

/// The ROS descriptor of parameter `d` (current value `value`): its
/// meaning with the unit, its range (`floating_point_range` with step 0,
/// `integer_range` with step 1), read-only when it is read at start-up
/// only, and what a string must be, for `describe_parameters`,
/// `ros2 param describe` and rqt_reconfigure.
pub fn descriptor(d: &ParamDef, value: &ParameterValue) -> ParameterDescriptor {
    let unit = match d.unit {
        "" => String::new(),
        u => format!(" Unit: {u}."),
    };
    let range = match (d.kind, d.range) {
        ("double", Some(Range(lo, hi))) => NumericRange::FloatingPointRange {
            from_value: lo,
            to_value: hi,
            step: 0.0,
        },
        ("integer", Some(Range(lo, hi))) => NumericRange::IntegerRange {
            from_value: lo as i64,
            to_value: hi as i64,
            step: 1,
        },
        _ => NumericRange::NotSpecified,
    };
    let additional_constraints = match (d.name, d.kind) {
        ("service_mapping", _) => "one of: enhanced, cyclone".to_string(),
        ("middleware", _) => "one of: auto, dds, zenoh".to_string(),
        (_, "double array") => format!("7 values: {}", d.unit),
        (_, "string array") if d.name == "fixed_object_frames" => {
            "entries 'object=frame', each object once".to_string()
        }
        _ => String::new(),
    };
    ParameterDescriptor {
        name: d.name.to_string(),
        param_type: value.to_parameter_type(),
        description: format!("{}{unit}", d.doc),
        additional_constraints,
        read_only: !d.dynamic,
        dynamic_typing: false,
        range,
    }
}

/// A markdown table of every parameter, for docs/node.md.
pub fn markdown_table() -> String {
    let mut o = String::from(
        "| parameter | type | default | unit | range | meaning |\n|---|---|---|---|---|---|\n",
    );
    let defaults = NodeParams::default().shown();
    for (d, default) in DEFINITIONS.iter().zip(defaults) {
        let range = match (d.kind, d.range) {
            ("double array", _) => "7 values".to_string(),
            (_, Some(Range(lo, hi))) => format!("[{lo}, {hi}]"),
            _ => String::new(),
        };
        let dynamic = if d.dynamic { "" } else { " (start-up only)" };
        o.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {}{} |\n",
            d.name, d.kind, default, d.unit, range, d.doc, dynamic
        ));
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parameter_table_in_the_docs_is_this_one() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/node.md");
        let docs = std::fs::read_to_string(path).unwrap();
        assert!(
            docs.contains(&markdown_table()),
            "docs/node.md's parameter table differs from `pmf_node --params-table`: paste its output there"
        );
    }

    #[test]
    fn every_definition_round_trips_through_its_ros_value() {
        let p = NodeParams::default();
        let values = p.values();
        assert_eq!(values.len(), DEFINITIONS.len());
        let mut q = NodeParams::default();
        for (name, v) in &values {
            q.set(name, v).unwrap();
        }
        assert_eq!(p, q);
    }

    #[test]
    fn a_bad_value_names_the_parameter_and_changes_nothing() {
        let p = NodeParams::default();
        let e = validate(&p, "max_force", &ParameterValue::Double(-1.0), true).unwrap_err();
        assert!(e.contains("max_force") && e.contains("out of range"), "{e}");
        let e = validate(&p, "max_forse", &ParameterValue::Double(1.0), true).unwrap_err();
        assert!(e.contains("unknown parameter 'max_forse'"), "{e}");
        let e = validate(&p, "stiffness_linear", &ParameterValue::Boolean(true), true).unwrap_err();
        assert!(e.contains("must be a double"), "{e}");
        let bad_quat = ParameterValue::DoubleArray(vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0]);
        let e = validate(&p, "master_to_task", &bad_quat, true).unwrap_err();
        assert!(e.contains("norm"), "{e}");
        assert!(validate(&p, "max_force", &ParameterValue::Integer(5), true).is_ok());
        let e = validate(&p, "loop_rate_hz", &ParameterValue::Double(500.0), true).unwrap_err();
        assert!(validate(&p, "loop_rate_hz", &ParameterValue::Double(500.0), false).is_ok());
        assert!(e.contains("start-up only"), "{e}");
        let frames =
            |v: &[&str]| ParameterValue::StringArray(v.iter().map(|s| s.to_string()).collect());
        let mut q = p.clone();
        q.set(
            "fixed_object_frames",
            &frames(&["table = table_link", "wall=wall"]),
        )
        .unwrap();
        assert_eq!(q.fixed_object_frames.frame_of("table"), Some("table_link"));
        for bad in [&["table"][..], &["=x"], &["a=b=c"], &["a=x", "a=y"]] {
            let e = validate(&p, "fixed_object_frames", &frames(bad), true).unwrap_err();
            assert!(e.contains("fixed_object_frames"), "{e}");
        }
        let e = validate(
            &p,
            "target_frame_decimation",
            &ParameterValue::Integer(0),
            false,
        )
        .unwrap_err();
        assert!(e.contains("out of range"), "{e}");
        let long = ParameterValue::String("x".repeat(MAX_STRING_BYTES + 1));
        let e = validate(&p, "master_frame_id", &long, true).unwrap_err();
        assert!(e.contains("master_frame_id") && e.contains("limit"), "{e}");
    }
}
