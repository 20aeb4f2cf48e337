//! One source of truth for the wire format: every Rust mirror's fields must
//! match the `.msg`/`.srv` definition in name, type and order — ours in
//! `msg/`, the standard ones in the venv's ROS share directory (installed
//! by `launch_scripts/setup.sh`).

use pmf_node::wire::all_mirrors;
use std::path::{Path, PathBuf};

/// `(type, name)` of each field of a `.msg` section, constants skipped.
fn parse_fields(text: &str, package: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let Some((ty, rest)) = line.split_once(char::is_whitespace) else {
            continue;
        };
        if rest.contains('=') {
            // `TYPE NAME=VALUE`: a constant, not on the wire.
            continue;
        }
        let name = rest.split_whitespace().next().unwrap_or("");
        let base = ty.trim_end_matches("[]");
        let qualified = if base.contains('/') || is_primitive(base) {
            ty.to_string()
        } else if base == "Header" {
            ty.replacen("Header", "std_msgs/Header", 1)
        } else {
            format!("{package}/{ty}")
        };
        out.push((qualified, name.to_string()));
    }
    out
}

fn is_primitive(t: &str) -> bool {
    matches!(
        t,
        "bool"
            | "byte"
            | "char"
            | "int8"
            | "uint8"
            | "int16"
            | "uint16"
            | "int32"
            | "uint32"
            | "int64"
            | "uint64"
            | "float32"
            | "float64"
            | "string"
    )
}

fn definition(ros_type: &str) -> Option<(PathBuf, String)> {
    let (pkg, name) = ros_type.split_once('/')?;
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let (file, section) = match name.rsplit_once('_') {
        Some((srv, "Request")) => (format!("srv/{srv}.srv"), 0),
        Some((srv, "Response")) => (format!("srv/{srv}.srv"), 1),
        Some((action, "Goal")) => (format!("action/{action}.action"), 0),
        Some((action, "Result")) => (format!("action/{action}.action"), 1),
        Some((action, "Feedback")) => (format!("action/{action}.action"), 2),
        _ => (format!("msg/{name}.msg"), 0),
    };
    // Standard packages the pinned wheels lack are built for the tests
    // from test/interfaces (tf2_msgs).
    let path = if pkg == "pmf_msgs" {
        root.join("msg").join(&file)
    } else if root.join("test/interfaces").join(pkg).exists() {
        root.join("test/interfaces").join(pkg).join(&file)
    } else {
        root.join(".venv/share").join(pkg).join(&file)
    };
    let text = std::fs::read_to_string(&path).ok()?;
    let mut sections = vec![String::new()];
    for line in text.lines() {
        if line.trim() == "---" {
            sections.push(String::new());
        } else {
            sections.last_mut()?.push_str(line);
            sections.last_mut()?.push('\n');
        }
    }
    let part = sections.get(section)?.clone();
    Some((path, part))
}

#[test]
fn rust_mirrors_match_the_interface_definitions() {
    let mut checked = 0;
    let mut missing = Vec::new();
    for (ros_type, fields) in all_mirrors() {
        let Some((path, text)) = definition(ros_type) else {
            missing.push(ros_type);
            continue;
        };
        let pkg = ros_type.split('/').next().unwrap();
        let want = parse_fields(&text, pkg);
        let got: Vec<(String, String)> = fields
            .iter()
            .map(|(n, t)| (t.to_string(), n.trim_start_matches("r#").to_string()))
            .collect();
        let got = if got
            == [(
                "uint8".to_string(),
                "structure_needs_at_least_one_member".to_string(),
            )]
            && want.is_empty()
        {
            vec![]
        } else {
            got
        };
        assert_eq!(got, want, "{ros_type} differs from {}", path.display());
        checked += 1;
    }
    println!("checked {checked} mirrors; definitions not found: {missing:?}");
    // Our own package must always be checked; the standard ones need the venv.
    assert!(
        !missing.iter().any(|t| t.starts_with("pmf_msgs/")),
        "{missing:?}"
    );
    if Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join(".venv/share/geometry_msgs")
        .exists()
    {
        assert!(
            missing.is_empty(),
            "standard definitions missing: {missing:?}"
        );
    }
}
