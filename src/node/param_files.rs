//! Where the node's parameters come from at start-up: parameters files
//! (the sections that name the node, as rcl matches them; nested mappings
//! as dotted names) and `-p` assignments, over the table's defaults; QoS
//! overrides are kept apart ([`QosOverrides`]).

use ros2_client::ParameterValue;

use super::params::NodeParams;
use super::qos_overrides::{self, QosOverrides};
use super::rosargs::{Assignment, Names};

/// A YAML value as a ROS parameter value (`None`: no ROS type holds it).
fn from_yaml(v: &serde_yaml::Value) -> Option<ParameterValue> {
    use serde_yaml::Value as Y;
    Some(match v {
        Y::Bool(b) => ParameterValue::Boolean(*b),
        Y::Number(n) if n.is_i64() => ParameterValue::Integer(n.as_i64()?),
        Y::Number(n) => ParameterValue::Double(n.as_f64()?),
        Y::String(s) => ParameterValue::String(s.clone()),
        Y::Sequence(seq) if !seq.is_empty() && seq.iter().all(|x| x.is_string()) => {
            ParameterValue::StringArray(
                seq.iter()
                    .filter_map(|x| x.as_str().map(String::from))
                    .collect(),
            )
        }
        Y::Sequence(seq) => {
            ParameterValue::DoubleArray(seq.iter().map(|x| x.as_f64()).collect::<Option<Vec<_>>>()?)
        }
        _ => return None,
    })
}

/// The parameters at start-up: the defaults, then every parameters file
/// in order (each section whose key names this node: `/**`, `/ns/node`,
/// `node` in the root namespace, wildcards as rcl takes them), then the
/// `-p` assignments for this node; each value validated. Nested mappings
/// under `ros__parameters` are dotted names, as rcl reads them.
pub fn load_sources(
    files: &[std::path::PathBuf],
    assignments: &[Assignment],
    names: &Names,
) -> Result<(NodeParams, QosOverrides), String> {
    let mut params = (NodeParams::default(), QosOverrides::default());
    for path in files {
        apply_file(&mut params, path, names)?;
    }
    let fqn = names.fully_qualified();
    for a in assignments {
        if a.node
            .as_deref()
            .is_some_and(|n| n != names.node && n != fqn)
        {
            continue;
        }
        let arg = format!("-p {}:={}", a.name, a.value);
        let v: serde_yaml::Value =
            serde_yaml::from_str(&a.value).map_err(|e| format!("{arg}: not a YAML value: {e}"))?;
        let pv = from_yaml(&v).ok_or_else(|| format!("{arg}: unsupported value"))?;
        set_one(&mut params, &a.name, pv).map_err(|e| format!("{arg}: {e}"))?;
    }
    Ok(params)
}

/// Sets one parameter read at start-up: a QoS override, or one of the table.
fn set_one(
    (params, overrides): &mut (NodeParams, QosOverrides),
    name: &str,
    value: ParameterValue,
) -> Result<(), String> {
    if name.starts_with(qos_overrides::PREFIX) {
        overrides.insert(name, value)
    } else {
        params.set(name, &value)
    }
}

/// Applies the sections of the parameters file `path` that name this node.
fn apply_file(
    params: &mut (NodeParams, QosOverrides),
    path: &std::path::Path,
    names: &Names,
) -> Result<(), String> {
    let file = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    let doc: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| format!("{file}: {e}"))?;
    let Some(nodes) = doc.as_mapping() else {
        return Err(format!("{file}: not a mapping of node names"));
    };
    let mut matched = false;
    for (key, section) in nodes {
        let Some(key) = key.as_str().filter(|k| names.matches_section(k)) else {
            continue;
        };
        matched = true;
        let map = section
            .get("ros__parameters")
            .and_then(|m| m.as_mapping())
            .ok_or_else(|| format!("{file}: '{key}' has no ros__parameters mapping"))?;
        let mut flat = Vec::new();
        flatten("", map, &mut flat);
        for (name, v) in flat {
            let pv = from_yaml(v)
                .ok_or_else(|| format!("{file}: parameter '{name}' has an unsupported value"))?;
            set_one(params, &name, pv).map_err(|e| format!("{file}: {e}"))?;
        }
    }
    if !matched {
        let fqn = names.fully_qualified();
        log::warn!("{file}: no section names node {fqn} (keys like '/**' or '{fqn}')");
    }
    Ok(())
}

/// `map`'s leaves as dotted names (`a: {b: 1}` is `a.b`).
fn flatten<'a>(
    prefix: &str,
    map: &'a serde_yaml::Mapping,
    out: &mut Vec<(String, &'a serde_yaml::Value)>,
) {
    for (k, v) in map {
        let key = match k {
            serde_yaml::Value::String(s) => s.clone(),
            other => serde_yaml::to_string(other)
                .unwrap_or_default()
                .trim()
                .to_string(),
        };
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        match v.as_mapping() {
            Some(inner) => flatten(&name, inner, out),
            None => out.push((name, v)),
        }
    }
}
