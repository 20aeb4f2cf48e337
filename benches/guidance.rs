//! The guidance step function per tick (target: ≤ 2 µs for the paper's
//! tasks), with `project()` alone and the step without motion limits (the
//! published target is the projection) as baselines in the same run.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pmf::guidance::{step, GuidanceParams, Input, Memory, MotionLimits};
use pmf::solver::solve;
use pmf::task::Task;

fn solution(name: &str) -> pmf::Solution {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("config/tasks")
        .join(name);
    let p = Task::load(&path).unwrap().compile(name).unwrap().problem;
    solve(&p).unwrap().solutions.remove(0)
}

/// The input of one 1 kHz tick at time `t`: a fresh master sample, guidance
/// on `s`.
fn tick<'a>(m: &'a Isometry3<f64>, s: &'a pmf::Solution, t: f64) -> Input<'a> {
    Input {
        master: Some(m),
        age: 0.0,
        subspace: Some(s),
        incompatible: false,
        enabled: true,
        present: true,
        dt: 1e-3,
        sample_time: t,
        advance: true,
    }
}

fn benches(c: &mut Criterion) {
    let gp = GuidanceParams::default();
    let unlimited = GuidanceParams {
        limits: MotionLimits::NONE,
        ..gp
    };
    for name in ["painting.yaml", "assembly_a.yaml"] {
        let s = solution(name);
        // The master moves up to 0.55 m/s: the target is limited (0.25 m/s)
        // on most ticks; without limits it is the projection.
        for (label, params) in [("", &gp), (" (no motion limits)", &unlimited)] {
            let mut mem = Memory::default();
            let mut k = 0u64;
            c.bench_function(&format!("guidance/step/{name}{label}"), |b| {
                b.iter(|| {
                    k += 1;
                    let t = k as f64 * 1e-3;
                    let m = Isometry3::from_parts(
                        Translation3::new(0.6 + 0.05 * (7.0 * t).sin(), 0.2 * (2.0 * t).cos(), 0.3),
                        UnitQuaternion::from_euler_angles(0.1 * t.sin(), 1.4, 0.0),
                    );
                    black_box(step(black_box(&tick(&m, &s, t)), params, &mut mem))
                })
            });
        }
        let m = Isometry3::from_parts(
            Translation3::new(0.6, 0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.1, 1.4, 0.0),
        );
        if name == "painting.yaml" {
            circle_and_turn(c, &s, &gp);
        }
        c.bench_function(&format!("guidance/baseline_project/{name}"), |b| {
            b.iter(|| black_box(s.project(black_box(&m), None)))
        });
    }
    // A numeric subspace (1 DOF in a local chart): the master moves about
    // its representative.
    let name = "two_rails_reach.yaml";
    let s = solution(name);
    assert_eq!(s.method(), "numeric");
    let base = s.representative;
    let mut mem = Memory::default();
    let mut k = 0u64;
    c.bench_function(&format!("guidance/step/{name} (numeric subspace)"), |b| {
        b.iter(|| {
            k += 1;
            let t = k as f64 * 1e-3;
            let m = Translation3::new(0.02 * (7.0 * t).sin(), 0.01 * (2.0 * t).cos(), 0.0)
                * base
                * UnitQuaternion::from_euler_angles(0.05 * t.sin(), 0.0, 0.0);
            black_box(step(black_box(&tick(&m, &s, t)), &gp, &mut mem))
        })
    });
    let m = Translation3::new(0.02, 0.01, 0.0) * base;
    c.bench_function(&format!("guidance/baseline_project/{name}"), |b| {
        b.iter(|| black_box(s.project(black_box(&m), None)))
    });
    // A two-angle family swept through its folds (tests/target_stream.rs):
    // the target travels the family within the limits where the projection
    // leaps (the step's slowest path: range ends, curvature).
    let fold =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/two_angle_fold.yaml");
    let p = Task::load(&fold).unwrap().compile("t").unwrap().problem;
    let s = solve(&p).unwrap().solutions.remove(0);
    for (label, params) in [("", &gp), (" (no motion limits)", &unlimited)] {
        let mut mem = Memory::default();
        let mut k = 0u64;
        c.bench_function(&format!("guidance/step/two-angle fold sweep{label}"), |b| {
            b.iter(|| {
                k += 1;
                let t = k as f64 * 1e-3;
                let m = Isometry3::from_parts(
                    Translation3::new(0.1, 0.2, 0.3),
                    UnitQuaternion::from_euler_angles(0.4, 0.2, std::f64::consts::TAU * t / 4.0),
                );
                black_box(step(black_box(&tick(&m, &s, t)), params, &mut mem))
            })
        });
    }
}

/// Issue #25's operator on the painting task: a 0.2 m circle at 0.6 m/s
/// turning the nozzle ±0.8 rad about the wall normal, every tick limited
/// (the speeds, and the accelerations and jerks where it turns).
fn circle_and_turn(c: &mut Criterion, s: &pmf::Solution, gp: &GuidanceParams) {
    let mut mem = Memory::default();
    let mut k = 0u64;
    c.bench_function(
        "guidance/step/painting.yaml circle and turn (limiting)",
        |b| {
            b.iter(|| {
                k += 1;
                let t = k as f64 * 1e-3;
                let q =
                    UnitQuaternion::from_axis_angle(
                        &nalgebra::Vector3::x_axis(),
                        0.8 * (6.0 * t).sin(),
                    ) * UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0);
                let m = Isometry3::from_parts(
                    Translation3::new(
                        0.78,
                        0.1 + 0.1 * (6.0 * t).cos(),
                        0.5 + 0.1 * (6.0 * t).sin(),
                    ),
                    q,
                );
                black_box(step(black_box(&tick(&m, s, t)), gp, &mut mem))
            })
        },
    );
}

criterion_group!(guidance, benches);
criterion_main!(guidance);
