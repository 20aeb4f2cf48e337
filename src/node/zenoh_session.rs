//! The Zenoh session's configuration, the way rmw_zenoh makes it, so that
//! a user's rmw_zenoh set-up reaches the node unchanged:
//! `ZENOH_SESSION_CONFIG_URI` names a JSON5 file that replaces the default,
//! and `ZENOH_CONFIG_OVERRIDE` (`key=value;…`, JSON5 values) is applied on
//! top of either. The default is rmw_zenoh's: a peer that connects to the
//! router at `tcp/localhost:7447`, listens on a loopback port, finds other
//! peers by the router's gossip (no multicast) and timestamps its samples
//! (always: transient-local publishers need it).

use ros2_client::zenoh::zenoh_crate::Config;

/// The router rmw_zenoh's nodes connect to by default.
pub const DEFAULT_ROUTER: &str = "tcp/localhost:7447";

/// rmw_zenoh's default session settings (DEFAULT_RMW_ZENOH_SESSION_CONFIG):
/// `(key, JSON5 value)`.
const RMW_ZENOH_DEFAULTS: &[(&str, &str)] = &[
    ("mode", r#""peer""#),
    ("connect/endpoints", r#"["tcp/localhost:7447"]"#),
    ("listen/endpoints", r#"["tcp/localhost:0"]"#),
    ("scouting/multicast/enabled", "false"),
    ("scouting/gossip/enabled", "true"),
    ("scouting/gossip/multihop", "false"),
    (
        "timestamping/enabled",
        r#"{ router: true, peer: true, client: false }"#,
    ),
    ("queries_default_timeout", "10000"),
];

/// The session's configuration from the environment; the largest message
/// it takes is `max_message_bytes` (the `max_incoming_message_bytes`
/// parameter) unless the file or the override says otherwise.
pub fn config(max_message_bytes: usize) -> Result<Config, String> {
    let overrides = std::env::var("ZENOH_CONFIG_OVERRIDE").ok();
    config_from(
        config_file().as_deref(),
        overrides.as_deref(),
        max_message_bytes,
    )
}

/// The file `ZENOH_SESSION_CONFIG_URI` names, if it names one.
fn config_file() -> Option<String> {
    std::env::var("ZENOH_SESSION_CONFIG_URI")
        .ok()
        .map(|f| f.trim().to_string())
        .filter(|f| !f.is_empty())
}

/// Where the session's configuration comes from, as the start-up line
/// says it.
pub fn config_source() -> String {
    config_file().unwrap_or_else(|| format!("rmw_zenoh's default, router {DEFAULT_ROUTER}"))
}

/// [`config`] from the two variables' values.
pub fn config_from(
    file: Option<&str>,
    overrides: Option<&str>,
    max_message_bytes: usize,
) -> Result<Config, String> {
    let mut config = match file.map(str::trim).filter(|f| !f.is_empty()) {
        Some(path) => Config::from_file(path)
            .map_err(|e| format!("ZENOH_SESSION_CONFIG_URI '{path}': {e}"))?,
        None => {
            let mut c = Config::default();
            for (key, value) in RMW_ZENOH_DEFAULTS {
                insert(&mut c, key, value, "the default session config")?;
            }
            c
        }
    };
    // Transient-local publishers (the action's status) keep their samples
    // in a timestamped cache; rmw_zenoh's configurations enable it too.
    insert(
        &mut config,
        "timestamping/enabled",
        r#"{ router: true, peer: true, client: true }"#,
        "the session config",
    )?;
    insert(
        &mut config,
        "transport/link/rx/max_message_size",
        &max_message_bytes.to_string(),
        "max_incoming_message_bytes",
    )?;
    for entry in overrides
        .unwrap_or("")
        .split(';')
        .map(str::trim)
        .filter(|e| !e.is_empty())
    {
        let (key, value) = entry
            .split_once('=')
            .ok_or_else(|| format!("ZENOH_CONFIG_OVERRIDE: '{entry}' is not key=value"))?;
        insert(
            &mut config,
            key.trim(),
            value.trim(),
            "ZENOH_CONFIG_OVERRIDE",
        )?;
    }
    Ok(config)
}

fn insert(config: &mut Config, key: &str, value: &str, from: &str) -> Result<(), String> {
    config
        .insert_json5(key, value)
        .map_err(|e| format!("{from}: {key}={value}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(c: &Config, key: &str) -> String {
        c.get_json(key).unwrap()
    }

    #[test]
    fn the_default_is_rmw_zenohs_peer_of_the_local_router() {
        let c = config_from(None, None, 1 << 20).unwrap();
        assert_eq!(get(&c, "mode"), r#""peer""#);
        assert_eq!(get(&c, "connect/endpoints"), r#"["tcp/localhost:7447"]"#);
        assert_eq!(get(&c, "scouting/multicast/enabled"), "false");
        assert_eq!(get(&c, "scouting/gossip/enabled"), "true");
        assert_eq!(get(&c, "transport/link/rx/max_message_size"), "1048576");
    }

    #[test]
    fn the_override_applies_over_the_default_and_names_a_bad_entry() {
        let c = config_from(
            None,
            Some(r#"mode="client"; connect/endpoints=["tcp/10.0.0.1:7447"]"#),
            1 << 20,
        )
        .unwrap();
        assert_eq!(get(&c, "mode"), r#""client""#);
        assert_eq!(get(&c, "connect/endpoints"), r#"["tcp/10.0.0.1:7447"]"#);
        let e = config_from(None, Some("mode"), 1 << 20).unwrap_err();
        assert!(e.contains("'mode' is not key=value"), "{e}");
        let e = config_from(None, Some("no/such/key=1"), 1 << 20).unwrap_err();
        assert!(e.contains("no/such/key"), "{e}");
    }

    #[test]
    fn a_config_file_replaces_the_default() {
        let path = std::env::temp_dir().join(format!("pmf_zenoh_{}.json5", std::process::id()));
        std::fs::write(
            &path,
            r#"{ mode: "client", connect: { endpoints: ["tcp/127.0.0.1:7999"] } }"#,
        )
        .unwrap();
        let c = config_from(path.to_str(), None, 1 << 20).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(get(&c, "mode"), r#""client""#);
        assert_eq!(get(&c, "connect/endpoints"), r#"["tcp/127.0.0.1:7999"]"#);
        let e = config_from(Some("/nonexistent/x.json5"), None, 1 << 20).unwrap_err();
        assert!(
            e.contains("ZENOH_SESSION_CONFIG_URI '/nonexistent/x.json5'"),
            "{e}"
        );
    }
}
