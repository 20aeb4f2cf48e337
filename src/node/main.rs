//! `pmf_node`: the PMF relational positioning ROS 2 node.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "pmf_node",
    version,
    about = "PMF relational positioning ROS 2 node"
)]
struct Cli {
    /// ROS parameters file (`pmf_node: ros__parameters: …`).
    #[arg(long, default_value = "config/pmf_node.yaml")]
    params_file: PathBuf,
    /// Node name.
    #[arg(long, default_value = "pmf_node")]
    name: String,
    /// Print the parameter table (markdown) and exit.
    #[arg(long)]
    params_table: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.params_table {
        print!("{}", pmf_node::params::markdown_table());
        return ExitCode::SUCCESS;
    }
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("info,rustdds=error,ros2_client=warn"),
    )
    .target(env_logger::Target::Stdout)
    .init();
    let opts = pmf_node::RunOptions {
        node_name: cli.name,
        params_file: Some(cli.params_file),
    };
    match pmf_node::run(opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pmf_node: {e}");
            ExitCode::from(1)
        }
    }
}
