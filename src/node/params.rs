//! The node's parameters: one table with name, type, default, unit, range
//! and meaning. Loaded from `config/pmf_node.yaml` (ROS parameters file
//! layout), declared as ROS parameters, validated at start-up and on every
//! set with a message that names the parameter.

use ros2_client::ParameterValue;
use std::collections::BTreeMap;

/// One parameter's definition.
#[derive(Debug, Clone)]
pub struct ParamDef {
    /// Name.
    pub name: &'static str,
    /// Default value.
    pub default: ParameterValue,
    /// Unit ("" when none).
    pub unit: &'static str,
    /// Valid range for numbers (inclusive), or array length for arrays.
    pub range: Option<(f64, f64)>,
    /// Meaning.
    pub doc: &'static str,
    /// Can it change while running (otherwise: read at start-up).
    pub dynamic: bool,
}

fn d(
    name: &'static str,
    v: f64,
    unit: &'static str,
    lo: f64,
    hi: f64,
    dynamic: bool,
    doc: &'static str,
) -> ParamDef {
    ParamDef {
        name,
        default: ParameterValue::Double(v),
        unit,
        range: Some((lo, hi)),
        doc,
        dynamic,
    }
}

fn s(name: &'static str, v: &str, doc: &'static str) -> ParamDef {
    ParamDef {
        name,
        default: ParameterValue::String(v.into()),
        unit: "",
        range: None,
        doc,
        dynamic: false,
    }
}

/// Every parameter.
pub fn definitions() -> Vec<ParamDef> {
    vec![
        s("task_file", "", "Task (YAML, same format as the CLI) made active at start-up; empty: none. Relative paths are relative to the working directory."),
        s("frame_id", "world", "Frame of the task (world) frame, used in published headers."),
        s("master_pose_topic", "master_pose", "geometry_msgs/PoseStamped of the master (operator) device."),
        ParamDef {
            name: "master_frame_id",
            default: ParameterValue::String(String::new()),
            unit: "",
            range: None,
            doc: "Expected header.frame_id of master poses; others are dropped and counted. Empty: accept any.",
            dynamic: true,
        },
        s("fixed_pose_topic", "fixed_object_poses", "geometry_msgs/PoseStamped of fixed objects; header.frame_id names the object."),
        s("target_pose_topic", "target_pose", "geometry_msgs/PoseStamped: projected target pose of the slave tool."),
        s("wrench_topic", "guidance_wrench", "geometry_msgs/WrenchStamped: guidance wrench for the master, in the master frame."),
        s("status_topic", "guidance_status", "pmf_msgs/GuidanceStatus."),
        s("marker_topic", "subspace_markers", "visualization_msgs/MarkerArray of the active subspace."),
        d("loop_rate_hz", 1000.0, "Hz", 1.0, 10000.0, false, "Guidance loop rate."),
        d("status_rate_hz", 20.0, "Hz", 0.1, 1000.0, false, "Status and diagnostics rate."),
        d("master_timeout_s", 0.1, "s", 0.001, 10.0, true, "Master pose older than this is stale: the wrench ramps to zero."),
        d("watchdog_ramp_s", 0.2, "s", 0.0, 10.0, true, "Time for the wrench to ramp to zero once the master pose is stale."),
        d("stiffness_linear", 200.0, "N/m", 0.0, 1.0e5, true, "Spring gain of the translational pull toward the subspace."),
        d("stiffness_angular", 2.0, "N·m/rad", 0.0, 1.0e3, true, "Spring gain of the rotational pull."),
        d("damping_linear", 5.0, "N·s/m", 0.0, 1.0e4, true, "Damping of the translational pull (on the approach speed)."),
        d("damping_angular", 0.05, "N·m·s/rad", 0.0, 1.0e2, true, "Damping of the rotational pull."),
        d("max_force", 10.0, "N", 0.0, 1.0e3, true, "Saturation of the force norm."),
        d("max_torque", 1.0, "N·m", 0.0, 1.0e2, true, "Saturation of the torque norm."),
        d("motion_scale", 1.0, "", 1.0e-3, 1.0e3, true, "Scale from master motion to task-frame motion."),
        ParamDef {
            name: "master_to_task",
            default: ParameterValue::DoubleArray(vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
            unit: "m, quaternion x y z w",
            range: Some((7.0, 7.0)),
            doc: "Pose of the master base frame in the task frame.",
            dynamic: true,
        },
        ParamDef {
            name: "tool_to_mobile",
            default: ParameterValue::DoubleArray(vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
            unit: "m, quaternion x y z w",
            range: Some((7.0, 7.0)),
            doc: "Grasp: pose of the mobile object frame in the slave tool frame.",
            dynamic: true,
        },
        ParamDef {
            name: "sensor_data_qos",
            default: ParameterValue::Boolean(true),
            unit: "",
            range: None,
            doc: "High-rate streams (master, target, wrench) best effort with depth 5; false: reliable, depth 100.",
            dynamic: false,
        },
        ParamDef {
            name: "guidance_enabled",
            default: ParameterValue::Boolean(true),
            unit: "",
            range: None,
            doc: "Guidance on at start-up (also the enable_guidance service).",
            dynamic: true,
        },
    ]
}

fn kind_name(v: &ParameterValue) -> &'static str {
    match v {
        ParameterValue::Boolean(_) => "bool",
        ParameterValue::Integer(_) => "integer",
        ParameterValue::Double(_) => "double",
        ParameterValue::String(_) => "string",
        ParameterValue::DoubleArray(_) => "double array",
        _ => "other",
    }
}

/// Checks `value` for parameter `name`; the message names the parameter.
pub fn validate(name: &str, value: &ParameterValue) -> Result<(), String> {
    if name == "use_sim_time" {
        return Ok(());
    }
    let defs = definitions();
    let Some(def) = defs.iter().find(|d| d.name == name) else {
        return Err(format!("unknown parameter '{name}'"));
    };
    let value = match (value, &def.default) {
        (ParameterValue::Integer(i), ParameterValue::Double(_)) => {
            ParameterValue::Double(*i as f64)
        }
        (v, _) => v.clone(),
    };
    if std::mem::discriminant(&value) != std::mem::discriminant(&def.default) {
        return Err(format!(
            "parameter '{name}' must be a {}, got a {}",
            kind_name(&def.default),
            kind_name(&value)
        ));
    }
    match (&value, def.range) {
        (ParameterValue::Double(x), Some((lo, hi))) if !(x.is_finite() && *x >= lo && *x <= hi) => {
            Err(format!(
                "parameter '{name}' = {x} is out of range [{lo}, {hi}] {}",
                def.unit
            ))
        }
        (ParameterValue::DoubleArray(v), Some((lo, _)))
            if v.len() != lo as usize || v.iter().any(|x| !x.is_finite()) =>
        {
            Err(format!(
                "parameter '{name}' must be {} finite numbers, got {v:?}",
                lo as usize
            ))
        }
        (ParameterValue::DoubleArray(v), Some(_)) => {
            let n = (v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]).sqrt();
            if (n - 1.0).abs() > crate::task::QUATERNION_NORM_TOL {
                Err(format!(
                    "parameter '{name}': quaternion (elements 3..7) has norm {n}, not 1"
                ))
            } else {
                Ok(())
            }
        }
        _ => Ok(()),
    }
}

/// Parameter values: defaults overridden by a parameters file.
pub type Values = BTreeMap<String, ParameterValue>;

/// The defaults.
pub fn defaults() -> Values {
    definitions()
        .into_iter()
        .map(|d| (d.name.to_string(), d.default))
        .collect()
}

fn from_yaml(v: &serde_yaml::Value) -> Option<ParameterValue> {
    use serde_yaml::Value as Y;
    Some(match v {
        Y::Bool(b) => ParameterValue::Boolean(*b),
        Y::Number(n) if n.is_i64() => ParameterValue::Integer(n.as_i64()?),
        Y::Number(n) => ParameterValue::Double(n.as_f64()?),
        Y::String(s) => ParameterValue::String(s.clone()),
        Y::Sequence(seq) => {
            ParameterValue::DoubleArray(seq.iter().map(|x| x.as_f64()).collect::<Option<Vec<_>>>()?)
        }
        _ => return None,
    })
}

/// Loads `node_name: ros__parameters: {…}` from a parameters file over the
/// defaults, validating each value.
pub fn load(path: &std::path::Path, node_name: &str) -> Result<Values, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let doc: serde_yaml::Value =
        serde_yaml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let section = doc
        .get(node_name)
        .or_else(|| doc.get(format!("/{node_name}")))
        .or_else(|| doc.get("/**"))
        .and_then(|n| n.get("ros__parameters"))
        .ok_or_else(|| {
            format!(
                "{}: no '{node_name}: ros__parameters:' section",
                path.display()
            )
        })?;
    let map = section
        .as_mapping()
        .ok_or_else(|| format!("{}: ros__parameters is not a mapping", path.display()))?;
    let mut values = defaults();
    for (k, v) in map {
        let name = k
            .as_str()
            .ok_or_else(|| format!("{}: parameter name is not a string", path.display()))?;
        let pv = from_yaml(v).ok_or_else(|| {
            format!(
                "{}: parameter '{name}' has an unsupported value",
                path.display()
            )
        })?;
        validate(name, &pv).map_err(|e| format!("{}: {e}", path.display()))?;
        let pv = match (&pv, values.get(name)) {
            (ParameterValue::Integer(i), Some(ParameterValue::Double(_))) => {
                ParameterValue::Double(*i as f64)
            }
            _ => pv,
        };
        values.insert(name.to_string(), pv);
    }
    Ok(values)
}

/// A markdown table of every parameter, for the README.
pub fn markdown_table() -> String {
    let mut o = String::from(
        "| parameter | type | default | unit | range | meaning |\n|---|---|---|---|---|---|\n",
    );
    for d in definitions() {
        let default = match &d.default {
            ParameterValue::Double(x) => format!("{x}"),
            ParameterValue::String(s) => format!("`\"{s}\"`"),
            ParameterValue::Boolean(b) => format!("{b}"),
            ParameterValue::DoubleArray(v) => format!("{v:?}"),
            other => format!("{other:?}"),
        };
        let range = match (&d.default, d.range) {
            (ParameterValue::DoubleArray(_), Some((n, _))) => format!("{n} values"),
            (_, Some((lo, hi))) => format!("[{lo}, {hi}]"),
            _ => "".into(),
        };
        let dynamic = if d.dynamic { "" } else { " (start-up only)" };
        o.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {}{} |\n",
            d.name,
            kind_name(&d.default),
            default,
            d.unit,
            range,
            d.doc,
            dynamic
        ));
    }
    o
}

/// Typed accessors.
pub fn f64_of(v: &Values, name: &str) -> f64 {
    match v.get(name) {
        Some(ParameterValue::Double(x)) => *x,
        Some(ParameterValue::Integer(i)) => *i as f64,
        _ => f64::NAN,
    }
}

/// String parameter.
pub fn str_of(v: &Values, name: &str) -> String {
    match v.get(name) {
        Some(ParameterValue::String(s)) => s.clone(),
        _ => String::new(),
    }
}

/// Bool parameter.
pub fn bool_of(v: &Values, name: &str) -> bool {
    matches!(v.get(name), Some(ParameterValue::Boolean(true)))
}

/// Pose parameter `[x y z qx qy qz qw]`.
pub fn pose_of(v: &Values, name: &str) -> nalgebra::Isometry3<f64> {
    match v.get(name) {
        Some(ParameterValue::DoubleArray(a)) if a.len() == 7 => nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(a[0], a[1], a[2]),
            nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                a[6], a[3], a[4], a[5],
            )),
        ),
        _ => nalgebra::Isometry3::identity(),
    }
}
