//! Runs a solve in a loop (for profilers): `profile_solve TASK N [TRUNCATE]`.
use pmf::solver::solve;
use pmf::task::Task;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).map(String::as_str).unwrap_or("thirty_two.yaml");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("config/tasks")
        .join(name);
    let mut p = Task::load(&path).unwrap().compile("t").unwrap().problem;
    if let Some(k) = a.get(3).and_then(|v| v.parse().ok()) {
        p.constraints.truncate(k);
    }
    let n: usize = a.get(2).and_then(|v| v.parse().ok()).unwrap_or(20000);
    let mut k = 0;
    for _ in 0..n {
        k += solve(&p).unwrap().solutions.len();
    }
    println!("{k}");
}
