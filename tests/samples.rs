//! `Solution::samples`: poses spread over a solution subspace. Every
//! sample must satisfy every constraint (checked by the independent
//! residuals of `common`), the samples must be distinct, and they must
//! fill the parameter box (not lie on a few lines of it).

mod common;

use nalgebra::{Point3, Vector3};
use pmf::task::Task;
use pmf::{solve, Constraint, Element, Plane, Problem, Relation, Sense};
use std::path::Path;

/// Checks the samples of every solution of `problem`: on the subspace,
/// pairwise distinct, and as many as asked for when `all` is true.
fn check(name: &str, problem: &Problem, n: usize, all: bool) {
    let report = solve(problem).unwrap();
    for (i, s) in report.solutions.iter().enumerate() {
        let samples = s.samples(n, 0.5);
        let expected = if s.dof() == 0 { 1 } else { n };
        assert!(
            !samples.is_empty() && samples.len() <= expected,
            "{name} solution {i}: {} samples of {expected}",
            samples.len()
        );
        if all {
            assert_eq!(samples.len(), expected, "{name} solution {i}");
        }
        for (k, x) in samples.iter().enumerate() {
            let r = common::max_residual(problem, x);
            assert!(r < 1e-9, "{name} solution {i} sample {k}: residual {r:e}");
        }
        for (a, x) in samples.iter().enumerate() {
            for y in &samples[a + 1..] {
                assert!(
                    !common::same_pose(x, y, 1e-9),
                    "{name} solution {i}: repeated sample"
                );
            }
        }
    }
}

#[test]
fn shipped_tasks_give_samples_on_their_subspaces() {
    // The shipped tasks and those only the benchmarks use.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<_> = ["config/tasks", "benches/tasks"]
        .iter()
        .flat_map(|dir| std::fs::read_dir(root.join(dir)).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    names.sort();
    let mut subspaces = 0;
    for path in &names {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let compiled = Task::load(path).unwrap().compile(&name).unwrap();
        let Ok(report) = compiled.solve() else {
            continue;
        };
        // The shipped subspaces (painting, two_rails_reach) are valid over
        // their whole parameter box: every sample is returned.
        check(&name, &compiled.problem, 100, true);
        subspaces += report.solutions.iter().filter(|s| s.dof() > 0).count();
    }
    assert!(
        subspaces >= 2,
        "{subspaces} subspaces among the shipped tasks"
    );
}

#[test]
fn practical_configurations_give_samples_on_their_subspaces() {
    for (name, make) in common::practical::configurations() {
        for seed in 0..20 {
            let (problem, _) = make(&mut common::rng(seed));
            check(name, &problem, 16, false);
        }
    }
}

/// A face on a face (3 DOF: θ about the normal, u and v in the plane):
/// every sample is valid, so all are returned, and they fill the
/// (θ, u) and (u, v) squares: every cell of a 4 × 4 grid holds between a
/// half and twice its share.
#[test]
fn samples_of_a_face_on_a_face_fill_the_parameter_box() {
    let face = Plane::new(Point3::origin(), Vector3::z()).unwrap();
    let mut c = Constraint::new(Relation::Coincident, 0, 0, 0.0);
    c.sense = Sense::Opposed;
    let problem = Problem {
        mobile: vec![Element::Plane(face)],
        fixed: vec![Element::Plane(face)],
        constraints: vec![c],
    };
    let n = 800;
    check("face on face", &problem, n, true);
    let s = &solve(&problem).unwrap().solutions[0];
    assert_eq!(s.dof(), 3);
    let span = 0.5;
    let params: Vec<_> = s
        .samples(n, span)
        .iter()
        .map(|x| s.project(x, None).unwrap().0)
        .collect();
    let rep = &s.representative_params;
    let unit = |i: usize, v: f64| {
        if i == 0 {
            (v + std::f64::consts::PI) / std::f64::consts::TAU
        } else {
            (v - rep[i] + span) / (2.0 * span)
        }
    };
    for (a, b) in [(0, 1), (1, 2)] {
        let mut cells = [0usize; 16];
        for p in &params {
            let (x, y) = (unit(a, p[a]), unit(b, p[b]));
            assert!((-1e-9..=1.0 + 1e-9).contains(&x) && (-1e-9..=1.0 + 1e-9).contains(&y));
            let cell = |v: f64| ((v * 4.0) as usize).min(3);
            cells[cell(x) * 4 + cell(y)] += 1;
        }
        let share = n / 16;
        assert!(
            cells.iter().all(|&k| k >= share / 2 && k <= 2 * share),
            "parameters {a}, {b}: cells {cells:?} (share {share})"
        );
    }
}
