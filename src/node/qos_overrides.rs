//! rclcpp's QoS overriding parameters for the node's streams:
//! `qos_overrides.<topic>.<publisher|subscription>.<policy>` with policy
//! `reliability` (`reliable`, `best_effort`), `durability` (`volatile`,
//! `transient_local`), `history` (`keep_last`, `keep_all`) or `depth` (≥ 1),
//! `<topic>` the fully qualified name after remapping. Read at start-up
//! from the parameters files and `-p` (read-only afterwards, as in rclcpp),
//! applied where the node creates the entity; a reliable publisher never
//! blocks the loop (a full send window drops the sample).

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{ParameterValue, QosProfile};

/// The parameters' common prefix.
pub const PREFIX: &str = "qos_overrides.";

/// Which end of a topic an override is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// `publisher`.
    Publisher,
    /// `subscription`.
    Subscription,
}

/// The overrides given, in order (a later one for the same name wins).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct QosOverrides(Vec<(String, ParameterValue)>);

/// `(topic, side, policy)` of an override's name.
fn parse(name: &str) -> Result<(&str, Side, &str), String> {
    let rest = name
        .strip_prefix(PREFIX)
        .ok_or_else(|| format!("parameter '{name}': not a QoS override"))?;
    let mut parts = rest.rsplitn(3, '.');
    let (Some(policy), Some(side), Some(topic)) = (parts.next(), parts.next(), parts.next()) else {
        return Err(format!(
            "parameter '{name}': a QoS override is qos_overrides.<topic>.<publisher|subscription>.<policy>"
        ));
    };
    let side = match side {
        "publisher" => Side::Publisher,
        "subscription" => Side::Subscription,
        other => {
            return Err(format!(
                "parameter '{name}': '{other}' is neither publisher nor subscription"
            ))
        }
    };
    Ok((topic, side, policy))
}

/// Checks an override's policy and value: the error names the parameter.
pub fn check(name: &str, value: &ParameterValue) -> Result<(), String> {
    let (_, _, policy) = parse(name)?;
    let text = |v: &ParameterValue| match v {
        ParameterValue::String(s) => Some(s.clone()),
        _ => None,
    };
    let ok = match policy {
        "reliability" => text(value).is_some_and(|s| s == "reliable" || s == "best_effort"),
        "durability" => text(value).is_some_and(|s| s == "volatile" || s == "transient_local"),
        "history" => text(value).is_some_and(|s| s == "keep_last" || s == "keep_all"),
        "depth" => matches!(value, ParameterValue::Integer(d) if *d >= 1),
        other => {
            return Err(format!(
                "parameter '{name}': unknown QoS policy '{other}' (reliability, durability, history, depth)"
            ))
        }
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "parameter '{name}' = {value:?}: reliability is reliable|best_effort, durability volatile|transient_local, history keep_last|keep_all, depth an integer ≥ 1"
        ))
    }
}

impl QosOverrides {
    /// Adds an override (checked; it replaces one of the same name).
    pub fn insert(&mut self, name: &str, value: ParameterValue) -> Result<(), String> {
        check(name, &value)?;
        self.0.retain(|(n, _)| n != name);
        self.0.push((name.to_string(), value));
        Ok(())
    }

    /// Every override, as parameters.
    pub fn entries(&self) -> &[(String, ParameterValue)] {
        &self.0
    }

    /// `qos` with the overrides for `topic` (fully qualified) on `side`.
    pub fn apply(&self, topic: &str, side: Side, mut qos: QosProfile) -> QosProfile {
        for (name, value) in &self.0 {
            let Ok((t, s, policy)) = parse(name) else {
                continue;
            };
            if t != topic || s != side {
                continue;
            }
            match (policy, value) {
                ("reliability", ParameterValue::String(v)) if v == "best_effort" => {
                    qos.reliability = Reliability::BestEffort;
                }
                ("reliability", _) if qos.reliability == Reliability::BestEffort => {
                    qos.reliability = Reliability::Reliable {
                        when_full: WhenFull::Fail,
                    };
                }
                ("durability", ParameterValue::String(v)) => {
                    qos.durability = if v == "transient_local" {
                        Durability::TransientLocal
                    } else {
                        Durability::Volatile
                    };
                }
                ("history", ParameterValue::String(v)) if v == "keep_all" => {
                    qos.history = History::KeepAll;
                }
                ("history", _) if qos.history == History::KeepAll => {
                    qos.history = History::KeepLast { depth: 10 };
                }
                ("depth", ParameterValue::Integer(d)) => {
                    qos.history = History::KeepLast {
                        depth: (*d).max(1) as usize,
                    };
                }
                _ => {}
            }
        }
        qos
    }

    /// The overrides whose topic and side is none of `entities`: the
    /// start-up log names them (rclcpp ignores them too).
    pub fn unused(&self, entities: &[(String, Side)]) -> Vec<String> {
        self.0
            .iter()
            .filter(|(n, _)| {
                parse(n).is_ok_and(|(t, s, _)| !entities.iter().any(|(et, es)| et == t && *es == s))
            })
            .map(|(n, _)| n.clone())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The override parameter name for `topic`, `side` and `policy`.
    fn name(topic: &str, side: Side, policy: &str) -> String {
        let side = match side {
            Side::Publisher => "publisher",
            Side::Subscription => "subscription",
        };
        format!("{PREFIX}{topic}.{side}.{policy}")
    }

    #[test]
    fn overrides_apply_to_their_topic_and_side_only() {
        let mut o = QosOverrides::default();
        let s = |v: &str| ParameterValue::String(v.into());
        let target = name("/left/target_pose", Side::Publisher, "reliability");
        o.insert(&target, s("best_effort")).unwrap();
        o.insert(
            &name("/left/target_pose", Side::Publisher, "depth"),
            ParameterValue::Integer(3),
        )
        .unwrap();
        let base = QosProfile::publisher_default().reliability_reliable(WhenFull::Fail);
        let q = o.apply("/left/target_pose", Side::Publisher, base.clone());
        assert_eq!(q.reliability, Reliability::BestEffort);
        assert_eq!(q.history, History::KeepLast { depth: 3 });
        assert_eq!(
            o.apply("/left/target_pose", Side::Subscription, base.clone()),
            base
        );
        assert_eq!(
            o.apply("/right/target_pose", Side::Publisher, base.clone()),
            base
        );
        o.insert(&target, s("reliable")).unwrap();
        assert_eq!(
            o.entries().len(),
            2,
            "a later override replaces one of the same name"
        );
        let entities = [("/left/target_pose".to_string(), Side::Publisher)];
        assert!(o.unused(&entities).is_empty());
        assert_eq!(o.unused(&[]).len(), 2);
    }

    #[test]
    fn a_bad_override_is_named() {
        let mut o = QosOverrides::default();
        for (n, v) in [
            (
                "qos_overrides./t.publisher.reliability",
                ParameterValue::String("sometimes".into()),
            ),
            (
                "qos_overrides./t.publisher.lifespan",
                ParameterValue::Integer(1),
            ),
            ("qos_overrides./t.writer.depth", ParameterValue::Integer(1)),
            (
                "qos_overrides./t.publisher.depth",
                ParameterValue::Integer(0),
            ),
            ("qos_overrides.depth", ParameterValue::Integer(1)),
        ] {
            let e = o.insert(n, v).unwrap_err();
            assert!(e.contains(n), "{e}");
        }
    }
}
