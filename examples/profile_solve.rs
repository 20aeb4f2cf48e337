//! Runs a solve in a loop (for profilers): `profile_solve TASK N [TRUNCATE]`.
//! With `PMF_PERCENTILES=1` it times every solve and prints the median,
//! p99 and largest wall-clock time.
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
    let timed = std::env::var_os("PMF_PERCENTILES").is_some();
    let mut times = Vec::with_capacity(if timed { n } else { 0 });
    let mut k = 0;
    for _ in 0..n {
        let t0 = std::time::Instant::now();
        k += solve(&p).unwrap().solutions.len();
        if timed {
            times.push(t0.elapsed().as_secs_f64() * 1e6);
        }
    }
    println!("{k}");
    if timed && !times.is_empty() {
        times.sort_by(f64::total_cmp);
        let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
        println!(
            "{name}: {n} solves, median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            at(0.5),
            at(0.99),
            times[times.len() - 1]
        );
    }
}
