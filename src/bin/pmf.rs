//! `pmf`: solve a relational positioning task file from the command line.

use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use pmf::multi::MultiTask;
use pmf::report::{MultiOut, ReportOut};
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
            if pmf::task::read_text(&task).is_ok_and(|t| MultiTask::is_multi(&t)) {
                return solve_multi(&task, &file, json);
            }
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
            print_out(&out, json, |o| o.table())
        }
    }
}

/// A task with several mobile objects: the tree of choices.
fn solve_multi(path: &std::path::Path, file: &str, json: bool) -> ExitCode {
    let solved = MultiTask::load(path).and_then(|t| t.solve().map(|(p, l)| (t, p, l)));
    let (t, plan, tree) = match solved {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {file}: {e}");
            return ExitCode::from(2);
        }
    };
    let name = if t.name.is_empty() { file } else { &t.name };
    print_out(&MultiOut::new(name, &plan.order, &tree), json, |o| {
        o.table()
    })
}

/// Prints `out` as JSON or as its table. A reader that closed the pipe
/// (`pmf solve … --json | head -1`) ends the output quietly.
fn print_out<T: serde::Serialize>(out: &T, json: bool, table: impl Fn(&T) -> String) -> ExitCode {
    let text = if json {
        match serde_json::to_string_pretty(out) {
            Ok(s) => s + "\n",
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    } else {
        table(out)
    };
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: stdout: {e}");
            ExitCode::from(1)
        }
    }
}
