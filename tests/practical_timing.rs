//! Wall-clock figures of the practical configurations (a measurement, it
//! checks nothing; the oracle checks their answers): per configuration,
//! the median, 90th percentile and slowest solve of `PMF_CASES` (40)
//! instances, each the mean of 5 solves; beside it the same instances'
//! redundant twins (one or two extra constraints X* satisfies, fixed
//! points moved 1e-11 m), the clean instances' largest DOF, and, over the
//! rigid instances (DOF 0: there every extra is implied, so the twin is the
//! same task), the median and 90th percentile of each twin's time over its
//! clean instance's. (Where the clean task leaves freedom, the extras take
//! it away: that twin is another, more constrained task.) Run with
//! `cargo test --release --test practical_timing -- --ignored --nocapture`.
mod common;
use common::{practical, rng, rounded, with_extras};
use pmf::solver::solve;
use pmf::Problem;

/// Mean solve time of `pb` over a few solves, µs.
fn time(pb: &Problem) -> f64 {
    let reps = 5;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(solve(pb).ok());
    }
    t0.elapsed().as_secs_f64() * 1e6 / reps as f64
}

/// Median, 90th percentile, slowest (with its seed).
fn summary(mut t: Vec<(f64, u64)>) -> String {
    t.sort_by(|a, b| a.0.total_cmp(&b.0));
    let m = t.len();
    format!(
        "{:>8.1} {:>8.1} {:>8.1} (seed {:>2})",
        t[m / 2].0,
        t[m * 9 / 10].0,
        t[m - 1].0,
        t[m - 1].1
    )
}

#[test]
#[ignore]
fn practical_timing() {
    let n: u64 = std::env::var("PMF_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    println!("          clean: p50 p90 max µs          redundant twin: p50 p90 max µs   dof  rigid twin/clean: p50 p90 (n)");
    let only: Option<usize> = std::env::var("PMF_K").ok().and_then(|v| v.parse().ok());
    for (k, (name, gen)) in practical::configurations().into_iter().enumerate() {
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let (mut clean, mut twin) = (Vec::new(), Vec::new());
        // The clean instances' largest DOF, and for the rigid ones (where
        // every extra is implied: `with_extras`) each twin's time over its
        // clean instance's.
        let (mut dof, mut ratio) = (0, Vec::new());
        for seed in 0..n {
            let mut r = rng(100_000 * (k as u64 + 1) + seed);
            let (pb, x) = gen(&mut r);
            let t_clean = time(&pb);
            clean.push((t_clean, seed));
            let d = solve(&pb).map_or(0, |rep| {
                rep.solutions.iter().map(|s| s.dof()).max().unwrap_or(0)
            });
            dof = dof.max(d);
            if std::env::var_os("PMF_CLEAN_ONLY").is_some() {
                twin.push((0.0, seed));
                continue;
            }
            let extra = with_extras(&mut r, &pb, &x, 1 + seed as usize % 2);
            let rounded = rounded(&mut r, &extra, 1e-11);
            let t = time(&rounded);
            twin.push((t, seed));
            if d == 0 {
                ratio.push(t / t_clean);
            }
            // PMF_SLOW=µs: why the twins slower than that took long.
            let slow: Option<f64> = std::env::var("PMF_SLOW").ok().and_then(|v| v.parse().ok());
            if slow.is_some_and(|s| t > s) {
                for d in solve(&rounded).map(|r| r.diagnoses).unwrap_or_default() {
                    println!("SLOW {k} {seed} {t:.0} µs: {:?} {}", d.status, d.reason);
                }
            }
        }
        ratio.sort_by(f64::total_cmp);
        let rigid = match ratio.len() {
            0 => "           -".to_string(),
            m => format!("{:>5.1} {:>5.1} ({m})", ratio[m / 2], ratio[m * 9 / 10]),
        };
        println!(
            "{k:2} {}   {}  {dof:>3}  {rigid:>16}  {name}",
            summary(clean),
            summary(twin)
        );
    }
}

/// One redundant twin, described (and its clean configuration's
/// diagnoses): `PMF_K=… PMF_SEED=… cargo test --release --test
/// practical_timing twin -- --ignored --nocapture`.
#[test]
#[ignore]
fn twin() {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let (k, seed) = (var("PMF_K").unwrap_or(0), var("PMF_SEED").unwrap_or(0));
    let (name, gen) = practical::configurations()[k as usize];
    let mut r = rng(100_000 * (k + 1) + seed);
    let (pb, x) = gen(&mut r);
    let extra = with_extras(&mut r, &pb, &x, 1 + seed as usize % 2);
    let twin = rounded(&mut r, &extra, 1e-11);
    println!(
        "{name}: clean {:.1} µs, twin {:.1} µs",
        time(&pb),
        time(&twin)
    );
    for c in &twin.constraints[pb.constraints.len()..] {
        println!(
            "extra {c:?} {:?} {:?}",
            twin.mobile[c.mobile], twin.fixed[c.fixed]
        );
    }
    // PMF_REPS=n: n more solves of the twin (of the clean problem with
    // PMF_CLEAN), for a profiler.
    let profiled = if std::env::var_os("PMF_CLEAN").is_some() {
        &pb
    } else {
        &twin
    };
    for _ in 0..var("PMF_REPS").unwrap_or(0) {
        std::hint::black_box(solve(profiled).ok());
    }
    if std::env::var_os("PMF_DUMP").is_some() {
        println!("clean problem: {pb:?}\nX* {x:?}");
    }
    let clean = solve(&pb).unwrap();
    for s in &clean.solutions {
        println!(
            "clean: solution {} dof {} notes {:?}",
            s.method(),
            s.dof(),
            s.notes.to_vec()
        );
    }
    for d in &clean.diagnoses {
        println!(
            "clean: diagnosis {:?} {:?}: {}",
            d.status, d.constraints, d.reason
        );
    }
    let rep = solve(&twin).unwrap();
    println!(
        "status {:?} complete {} redundant {:?}",
        rep.status, rep.complete, rep.redundant
    );
    for s in &rep.solutions {
        println!(
            "solution {} dof {}: {:?}",
            s.method(),
            s.dof(),
            s.describe()
        );
    }
    for d in &rep.diagnoses {
        println!("diagnosis {:?} {:?}: {}", d.status, d.constraints, d.reason);
    }
}
