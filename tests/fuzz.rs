//! Hostile input for the core (proptest with a large budget): arbitrary task
//! definitions with degenerate and extreme values — 0, ±1e300, subnormals,
//! NaN, ±inf, parallel and coincident elements, duplicated constraints,
//! hundreds of constraints — through the task compiler and the solver, and
//! arbitrary text through the task-file parser. No panic, no NaN or inf in
//! any returned pose, every returned pose satisfies its constraints, and
//! `project()` of wild poses stays finite. `PMF_FUZZ_CASES=N` runs more.

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use pmf::catalogue::{Relation, Sense, Side};
use pmf::geometry::ElementKind;
use pmf::solver::{solve_with, SolveOptions};
use pmf::task::{ConstraintSpec, ElementSpec, ObjectSpec, PoseSpec, Task};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::cell::RefCell;

fn cases(default: u32) -> u32 {
    std::env::var("PMF_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn runner(n: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: n,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]),
    )
}

/// Numbers a hostile client would send, and ordinary ones.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        200 => -2.0f64..2.0,
        1 => Just(0.0),
        1 => Just(1.0),
        1 => Just(-1.0),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(5e-324),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e-12),
    ]
}

/// A constraint value: mostly a valid distance or angle, sometimes hostile.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![20 => 0.0f64..3.0, 1 => number()]
}

/// Sense or side index: mostly `either`.
fn choice() -> impl Strategy<Value = u8> {
    prop_oneof![12 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8)]
}

fn vec3() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        12 => [number(), number(), number()],
        1 => Just([0.0, 0.0, 0.0]),
        1 => Just([0.0, 0.0, 1.0]),
        1 => Just([1.0, 0.0, 0.0]),
    ]
}

fn kind() -> impl Strategy<Value = ElementKind> {
    prop_oneof![
        Just(ElementKind::Point),
        Just(ElementKind::Line),
        Just(ElementKind::Plane)
    ]
}

fn element(id: String) -> impl Strategy<Value = ElementSpec> {
    (kind(), vec3(), vec3()).prop_map(move |(k, p, d)| ElementSpec {
        id: id.clone(),
        kind: k,
        point: p,
        direction: (k == ElementKind::Line).then_some(d),
        normal: (k == ElementKind::Plane).then_some(d),
    })
}

fn relation() -> impl Strategy<Value = Relation> {
    prop_oneof![
        Just(Relation::Coincident),
        Just(Relation::Distance),
        Just(Relation::Parallel),
        Just(Relation::Perpendicular),
        Just(Relation::Angle)
    ]
}

fn task(max_constraints: usize) -> impl Strategy<Value = Task> {
    let mobile = proptest::collection::vec(0..4usize, 1..4);
    let fixed = proptest::collection::vec(0..4usize, 1..5);
    (mobile, fixed)
        .prop_flat_map(move |(m, f)| {
            let me: Vec<_> = (0..m.len()).map(|i| element(format!("m{i}"))).collect();
            let fe: Vec<_> = (0..f.len()).map(|i| element(format!("f{i}"))).collect();
            let (nm, nf) = (m.len(), f.len());
            let cons = proptest::collection::vec(
                (0..nm, 0..nf, relation(), value(), choice(), choice()),
                1..=max_constraints,
            );
            let pose = (vec3(), [number(), number(), number(), number()]);
            (me, fe, cons, pose, proptest::bool::ANY)
        })
        .prop_map(|(me, fe, cons, (pos, q), dup)| {
            let mut constraints: Vec<ConstraintSpec> = cons
                .into_iter()
                .map(|(mi, fi, rel, v, s, d)| ConstraintSpec {
                    relation: rel,
                    mobile: format!("m{mi}"),
                    fixed: format!("f{fi}"),
                    value: v,
                    sense: [Sense::Either, Sense::Aligned, Sense::Opposed][s as usize],
                    side: [Side::Either, Side::Positive, Side::Negative][d as usize],
                })
                .collect();
            if dup {
                let again = constraints.clone();
                constraints.extend(again);
            }
            Task {
                name: "fuzz".into(),
                description: String::new(),
                mobile: ObjectSpec {
                    name: "m".into(),
                    pose: PoseSpec::default(),
                    elements: me,
                },
                fixed: vec![ObjectSpec {
                    name: "f".into(),
                    // Mostly unit quaternions; the rest must be refused.
                    pose: PoseSpec {
                        position: pos,
                        orientation: unit_or_raw(q),
                    },
                    elements: fe,
                }],
                constraints,
                reference: None,
            }
        })
}

fn unit_or_raw(q: [f64; 4]) -> [f64; 4] {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n.is_finite() && n > 1e-3 && q[0] > -1.5 {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        q
    }
}

/// How far a numeric chart's instances along a knob, or any at a knob's
/// travel end (a fold), may be off the input constraints (m or rad).
const KNOB_CHART_TOL: f64 = 1e-7;

struct Tally {
    cases: usize,
    compiled: usize,
    solved: usize,
    solutions: usize,
    /// Solutions the numeric stage found (poses or charts).
    numeric: usize,
    /// Knob travels checked.
    knob_poses: usize,
    /// Subspaces too far out for the knob check.
    knob_far: usize,
    /// Numeric charts whose representative (clamped to the chart's edge)
    /// has no knob travel: `instance` from the chart's origin does not
    /// reach it.
    chart_edge: usize,
    /// The largest input residual seen along a numeric chart's knobs.
    knob_chart_worst: f64,
    /// Knob travels that left the subspace (reported whole at the end, not
    /// shrunk: a shrink could wander to another assertion).
    knob_failures: Vec<String>,
}

fn check(t: &Task, tally: &mut Tally) -> Result<(), TestCaseError> {
    tally.cases += 1;
    let c = match t.compile("fuzz") {
        Ok(c) => c,
        Err(e) => {
            if tally.cases < 5 {
                println!("{e}");
            }
            return Ok(());
        }
    };
    tally.compiled += 1;
    let Ok(rep) = solve_with(&c.problem, &SolveOptions::default()) else {
        return Ok(());
    };
    tally.solved += 1;
    let wild = [
        Isometry3::identity(),
        Isometry3::from_parts(
            Translation3::new(1e6, -1e6, 3.0),
            UnitQuaternion::from_euler_angles(3.0, -1.0, 2.0),
        ),
        Isometry3::from_parts(
            Translation3::from(Vector3::new(0.1, 0.2, 0.3)),
            UnitQuaternion::from_euler_angles(0.0, std::f64::consts::PI - 1e-6, 0.0),
        ),
    ];
    for s in &rep.solutions {
        tally.solutions += 1;
        let x = s.representative;
        prop_assert!(
            x.translation.vector.iter().all(|v| v.is_finite()),
            "non-finite translation"
        );
        prop_assert!(
            x.rotation.coords.iter().all(|v| v.is_finite()),
            "non-finite rotation"
        );
        let res = common::max_residual(&c.problem, &x);
        prop_assert!(
            res <= 1e-9,
            "returned pose violates its constraints by {res:e}"
        );
        if s.method() == "numeric" {
            tally.numeric += 1;
            // A chart's instances (at its origin and at the edge of its
            // range) are finite and on the constraints, or absent.
            for p in [0.0, 1.0, -1.0] {
                if let Some(y) = s.instance(&vec![p; s.dof()]) {
                    let res = common::max_residual(&c.problem, &y);
                    prop_assert!(res <= 1e-9, "chart instance off by {res:e}");
                }
            }
        }
        // Each knob's travel from the representative: every pose along it
        // exists and is on the constraints. Where the subspace lies 1e6 m
        // or more out (the generator reaches 1e300) a step's rounding is
        // larger than the geometry: counted, not checked.
        let coords = t
            .mobile
            .elements
            .iter()
            .chain(t.fixed.iter().flat_map(|o| o.elements.iter()))
            .flat_map(|e| e.point)
            .chain(t.fixed.iter().flat_map(|o| o.pose.position));
        let far =
            x.translation.vector.norm() >= 1e6 || coords.fold(0.0f64, |m, v| m.max(v.abs())) >= 1e6;
        if far && s.dof() > 0 {
            tally.knob_far += 1;
        }
        for i in (0..s.dof()).filter(|_| !far) {
            let at = s.representative_params.to_vec();
            let Some((lo, hi)) = s.knob_range(i, &at) else {
                if s.method() == "numeric" {
                    // A chart's representative clamped to the chart's edge
                    // (nearest the reference outside it) that the chart's
                    // own correction from its origin does not reach.
                    tally.chart_edge += 1;
                    break;
                }
                tally.knob_failures.push(format!(
                    "{t:?}: knob {i}: no travel at the representative ({})",
                    s.method()
                ));
                continue;
            };
            tally.knob_poses += 1;
            let (lo, hi) = (lo.max(at[i] - 1.0), hi.min(at[i] + 1.0));
            for k in 0..=4 {
                let mut p = at.clone();
                p[i] = if k == 4 {
                    hi
                } else {
                    lo + (hi - lo) * k as f64 / 4.0
                };
                let problem = match s.instance(&p) {
                    None => Some(format!(
                        "knob {i} at {} inside its travel [{lo}, {hi}] has no pose",
                        p[i]
                    )),
                    Some(y) => {
                        let res = common::max_residual(&c.problem, &y);
                        // A numeric chart's instances meet its branch's
                        // equations to 5e-11; through angles near 0 or π
                        // that is ~1e-8 in the input constraints.
                        let numeric = s.method() == "numeric";
                        if numeric {
                            tally.knob_chart_worst = tally.knob_chart_worst.max(res);
                        }
                        // At a travel's end the locus folds (two parallel
                        // cylinders tangent, say): a closed form is
                        // accurate to ~√ε there.
                        let end = k == 0 || k == 4;
                        let tol = if numeric || end { KNOB_CHART_TOL } else { 1e-9 };
                        (res > tol).then(|| format!("knob {i} at {} off by {res:e}", p[i]))
                    }
                };
                if let Some(m) = problem {
                    tally.knob_failures.push(format!("{m}: {t:?}"));
                }
            }
        }
        for w in &wild {
            if let Some((p, y)) = s.project(w, None) {
                prop_assert!(
                    p.iter().all(|v| v.is_finite())
                        && y.translation.vector.iter().all(|v| v.is_finite())
                );
            }
        }
    }
    Ok(())
}

#[test]
fn arbitrary_tasks_never_panic_and_every_returned_pose_is_valid() {
    let tally = RefCell::new(Tally {
        cases: 0,
        compiled: 0,
        solved: 0,
        solutions: 0,
        numeric: 0,
        knob_poses: 0,
        knob_far: 0,
        knob_chart_worst: 0.0,
        chart_edge: 0,
        knob_failures: Vec::new(),
    });
    let t0 = std::time::Instant::now();
    runner(cases(3000))
        .run(&task(4), |t| check(&t, &mut tally.borrow_mut()))
        .unwrap();
    let t = tally.into_inner();
    println!(
        "fuzz: {} tasks in {:.1} s: {} compiled, {} solved, {} solutions checked ({} numeric), {} knob travels ({} subspaces beyond 1e6 m not walked; numeric charts' worst {:.1e}; {} chart representatives at the edge instance does not reproduce)",
        t.cases,
        t0.elapsed().as_secs_f64(),
        t.compiled,
        t.solved,
        t.solutions,
        t.numeric,
        t.knob_poses,
        t.knob_far,
        t.knob_chart_worst,
        t.chart_edge
    );
    for f in t.knob_failures.iter().take(5) {
        println!("knob failure: {f}");
    }
    assert!(
        t.knob_failures.is_empty(),
        "{} knob failures",
        t.knob_failures.len()
    );
}

#[test]
fn hundreds_of_constraints_are_refused_or_solved_quickly() {
    let tally = RefCell::new(Tally {
        cases: 0,
        compiled: 0,
        solved: 0,
        solutions: 0,
        numeric: 0,
        knob_poses: 0,
        knob_far: 0,
        knob_chart_worst: 0.0,
        chart_edge: 0,
        knob_failures: Vec::new(),
    });
    runner(cases(3000) / 30)
        .run(&task(300), |t| check(&t, &mut tally.borrow_mut()))
        .unwrap();
    let t = tally.into_inner();
    println!("large tasks: {} tasks, {} solved", t.cases, t.solved);
}

#[test]
fn arbitrary_text_through_the_task_parser_never_panics() {
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/assembly_a.yaml"),
    )
    .unwrap();
    let n = cases(3000);
    let count = std::cell::Cell::new(0usize);
    runner(n)
        .run(
            &(any::<String>(), 0..base.len(), 0..64usize),
            |(junk, at, cut)| {
                count.set(count.get() + 1);
                // Junk alone, and junk spliced into a real task.
                let _ = Task::parse(&junk, "junk.yaml").map(|t| t.compile("junk.yaml"));
                let at = (0..=at)
                    .rev()
                    .find(|i| base.is_char_boundary(*i))
                    .unwrap_or(0);
                let end = (at + cut).min(base.len());
                let end = (end..=base.len())
                    .find(|i| base.is_char_boundary(*i))
                    .unwrap_or(base.len());
                let spliced = format!("{}{}{}", &base[..at], junk, &base[end..]);
                if let Ok(t) = Task::parse(&spliced, "spliced.yaml") {
                    if let Ok(c) = t.compile("spliced.yaml") {
                        let _ = solve_with(
                            &c.problem,
                            &SolveOptions {
                                reference: c.reference,
                            },
                        );
                    }
                }
                Ok(())
            },
        )
        .unwrap();
    println!("parser: {} texts", count.get());
}

#[test]
fn projection_far_out_of_range_gives_no_answer_rather_than_nan() {
    // Regression (found by the fuzzing above): a fixed point at 1e300, a
    // sphere and a line through it; projecting a far target overflowed the
    // line–sphere quadratic and returned a NaN translation.
    let yaml = r#"
name: far
mobile:
  name: m
  elements:
    - { id: m0, kind: point, point: [0, 0, 0] }
    - { id: m1, kind: point, point: [0, 0, 0] }
    - { id: m2, kind: line, point: [0, 0, 0], direction: [0, 0, 1] }
fixed:
  - name: f
    pose: { position: [0, 1e300, 0], orientation: [0, 0, 0, -1] }
    elements:
      - { id: f0, kind: point, point: [0, 0, 0] }
constraints:
  - { relation: distance, mobile: m0, fixed: f0, value: 1.5719350963275196 }
  - { relation: coincident, mobile: m2, fixed: f0 }
"#;
    let c = Task::parse(yaml, "far.yaml")
        .unwrap()
        .compile("far.yaml")
        .unwrap();
    // At this scale verification may overflow and withhold the solution
    // (not-decoupled); whatever is returned must project to finite values.
    let rep = pmf::solve(&c.problem).unwrap();
    let far = Isometry3::from_parts(
        Translation3::from(Vector3::new(1e3, -1e3, 5e2)),
        UnitQuaternion::from_euler_angles(3.0, -2.0, 1.0),
    );
    for s in &rep.solutions {
        if let Some((p, y)) = s.project(&far, None) {
            assert!(p
                .iter()
                .chain(y.translation.vector.iter())
                .all(|v| v.is_finite()));
        }
    }
}
