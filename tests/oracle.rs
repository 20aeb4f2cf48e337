//! The ground-truth oracle (DESIGN.md 3.7): sample a mobile pose X*, build
//! constraints that X* satisfies by construction, and check the solver
//! against geometry: X* is in the solution set, every returned pose and
//! sampled subspace instance satisfies every constraint, and the DOF equals
//! 6 − rank of the constraint Jacobian at X*.

mod common;

use common::*;
use nalgebra::Isometry3;
use pmf::{solve, Constraint, ElementKind, Problem, Relation, Status};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rand::Rng;

const RESIDUAL: f64 = 1e-9;
const POSE_TOL: f64 = 1e-6;

#[derive(Debug, Default)]
struct Tally {
    cases: usize,
    contained: usize,
    not_decoupled: usize,
    partial: usize,
    dof_checked: usize,
    instances: usize,
}

/// Checks one problem whose constraints `x` satisfies. Returns Err with a
/// description on a real failure.
fn check(pb: &Problem, x: &Isometry3<f64>, tally: &mut Tally, r: &mut Rng8) -> Result<(), String> {
    tally.cases += 1;
    let rep = solve(pb).map_err(|e| format!("solve failed: {e}"))?;
    // Every returned pose satisfies every constraint.
    for (k, s) in rep.solutions.iter().enumerate() {
        let res = max_residual(pb, &s.representative);
        if res > RESIDUAL {
            return Err(format!(
                "solution {k} representative residual {res:e}: {:?}",
                s.describe()
            ));
        }
        if s.dof() > 0 {
            let infos = s.params();
            for _ in 0..6 {
                let p: Vec<f64> = infos
                    .iter()
                    .map(|i| {
                        let (lo, hi) = i.ranges[r.gen_range(0..i.ranges.len())];
                        let (lo, hi) = (
                            if lo.is_finite() { lo } else { -2.0 },
                            if hi.is_finite() { hi } else { 2.0 },
                        );
                        if hi <= lo {
                            return lo;
                        }
                        r.gen_range(lo..hi)
                    })
                    .collect();
                if let Some(y) = s.instance(&p) {
                    tally.instances += 1;
                    let res = max_residual(pb, &y);
                    if res > RESIDUAL {
                        return Err(format!(
                            "solution {k} instance {p:?} residual {res:e}: {:?}",
                            s.describe()
                        ));
                    }
                }
            }
        }
    }
    let dof_expected = jacobian_dof(pb, x);
    let hit = rep.solutions.iter().find(|s| {
        if s.dof() == 0 {
            same_pose(&s.representative, x, POSE_TOL)
        } else {
            s.project(x, None)
                .is_some_and(|(_, y)| same_pose(&y, x, POSE_TOL))
        }
    });
    match hit {
        Some(s) => {
            tally.contained += 1;
            // Projection is idempotent on the subspace.
            if s.dof() > 0 {
                let (_, y) = s.project(x, None).unwrap();
                let Some((_, z)) = s.project(&y, None) else {
                    return Err(format!("re-projection failed: {:?}", s.describe()));
                };
                if !same_pose(&y, &z, POSE_TOL) {
                    return Err("projection is not idempotent".into());
                }
            }
            tally.dof_checked += 1;
            if s.dof() != dof_expected {
                return Err(format!(
                    "DOF {} but the Jacobian says {dof_expected}: {:?} status {:?}",
                    s.dof(),
                    s.describe(),
                    rep.status
                ));
            }
            Ok(())
        }
        None if rep.status == Status::NotDecoupled => {
            tally.not_decoupled += 1;
            Ok(())
        }
        None if !rep.complete => {
            tally.partial += 1;
            Ok(())
        }
        None => Err(format!(
            "X* not among {} solutions (status {:?}, diagnoses {:?})",
            rep.solutions.len(),
            rep.status,
            rep.diagnoses
        )),
    }
}

fn build(
    r: &mut Rng8,
    specs: &[(Relation, ElementKind, ElementKind)],
    share: bool,
) -> (Problem, Isometry3<f64>) {
    let x = pose(r);
    let mut pb = Problem::default();
    for &(rel, mk, fk) in specs {
        // Sometimes reuse a mobile element of the same kind (rules on shared
        // points fire only then).
        let reuse = share && r.gen_bool(0.4);
        let mi = match pb.mobile.iter().position(|e| e.kind() == mk) {
            Some(i) if reuse => i,
            _ => {
                pb.mobile.push(element(r, mk));
                pb.mobile.len() - 1
            }
        };
        let f0 = element(r, fk);
        let (f, value, sense, side) = make_satisfied(r, rel, &pb.mobile[mi], f0, &x);
        pb.fixed.push(f);
        let mut c = Constraint::new(rel, mi, pb.fixed.len() - 1, value);
        c.sense = sense;
        c.side = side;
        pb.constraints.push(c);
    }
    (pb, x)
}

fn runner(cases: u32) -> TestRunner {
    let cfg = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(cfg, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]))
}

#[test]
fn each_of_the_thirty_constraints_alone() {
    let cat = catalogue();
    assert_eq!(cat.len(), 30);
    let mut tally = Tally::default();
    for (i, spec) in cat.iter().enumerate() {
        for seed in 0..12u64 {
            let mut r = rng(1000 * i as u64 + seed);
            let (pb, x) = build(&mut r, &[*spec], false);
            check(&pb, &x, &mut tally, &mut r)
                .unwrap_or_else(|e| panic!("{spec:?} seed {seed}: {e}"));
        }
    }
    println!("single constraints: {tally:?}");
    assert_eq!(
        tally.not_decoupled + tally.partial,
        0,
        "a single constraint must always be solved"
    );
    assert_eq!(tally.contained, tally.cases);
}

#[test]
fn random_sets_of_two_to_six() {
    let cat = catalogue();
    let tally = std::cell::RefCell::new(Tally::default());
    let mut runner = runner(cases_from_env(400));
    let failures = std::cell::RefCell::new(Vec::new());
    let res = runner.run(&(0u64..u64::MAX, 2usize..=6), |(seed, n)| {
        let mut r = rng(seed);
        let specs: Vec<_> = (0..n).map(|_| cat[r.gen_range(0..cat.len())]).collect();
        let (pb, x) = build(&mut r, &specs, true);
        if let Err(e) = check(&pb, &x, &mut tally.borrow_mut(), &mut r) {
            failures
                .borrow_mut()
                .push(format!("seed {seed} n {n} {specs:?}: {e}"));
        }
        Ok(())
    });
    res.unwrap();
    let (tally, failures) = (tally.into_inner(), failures.into_inner());
    let share = tally.not_decoupled as f64 / tally.cases as f64;
    println!(
        "random sets: {tally:?}; not-decoupled share {:.1} %",
        100.0 * share
    );
    for f in failures.iter().take(10) {
        println!("FAILURE {f}");
    }
    assert!(failures.is_empty(), "{} failures", failures.len());
}

/// Replays one random set: `PMF_SEED=… PMF_N=… cargo test --test oracle replay -- --ignored --nocapture`.
#[test]
#[ignore]
fn replay() {
    let seed: u64 = std::env::var("PMF_SEED").unwrap().parse().unwrap();
    let n: usize = std::env::var("PMF_N").unwrap().parse().unwrap();
    let cat = catalogue();
    let mut r = rng(seed);
    let specs: Vec<_> = (0..n).map(|_| cat[r.gen_range(0..cat.len())]).collect();
    let (pb, x) = build(&mut r, &specs, true);
    println!("{pb:#?}\nX* = {x:?}");
    for c in &pb.constraints {
        println!("residual at X*: {:e}", residual(&pb, c, &x));
    }
    let rep = solve(&pb).unwrap();
    println!("{:?} {:?}", rep.status, rep.diagnoses);
    for s in &rep.solutions {
        println!(
            "{:?} dof {} rep {:?}",
            s.describe(),
            s.dof(),
            s.representative
        );
        if let Some((p, y)) = s.project(&x, None) {
            println!(
                "  project(X*) params {p:?} dt {:e} dR {:e}",
                (y.translation.vector - x.translation.vector).norm(),
                y.rotation.angle_to(&x.rotation)
            );
        }
    }
    let mut t = Tally::default();
    println!("{:?}", check(&pb, &x, &mut t, &mut r));
}

/// Number of random cases: `PMF_ORACLE_CASES` or the default.
fn cases_from_env(default: u32) -> u32 {
    std::env::var("PMF_ORACLE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
