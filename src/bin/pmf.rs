//! `pmf`: solve a relational positioning task file from the command line.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

use pmf::report::ReportOut;
use pmf::solver::{solve_with, SolveOptions};
use pmf::task::Task;

#[derive(Parser)]
#[command(name = "pmf", version, about = "PMF relational positioning solver")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Solve a task file and print every solution.
    Solve {
        /// The task (YAML).
        task: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Solve { task, json } => {
            let file = task.display().to_string();
            let result = Task::load(&task).and_then(|t| t.compile(&file).map(|c| (t, c)));
            let (t, compiled) = match result {
                Ok(x) => x,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            let opts = SolveOptions {
                reference: compiled.reference,
            };
            let report = match solve_with(&compiled.problem, &opts) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {file}: {e}");
                    return ExitCode::from(2);
                }
            };
            let name = if t.name.is_empty() {
                file.clone()
            } else {
                t.name.clone()
            };
            let out = ReportOut::new(&name, &compiled, &report);
            if json {
                match serde_json::to_string_pretty(&out) {
                    Ok(s) => println!("{s}"),
                    Err(e) => {
                        eprintln!("error: {e}");
                        return ExitCode::from(1);
                    }
                }
            } else {
                print!("{}", out.table());
            }
            ExitCode::SUCCESS
        }
    }
}
