//! Runs the 32-solution solve in a loop (for profilers).
use pmf::solver::solve;
use pmf::task::Task;
fn main() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/thirty_two.yaml");
    let p = Task::load(&path).unwrap().compile("t").unwrap().problem;
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20000);
    let mut k = 0;
    for _ in 0..n {
        k += solve(&p).unwrap().solutions.len();
    }
    println!("{k}");
}
