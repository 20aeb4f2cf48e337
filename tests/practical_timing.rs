//! Wall-clock figures of the practical configurations (a measurement, it
//! checks nothing; the oracle checks their answers): per configuration,
//! the median, 90th percentile and slowest solve of `PMF_CASES` (40)
//! instances, each the mean of 5 solves. Run with
//! `cargo test --release --test practical_timing -- --ignored --nocapture`.
mod common;
use common::{practical, rng};
use pmf::solver::solve;

#[test]
#[ignore]
fn practical_timing() {
    let n: u64 = std::env::var("PMF_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    for (k, (name, gen)) in practical::configurations().into_iter().enumerate() {
        let mut t = Vec::new();
        for seed in 0..n {
            let mut r = rng(100_000 * (k as u64 + 1) + seed);
            let (pb, _) = gen(&mut r);
            let reps = 5;
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                std::hint::black_box(solve(&pb).ok());
            }
            t.push((t0.elapsed().as_secs_f64() * 1e6 / reps as f64, seed));
        }
        t.sort_by(|a, b| a.0.total_cmp(&b.0));
        let m = t.len();
        println!(
            "{k:2} {:>9.1} {:>9.1} {:>9.1} µs (seed {})  {name}",
            t[m / 2].0,
            t[m * 9 / 10].0,
            t[m - 1].0,
            t[m - 1].1
        );
    }
}
