//! The ROS 2 command line, as rcl parses it (the design article "ROS
//! command line arguments"): `--ros-args … [--]` sections among the
//! program's own arguments, with name remapping (`-r`), parameter
//! assignments (`-p`), parameters files, log levels and the log outputs;
//! and the names they make: the node's fully qualified name, topic and
//! service names resolved in its namespace (`~/` private) and remapped,
//! the parameters-file sections that apply to the node.
//!
//! Pure: no DDS, testable on strings. What it refuses it names, and the
//! node exits with code 2 ([`ArgError`]).

use std::fmt;
use std::path::PathBuf;

/// A refused ROS argument: the argument and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ArgError(pub String);

impl fmt::Display for ArgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ArgError {}

fn refuse(arg: &str, why: impl fmt::Display) -> ArgError {
    ArgError(format!("ROS argument '{arg}': {why}"))
}

/// What a remapping rule applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NameKind {
    /// A topic (`rostopic://`).
    Topic,
    /// A service or the action (`rosservice://`).
    Service,
}

/// One `-r [node:][rostopic://|rosservice://]from:=to` rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Remap {
    /// Only for the node of this name (`node:` prefix).
    pub node: Option<String>,
    /// Only for topics or services (`rostopic://`, `rosservice://`).
    pub kind: Option<NameKind>,
    /// The name it replaces (resolved before matching).
    pub from: String,
    /// Its replacement.
    pub to: String,
}

/// One `-p [node:]name:=value` assignment (the value is YAML).
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// Only for the node of this name.
    pub node: Option<String>,
    /// The parameter.
    pub name: String,
    /// Its value, YAML text.
    pub value: String,
}

/// The ROS arguments of a command line.
#[derive(Debug, Clone, PartialEq)]
pub struct RosArgs {
    /// Remapping rules, in order (the first that matches wins).
    pub remaps: Vec<Remap>,
    /// `__node:=` rules (node-targeted or not), in order.
    pub node_names: Vec<(Option<String>, String)>,
    /// `__ns:=` rules, in order.
    pub namespaces: Vec<(Option<String>, String)>,
    /// Parameter assignments, in order (later wins; over every file).
    pub params: Vec<Assignment>,
    /// Parameters files, in order (later wins).
    pub params_files: Vec<PathBuf>,
    /// `--log-level LEVEL`: every logger.
    pub log_level: Option<String>,
    /// `--log-level NAME:=LEVEL`: one logger.
    pub logger_levels: Vec<(String, String)>,
    /// Logs go to `/rosout` (`--disable-rosout-logs`).
    pub rosout_logs: bool,
    /// Logs go to stdout (`--disable-stdout-logs`).
    pub stdout_logs: bool,
    /// Libraries' own logs (RustDDS) go out (`--disable-external-lib-logs`).
    pub external_lib_logs: bool,
}

impl Default for RosArgs {
    fn default() -> Self {
        RosArgs {
            remaps: Vec::new(),
            node_names: Vec::new(),
            namespaces: Vec::new(),
            params: Vec::new(),
            params_files: Vec::new(),
            log_level: None,
            logger_levels: Vec::new(),
            rosout_logs: true,
            stdout_logs: true,
            external_lib_logs: true,
        }
    }
}

/// The log levels rcl knows.
const LEVELS: [&str; 6] = ["debug", "info", "warn", "error", "fatal", "unset"];

/// Splits a command line (program name first) into the program's own
/// arguments (program name first, ROS sections removed) and the ROS ones.
pub fn split(args: impl IntoIterator<Item = String>) -> Result<(Vec<String>, RosArgs), ArgError> {
    let mut own = Vec::new();
    let mut ros = RosArgs::default();
    let mut args = args.into_iter();
    while let Some(a) = args.next() {
        if a != "--ros-args" {
            own.push(a);
            continue;
        }
        while let Some(a) = args.next() {
            if a == "--" {
                break;
            }
            if a == "--ros-args" {
                continue;
            }
            let mut value = |flag: &str| {
                args.next()
                    .filter(|v| v != "--")
                    .ok_or_else(|| refuse(flag, "needs a value"))
            };
            match a.as_str() {
                "-r" | "--remap" => remap(&value(&a)?, &mut ros)?,
                "-p" | "--param" => ros.params.push(assignment(&value(&a)?)?),
                "--params-file" => ros.params_files.push(PathBuf::from(value(&a)?)),
                "--log-level" => log_level(&value(&a)?, &mut ros)?,
                "-e" | "--enclave" => {
                    let v = value(&a)?;
                    return Err(refuse(
                        &format!("{a} {v}"),
                        "security enclaves (SROS2) are not supported by this node",
                    ));
                }
                "--log-config-file" => {
                    let v = value(&a)?;
                    return Err(refuse(
                        &format!("{a} {v}"),
                        "a logging configuration file is not supported (use --log-level)",
                    ));
                }
                "--enable-rosout-logs" => ros.rosout_logs = true,
                "--disable-rosout-logs" => ros.rosout_logs = false,
                "--enable-stdout-logs" => ros.stdout_logs = true,
                "--disable-stdout-logs" => ros.stdout_logs = false,
                "--enable-external-lib-logs" => ros.external_lib_logs = true,
                "--disable-external-lib-logs" => ros.external_lib_logs = false,
                other => return Err(refuse(other, "unknown ROS argument")),
            }
        }
    }
    Ok((own, ros))
}

/// `[node:]rest` → (node, rest); `rostopic://`, `rosservice://` are not a
/// node prefix.
fn node_prefix(s: &str) -> (Option<String>, &str) {
    if s.starts_with("rostopic://") || s.starts_with("rosservice://") {
        return (None, s);
    }
    match s.split_once(':') {
        Some((node, rest)) if !node.is_empty() && !rest.starts_with('=') => {
            (Some(node.to_string()), rest)
        }
        _ => (None, s),
    }
}

fn remap(rule: &str, ros: &mut RosArgs) -> Result<(), ArgError> {
    let arg = format!("-r {rule}");
    let (left, to) = rule
        .split_once(":=")
        .ok_or_else(|| refuse(&arg, "a remapping rule is from:=to"))?;
    let (node, from) = node_prefix(left);
    if let Some(n) = &node {
        check_base(n).map_err(|e| refuse(&arg, format!("node name '{n}': {e}")))?;
    }
    match from {
        "__node" | "__name" => {
            check_base(to).map_err(|e| refuse(&arg, format!("node name '{to}': {e}")))?;
            ros.node_names.push((node, to.to_string()));
        }
        "__ns" => {
            if !to.starts_with('/') {
                return Err(refuse(
                    &arg,
                    "the namespace must be absolute (start with '/')",
                ));
            }
            check_name(to, true).map_err(|e| refuse(&arg, format!("namespace '{to}': {e}")))?;
            ros.namespaces
                .push((node, to.trim_end_matches('/').to_string()));
        }
        _ => {
            let (kind, from) = if let Some(f) = from.strip_prefix("rostopic://") {
                (Some(NameKind::Topic), f)
            } else if let Some(f) = from.strip_prefix("rosservice://") {
                (Some(NameKind::Service), f)
            } else {
                (None, from)
            };
            for n in [from, to] {
                check_name(n, false).map_err(|e| refuse(&arg, format!("name '{n}': {e}")))?;
            }
            ros.remaps.push(Remap {
                node,
                kind,
                from: from.to_string(),
                to: to.to_string(),
            });
        }
    }
    Ok(())
}

fn assignment(a: &str) -> Result<Assignment, ArgError> {
    let arg = format!("-p {a}");
    let (left, value) = a
        .split_once(":=")
        .ok_or_else(|| refuse(&arg, "a parameter assignment is name:=value"))?;
    let (node, name) = node_prefix(left);
    if name.is_empty() {
        return Err(refuse(&arg, "no parameter name"));
    }
    Ok(Assignment {
        node,
        name: name.to_string(),
        value: value.to_string(),
    })
}

fn log_level(v: &str, ros: &mut RosArgs) -> Result<(), ArgError> {
    let arg = format!("--log-level {v}");
    let (logger, level) = match v.split_once(":=") {
        Some((l, level)) => (Some(l), level),
        None => (None, v),
    };
    let level = level.to_ascii_lowercase();
    if !LEVELS.contains(&level.as_str()) {
        return Err(refuse(
            &arg,
            format!("unknown level '{level}' (one of {})", LEVELS.join(", ")),
        ));
    }
    match logger {
        Some(l) => ros.logger_levels.push((l.to_string(), level)),
        None => ros.log_level = Some(level),
    }
    Ok(())
}

/// A node name or a name's token: `[A-Za-z_][A-Za-z0-9_]*`.
fn check_base(s: &str) -> Result<(), String> {
    let mut c = s.chars();
    match c.next() {
        None => Err("empty".into()),
        Some(f) if !(f.is_ascii_alphabetic() || f == '_') => {
            Err("must start with a letter or '_'".into())
        }
        _ if c.all(|x| x.is_ascii_alphanumeric() || x == '_') => Ok(()),
        _ => Err("only letters, digits and '_' are allowed".into()),
    }
}

/// A topic or service name (`~` first allowed unless `namespace`): tokens
/// separated by single '/'.
fn check_name(s: &str, namespace: bool) -> Result<(), String> {
    let body = match s.strip_prefix('~') {
        Some(_) if namespace => return Err("'~' is not a namespace".into()),
        Some("") => return Ok(()),
        Some(rest) => rest
            .strip_prefix('/')
            .ok_or("'~' must be followed by '/'")?,
        None => s.strip_prefix('/').unwrap_or(s),
    };
    if body.is_empty() {
        return if s.starts_with('/') {
            Ok(())
        } else {
            Err("empty".into())
        };
    }
    body.split('/').try_for_each(check_base)
}

/// The node's names: its namespace and name after the remapping rules,
/// and the rules that apply to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Names {
    /// Absolute namespace, `/` for the root.
    pub namespace: String,
    /// The node's name.
    pub node: String,
    remaps: Vec<Remap>,
}

impl Names {
    /// The names of the node called `default_node` in the code, after
    /// `ros`'s rules (node-targeted rules match that name or the remapped
    /// one).
    pub fn new(default_node: &str, ros: &RosArgs) -> Self {
        let targets = |n: &Option<String>, name: &str| n.as_deref().is_none_or(|n| n == name);
        let node = ros
            .node_names
            .iter()
            .find(|(n, _)| targets(n, default_node))
            .map_or(default_node.to_string(), |(_, to)| to.clone());
        let mine = |n: &Option<String>| targets(n, default_node) || targets(n, &node);
        let namespace =
            ros.namespaces
                .iter()
                .find(|(n, _)| mine(n))
                .map_or("/".to_string(), |(_, ns)| {
                    if ns.is_empty() {
                        "/".into()
                    } else {
                        ns.clone()
                    }
                });
        let remaps = ros
            .remaps
            .iter()
            .filter(|r| mine(&r.node))
            .cloned()
            .collect();
        Names {
            namespace,
            node,
            remaps,
        }
    }

    /// `/ns/node`: the node's fully qualified name.
    pub fn fully_qualified(&self) -> String {
        format!("{}/{}", self.namespace.trim_end_matches('/'), self.node)
    }

    /// `name` made absolute: `~` is the node's fully qualified name,
    /// relative names are in its namespace.
    pub fn expand(&self, name: &str) -> String {
        if let Some(rest) = name.strip_prefix('~') {
            return format!("{}{rest}", self.fully_qualified());
        }
        if name.starts_with('/') {
            return name.to_string();
        }
        format!("{}/{name}", self.namespace.trim_end_matches('/'))
    }

    /// The name a topic or service `name` of this node has: expanded, then
    /// the first remapping rule whose expanded `from` equals it.
    pub fn resolve(&self, kind: NameKind, name: &str) -> String {
        let full = self.expand(name);
        self.remaps
            .iter()
            .filter(|r| r.kind.is_none_or(|k| k == kind))
            .find(|r| self.expand(&r.from) == full)
            .map_or(full, |r| self.expand(&r.to))
    }

    /// Whether a parameters-file key (`/**`, `/ns/node`, `node`, with `*`
    /// one token and `**` any number) names this node.
    pub fn matches_section(&self, key: &str) -> bool {
        let key = if key.starts_with('/') {
            key.to_string()
        } else {
            format!("/{key}")
        };
        let pattern: Vec<&str> = key.split('/').skip(1).collect();
        let fqn = self.fully_qualified();
        let tokens: Vec<&str> = fqn.split('/').skip(1).collect();
        glob(&pattern, &tokens)
    }
}

/// `pattern` (tokens, `*` one, `**` any number) matches `tokens`.
fn glob(pattern: &[&str], tokens: &[&str]) -> bool {
    match pattern.split_first() {
        None => tokens.is_empty(),
        Some((&"**", rest)) => (0..=tokens.len()).any(|k| glob(rest, &tokens[k..])),
        Some((p, rest)) => tokens
            .split_first()
            .is_some_and(|(t, more)| (*p == "*" || p == t) && glob(rest, more)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    fn names(s: &str) -> Names {
        let (_, ros) = split(args(s)).unwrap();
        Names::new("pmf_node", &ros)
    }

    #[test]
    fn the_command_line_launch_ros_builds_is_split_from_the_programs_own() {
        let (own, ros) = split(args(
            "pmf_node --name x --ros-args -r __node:=pmf -r __ns:=/left --params-file a.yaml \
             --params-file b.yaml -p loop_rate_hz:=500.0 -r target_pose:=/servo/pose_cmd -- --tail",
        ))
        .unwrap();
        assert_eq!(own, args("pmf_node --name x --tail"));
        assert_eq!(
            ros.params_files,
            vec![PathBuf::from("a.yaml"), PathBuf::from("b.yaml")]
        );
        assert_eq!(ros.params[0].name, "loop_rate_hz");
        assert_eq!(ros.params[0].value, "500.0");
        let n = Names::new("pmf_node", &ros);
        assert_eq!(n.fully_qualified(), "/left/pmf");
        assert_eq!(n.resolve(NameKind::Topic, "target_pose"), "/servo/pose_cmd");
        assert_eq!(
            n.resolve(NameKind::Topic, "master_pose"),
            "/left/master_pose"
        );
        assert_eq!(n.resolve(NameKind::Service, "~/solve"), "/left/pmf/solve");
        assert_eq!(n.resolve(NameKind::Topic, "/tf"), "/tf");
    }

    #[test]
    fn names_resolve_and_remap_as_rcl_does() {
        let n = names("p --ros-args -r __ns:=/a/b -r rostopic://x:=y -r ~/s:=/t -r other:q:=r");
        assert_eq!(n.resolve(NameKind::Topic, "x"), "/a/b/y");
        assert_eq!(
            n.resolve(NameKind::Service, "x"),
            "/a/b/x",
            "a topic rule on a service"
        );
        assert_eq!(n.resolve(NameKind::Service, "~/s"), "/t");
        // The rule's `from` is resolved too: an absolute name matches it.
        assert_eq!(n.resolve(NameKind::Topic, "/a/b/x"), "/a/b/y");
        assert_eq!(
            n.resolve(NameKind::Topic, "q"),
            "/a/b/q",
            "another node's rule"
        );
        let root = names("p");
        assert_eq!(
            root.resolve(NameKind::Service, "~/solve"),
            "/pmf_node/solve"
        );
        assert_eq!(root.resolve(NameKind::Topic, "target_pose"), "/target_pose");
        let targeted = names("p --ros-args -r pmf_node:__node:=left_pmf -r left_pmf:__ns:=/l");
        assert_eq!(targeted.fully_qualified(), "/l/left_pmf");
    }

    #[test]
    fn parameters_file_sections_match_by_fully_qualified_name() {
        let n = names("p --ros-args -r __ns:=/left -r __node:=pmf");
        for key in [
            "/**",
            "/left/pmf",
            "/**/pmf",
            "/left/*",
            "/*/pmf",
            "/**/left/**/pmf",
        ] {
            assert!(n.matches_section(key), "{key}");
        }
        for key in ["pmf", "/pmf", "/right/pmf", "/left", "/*", "/left/pmf/x"] {
            assert!(!n.matches_section(key), "{key}");
        }
        assert!(names("p").matches_section("pmf_node"));
    }

    #[test]
    fn a_malformed_or_unknown_argument_is_named() {
        for (line, named) in [
            ("p --ros-args --bogus", "--bogus"),
            ("p --ros-args -r foo", "-r foo"),
            ("p --ros-args -r __ns:=left", "__ns:=left"),
            ("p --ros-args -r __node:=a/b", "__node:=a/b"),
            ("p --ros-args -r a//b:=c", "a//b:=c"),
            ("p --ros-args -p novalue", "-p novalue"),
            ("p --ros-args -p", "-p"),
            ("p --ros-args --params-file --", "--params-file"),
            ("p --ros-args --log-level loud", "loud"),
            ("p --ros-args --enclave /e", "--enclave /e"),
        ] {
            let e = split(args(line)).unwrap_err();
            assert!(e.0.contains(named), "{line}: {e}");
        }
    }

    #[test]
    fn log_levels_and_outputs() {
        let (_, ros) = split(args(
            "p --ros-args --log-level WARN --log-level pmf:=debug --disable-rosout-logs --disable-stdout-logs",
        ))
        .unwrap();
        assert_eq!(ros.log_level.as_deref(), Some("warn"));
        assert_eq!(
            ros.logger_levels,
            vec![("pmf".to_string(), "debug".to_string())]
        );
        assert!(!ros.rosout_logs && !ros.stdout_logs && ros.external_lib_logs);
    }
}
