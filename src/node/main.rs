//! `pmf_node`: the PMF relational positioning ROS 2 node.
//!
//! Takes the ROS 2 command line (`--ros-args … [--]`, as `ros2 run` and
//! launch_ros build it: [`pmf_node::rosargs`]) beside its own options.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

use pmf_node::rosargs::{self, Names, RosArgs};

/// The parameters file read when none is given.
const DEFAULT_PARAMS: &str = "config/pmf_node.yaml";

#[derive(Parser)]
#[command(
    name = "pmf_node",
    version,
    about = "PMF relational positioning ROS 2 node",
    after_help = "ROS arguments follow --ros-args: -r/--remap from:=to (also __ns:=, __node:=), \
                  -p/--param name:=value, --params-file FILE, --log-level [logger:=]LEVEL, \
                  --disable-rosout-logs, --disable-stdout-logs, --disable-external-lib-logs."
)]
struct Cli {
    /// ROS parameters file read first (default: config/pmf_node.yaml when
    /// it exists and no --ros-args --params-file is given).
    #[arg(long)]
    params_file: Option<PathBuf>,
    /// Node name (`--ros-args -r __node:=NAME` wins).
    #[arg(long, default_value = "pmf_node")]
    name: String,
    /// Print the parameter table (markdown) and exit.
    #[arg(long)]
    params_table: bool,
}

fn main() -> ExitCode {
    let (own, ros) = match rosargs::split(std::env::args()) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("pmf_node: {e}");
            return ExitCode::from(2);
        }
    };
    let cli = Cli::parse_from(own);
    if cli.params_table {
        print!("{}", pmf_node::params::markdown_table());
        return ExitCode::SUCCESS;
    }
    let names = Names::new(&cli.name, &ros);
    init_logging(&ros, &names.node);
    let mut params_files: Vec<PathBuf> = cli.params_file.into_iter().collect();
    if params_files.is_empty() && ros.params_files.is_empty() {
        let default = PathBuf::from(DEFAULT_PARAMS);
        params_files.extend(default.is_file().then_some(default));
    }
    params_files.extend(ros.params_files.iter().cloned());
    let opts = pmf_node::RunOptions {
        names,
        params_files,
        assignments: ros.params.clone(),
        rosout: ros.rosout_logs,
    };
    match pmf_node::run(opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pmf_node: {e}");
            ExitCode::from(1)
        }
    }
}

/// Logs to stdout at the levels `--log-level` asks (`RUST_LOG` when set
/// and no level is given); the node's own logger is `pmf_node` and `pmf`.
fn init_logging(ros: &RosArgs, node: &str) {
    let level = |l: &str| {
        match l {
            "fatal" => "error",
            "unset" => "info",
            other => other,
        }
        .to_string()
    };
    // The DDS and Zenoh crates' own logs, only when asked; tracing's spans
    // (ros2-client's rosout writes one per line) never.
    let external = if ros.external_lib_logs {
        "rustdds=error,ros2_client=warn,zenoh=warn,tracing=off"
    } else {
        "rustdds=off,ros2_client=off,zenoh=off,tracing=off"
    };
    let mut filter = match &ros.log_level {
        Some(l) => format!("{},{external}", level(l)),
        None => std::env::var("RUST_LOG").unwrap_or_else(|_| format!("info,{external}")),
    };
    for (logger, l) in &ros.logger_levels {
        let l = level(l);
        if logger == node || logger.ends_with(&format!(".{node}")) {
            filter.push_str(&format!(",pmf_node={l},pmf={l}"));
        } else {
            filter.push_str(&format!(",{logger}={l}"));
        }
    }
    if !ros.stdout_logs {
        filter = "off".into();
    }
    env_logger::Builder::new()
        .parse_filters(&filter)
        .target(env_logger::Target::Stdout)
        .init();
}
