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

/// Beyond this distance from the origin (metres, in a task of extent up to
/// `RESIDUAL_LENGTH`; in that share of its extent beyond) a pose's residual is
/// checked relative to it (1e-12 of the distance): a subspace instance can
/// lie far out where a line meets a nearly parallel plane, and doubles at
/// 20 km carry 4e-12 m per rounding (a representative too: a numeric
/// chart's projection of the reference can lie there).
const FAR: f64 = 1e3;
const POSE_TOL: f64 = 1e-6;

#[derive(Debug, Default)]
struct Tally {
    cases: usize,
    contained: usize,
    not_decoupled: usize,
    partial: usize,
    dof_checked: usize,
    /// Answers whose DOF was not compared: X* within ~1e-5 of a singular
    /// configuration ([`jacobian_dof`] says which).
    dof_ill_conditioned: usize,
    instances: usize,
    /// Answers that claim every solution (`complete`).
    complete: usize,
    /// Answers with a solution the numeric stage found.
    numeric: usize,
}

impl Tally {
    /// Adds `o`'s counts to these.
    fn add(&mut self, o: &Tally) {
        self.cases += o.cases;
        self.contained += o.contained;
        self.not_decoupled += o.not_decoupled;
        self.partial += o.partial;
        self.dof_checked += o.dof_checked;
        self.dof_ill_conditioned += o.dof_ill_conditioned;
        self.instances += o.instances;
        self.complete += o.complete;
        self.numeric += o.numeric;
    }
}

/// Checks one problem whose constraints `x` satisfies. Returns Err with a
/// description on a real failure. `generic`: also compare the DOF with the
/// Jacobian's rank (meaningless at a degenerate configuration).
fn check_with(
    pb: &Problem,
    x: &Isometry3<f64>,
    tally: &mut Tally,
    r: &mut Rng8,
    generic: bool,
) -> Result<(), String> {
    check_dof_at(pb, x, tally, r, generic, (pb, x))
}

/// [`check_with`], the DOF expected from the Jacobian of `dof_at` (the
/// same problem at unit scale: its rank threshold is in metres and
/// radians).
fn check_dof_at(
    pb: &Problem,
    x: &Isometry3<f64>,
    tally: &mut Tally,
    r: &mut Rng8,
    generic: bool,
    dof_at: (&Problem, &Isometry3<f64>),
) -> Result<(), String> {
    // Projection finds the nearest pose to about 1e-8 rad (the optimum of
    // a smooth score): at coordinates of 100 m that is 1e-6 m.
    let scale = pb
        .fixed
        .iter()
        .chain(pb.mobile.iter())
        .map(|e| match e {
            pmf::Element::Point(p) => p.coords.norm(),
            pmf::Element::Line(l) => l.point.coords.norm(),
            pmf::Element::Plane(p) => p.point.coords.norm(),
        })
        .fold(x.translation.vector.norm(), f64::max)
        .max(1.0);
    let near = |a: &Isometry3<f64>, b: &Isometry3<f64>| {
        let rot = |x: &Isometry3<f64>| Isometry3::from_parts(Default::default(), x.rotation);
        same_pose(a, b, POSE_TOL * scale) && same_pose(&rot(a), &rot(b), POSE_TOL)
    };
    // Residuals in metres are held to RESIDUAL up to a task of
    // RESIDUAL_LENGTH, beyond to RESIDUAL of its extent over that length
    // (the promise at every scale): measured on the task so scaled.
    let unit = (pmf::solver::extent(pb) / pmf::tol::RESIDUAL_LENGTH).max(1.0);
    let (unit_pb, _) = scaled(pb, x, 1.0 / unit);
    let max_residual = |_: &Problem, y: &Isometry3<f64>| {
        let y = Isometry3::from_parts((y.translation.vector / unit).into(), y.rotation);
        common::max_residual(&unit_pb, &y)
    };
    // Far from the origin, relative to the distance (see FAR).
    let allowed =
        |y: &Isometry3<f64>| RESIDUAL * (y.translation.vector.norm() / unit / FAR).max(1.0);
    tally.cases += 1;
    let rep = solve(pb).map_err(|e| format!("solve failed: {e}"))?;
    tally.complete += usize::from(rep.complete);
    if !rep.complete && std::env::var("PMF_WHY_INCOMPLETE").is_ok() {
        for d in rep
            .diagnoses
            .iter()
            .filter(|d| d.status == Status::NotDecoupled)
        {
            println!("INCOMPLETE {}", d.reason);
        }
    }
    tally.numeric += usize::from(rep.solutions.iter().any(|s| s.method() == "numeric"));
    // Every returned pose satisfies every constraint.
    for (k, s) in rep.solutions.iter().enumerate() {
        let res = max_residual(pb, &s.representative);
        if res > allowed(&s.representative) {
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
                    if res > allowed(&y) {
                        return Err(format!(
                            "solution {k} instance {p:?} residual {res:e}: {:?}",
                            s.describe()
                        ));
                    }
                    // The rotation of a pose of the subspace is its own
                    // projection's (closed forms; a numeric chart projects
                    // locally). Not the translation: near a fold of the
                    // translational intersection it moves 1e5 times more
                    // than the rotation's last rounding.
                    if s.method() != "numeric"
                        && !s
                            .project(&y, None)
                            .is_some_and(|(_, z)| z.rotation.angle_to(&y.rotation) < POSE_TOL)
                    {
                        return Err(format!(
                            "solution {k} instance {p:?}: its rotation is not its projection's: {:?}",
                            s.describe()
                        ));
                    }
                }
            }
        }
    }
    let dof_expected = jacobian_dof(dof_at.0, dof_at.1);
    let hit = rep.solutions.iter().find(|s| {
        if s.dof() == 0 {
            near(&s.representative, x)
        } else {
            s.project(x, None).is_some_and(|(_, y)| near(&y, x))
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
                if !near(&y, &z) {
                    return Err("projection is not idempotent".into());
                }
            }
            let Some(dof_expected) = dof_expected else {
                tally.dof_ill_conditioned += 1;
                return Ok(());
            };
            tally.dof_checked += 1;
            if generic && s.dof() != dof_expected {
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
            if std::env::var("PMF_WHY").is_ok() {
                for d in &rep.diagnoses {
                    println!("WHY {:?} {}", d.status, d.reason);
                }
            }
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
        let numeric = tally.borrow().numeric;
        if let Err(e) = check(&pb, &x, &mut tally.borrow_mut(), &mut r) {
            failures
                .borrow_mut()
                .push(format!("seed {seed} n {n} {specs:?}: {e}"));
        }
        if std::env::var("PMF_LIST_INCOMPLETE").is_ok() {
            let rep = solve(&pb).unwrap();
            if !rep.complete {
                let why: Vec<_> = rep
                    .diagnoses
                    .iter()
                    .filter(|d| d.status == Status::NotDecoupled)
                    .map(|d| d.reason.as_str())
                    .collect();
                println!("INCOMPLETE seed {seed} n {n} {specs:?}: {why:?}");
            }
        }
        if std::env::var("PMF_LIST_NUMERIC").is_ok() && tally.borrow().numeric > numeric {
            let rep = solve(&pb).unwrap();
            println!(
                "NUMERIC seed {seed} n {n} {specs:?}: {} solutions, DOF {}",
                rep.solutions.len(),
                rep.dof()
            );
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
    // Answered: X* among the solutions (issue #11 asks 99.5 %; 99.75 % at
    // 20 000 cases).
    assert_answered(&tally, 995, "random sets");
}

/// Asserts that at least `per_mille` of `t`'s cases were answered with X*.
fn assert_answered(t: &Tally, per_mille: usize, what: &str) {
    assert!(
        t.contained * 1000 >= per_mille * t.cases,
        "{what}: {} of {} answered",
        t.contained,
        t.cases
    );
}

/// The random set of `n` constraints of `seed` (specs from the catalogue,
/// mobile elements sometimes shared), its specs, and X*.
fn random_set(seed: u64, n: usize) -> (Problem, Isometry3<f64>, Rng8) {
    let cat = catalogue();
    let mut r = rng(seed);
    let specs: Vec<_> = (0..n).map(|_| cat[r.gen_range(0..cat.len())]).collect();
    let (pb, x) = build(&mut r, &specs, true);
    (pb, x, r)
}

/// Random sets of 2–6 (as [`random_sets_of_two_to_six`]) with every length
/// scaled by 1e-3, 1, 1e2 and 1e4: a similarity keeps every solution, so
/// every scale must be answered as well as unit scale, none wrong.
#[test]
fn random_sets_at_four_scales() {
    let scales = [1e-3, 1.0, 1e2, 1e4];
    let tallies: Vec<_> = scales
        .iter()
        .map(|_| std::cell::RefCell::new(Tally::default()))
        .collect();
    let failures = std::cell::RefCell::new(Vec::new());
    let mut runner = runner(cases_from_env(400) / 4);
    let res = runner.run(&(0u64..u64::MAX, 2usize..=6), |(seed, n)| {
        let (pb, x, _) = random_set(seed, n);
        // PMF_LIST_SCALE_INCOMPLETE: the sets complete at unit scale and
        // not at another.
        let mut complete_at_one = false;
        for (k, &s) in scales.iter().enumerate() {
            let (at, y) = scaled(&pb, &x, s);
            let mut r = rng(seed ^ 0x5ca1e);
            let tally = &mut tallies[k].borrow_mut();
            let before = tally.contained;
            if std::env::var_os("PMF_LIST_SCALE_INCOMPLETE").is_some() {
                let complete = solve(&at).is_ok_and(|rep| rep.complete);
                if s == 1.0 {
                    complete_at_one = complete;
                } else if complete_at_one && !complete {
                    println!("SCALE-INCOMPLETE seed {seed} n {n} scale {s:e}");
                }
            }
            if let Err(e) = check_dof_at(&at, &y, tally, &mut r, true, (&pb, &x)) {
                failures
                    .borrow_mut()
                    .push(format!("seed {seed} n {n} scale {s:e}: {e}"));
            } else if tally.contained == before && std::env::var("PMF_LIST_UNANSWERED").is_ok() {
                println!("UNANSWERED seed {seed} n {n} scale {s:e}");
            }
        }
        Ok(())
    });
    res.unwrap();
    let tallies: Vec<Tally> = tallies.into_iter().map(|t| t.into_inner()).collect();
    let failures = failures.into_inner();
    for (s, t) in scales.iter().zip(&tallies) {
        println!(
            "scale {s:e}: {} cases, {} answered, {} complete, {} not decoupled, {} partial",
            t.cases, t.contained, t.complete, t.not_decoupled, t.partial
        );
    }
    for f in failures.iter().take(10) {
        println!("FAILURE {f}");
    }
    assert!(failures.is_empty(), "{} failures", failures.len());
    // Where the answer is a numeric subspace (a curve without closed form),
    // whether its local charts reach X* depends on where the search started:
    // a few cases either way at every scale.
    for (s, t) in scales.iter().zip(&tallies) {
        assert_answered(t, 990, &format!("scale {s:e}"));
    }
}

/// Consistent sets of 7–12 constraints (X* satisfies them all by
/// construction; most are over-constrained, with redundant constraints).
/// None may be answered wrong; a solve refused for opening more than
/// `MAX_BRANCHES` branches is counted, not failed.
#[test]
fn consistent_sets_of_seven_to_twelve() {
    let tally = std::cell::RefCell::new(Tally::default());
    let (failures, refused) = (std::cell::RefCell::new(Vec::new()), std::cell::Cell::new(0));
    let mut runner = runner(cases_from_env(400) / 4);
    let res = runner.run(&(0u64..u64::MAX, 7usize..=12), |(seed, n)| {
        let (pb, x, mut r) = random_set(seed, n);
        if let Err(pmf::SolveError::TooManyBranches { .. }) = solve(&pb) {
            refused.set(refused.get() + 1);
            return Ok(());
        }
        if let Err(e) = check(&pb, &x, &mut tally.borrow_mut(), &mut r) {
            failures
                .borrow_mut()
                .push(format!("seed {seed} n {n}: {e}"));
        }
        Ok(())
    });
    res.unwrap();
    let (t, failures) = (tally.into_inner(), failures.into_inner());
    println!(
        "sets of 7–12: {} cases ({} refused: too many branches), {} answered, {} complete, {} not decoupled, {} partial",
        t.cases + refused.get(),
        refused.get(),
        t.contained,
        t.complete,
        t.not_decoupled,
        t.partial
    );
    for f in failures.iter().take(10) {
        println!("FAILURE {f}");
    }
    assert!(failures.is_empty(), "{} failures", failures.len());
    assert_answered(&t, 950, "sets of 7–12");
}

/// The configurations users build (point contacts, pins, axes, faces,
/// stops), 40 random instances each: every one must be answered with X*
/// among the solutions.
#[test]
fn practical_configurations() {
    let (_, failures, unanswered) = practical_suite("", |_, pb, _, _| pb);
    assert!(failures.is_empty(), "{} wrong answers", failures.len());
    assert!(unanswered.is_empty(), "{} unanswered", unanswered.len());
}

/// Every practical configuration, `cases_from_env(40)` instances each,
/// each problem passed through `make(rng, problem, X*, seed)` and checked:
/// the tally over all, the wrong answers and the unanswered (printed, up
/// to 20).
fn practical_suite(
    label: &str,
    make: impl Fn(&mut Rng8, Problem, &Isometry3<f64>, u64) -> Problem,
) -> (Tally, Vec<String>, Vec<String>) {
    let (mut unanswered, mut failures) = (Vec::new(), Vec::new());
    let mut total = Tally::default();
    for (k, (name, gen)) in practical::configurations().into_iter().enumerate() {
        let mut tally = Tally::default();
        for seed in 0..cases_from_env(40) as u64 {
            let mut r = rng(100_000 * (k as u64 + 1) + seed);
            let (clean, x) = gen(&mut r);
            let pb = make(&mut r, clean, &x, seed);
            let before = tally.contained;
            if let Err(e) = check(&pb, &x, &mut tally, &mut r) {
                failures.push(format!("{name} seed {seed}: {e}"));
            } else if tally.contained == before {
                let why = solve(&pb)
                    .map(|r| format!("{:?}", r.diagnoses))
                    .unwrap_or_default();
                unanswered.push(format!("{name} seed {seed}: {why}"));
            }
        }
        println!("{name}{label}: {tally:?}");
        total.add(&tally);
    }
    for f in failures.iter().chain(unanswered.iter()).take(20) {
        println!("NOT SOLVED {f}");
    }
    (total, failures, unanswered)
}

/// The practical configurations' redundant twins: one or two extra
/// constraints X* satisfies (redundant where the configuration is rigid),
/// every fixed element moved 1e-11 m as CAD rounding leaves it (far inside
/// the 1e-9 promise). None may be answered wrong, and 99.5 % must be
/// answered with X* among the solutions (the others are honest: a branch
/// left `not_decoupled`).
#[test]
fn practical_configurations_with_redundant_extras() {
    let (total, failures, _) = practical_suite(" (redundant twin)", |r, clean, x, seed| {
        let extra = with_extras(r, &clean, x, 1 + seed as usize % 2);
        rounded(r, &extra, 1e-11)
    });
    println!(
        "redundant twins: {} cases, {} answered, {} complete",
        total.cases, total.contained, total.complete
    );
    assert!(failures.is_empty(), "{} wrong answers", failures.len());
    assert_answered(&total, 995, "redundant twins");
}

/// Instances of [`practical_configurations`] beyond its default count that
/// were answered wrong once, `(configuration, seed)`: each must now be
/// answered with X* among the solutions.
#[test]
fn practical_configurations_once_wrong() {
    // A pinned point and two points on faces (k = 8), a pinned point and
    // two distances (k = 6): two-angle families whose second angle turns
    // fast with the first, where a uniform 64-sample projection stepped
    // over the nearest rotation (3588, 17452, 14441; found at 20 000
    // instances each); and those a first adaptive walk got wrong: a
    // branch whose representative sat at the fold taken for its sibling
    // (6356), a last step a sliver long (12101), the family looping past
    // X* between two close samples (6439).
    let once = [
        (8, 3588),
        (8, 17452),
        (6, 14441),
        (6, 6356),
        (6, 12101),
        (8, 6439),
    ];
    let configs = practical::configurations();
    for (k, seed) in once {
        let (name, gen) = configs[k];
        let mut r = rng(100_000 * (k as u64 + 1) + seed);
        let (pb, x) = gen(&mut r);
        let mut tally = Tally::default();
        check(&pb, &x, &mut tally, &mut r).unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
        assert_eq!(tally.contained, 1, "{name} seed {seed}: X* not answered");
    }
}

/// [`check_with`] at a generic configuration.
fn check(pb: &Problem, x: &Isometry3<f64>, tally: &mut Tally, r: &mut Rng8) -> Result<(), String> {
    check_with(pb, x, tally, r, true)
}

/// Like [`build`], with the near-degenerate values CAD data carries:
/// mobile and fixed directions within 1e-12 … 1e-6 rad of parallel,
/// antiparallel or perpendicular to earlier ones (so angles land near 0,
/// π/2, π), and coordinates scaled by 1e-3 or 1e2.
fn build_degenerate(
    r: &mut Rng8,
    specs: &[(Relation, ElementKind, ElementKind)],
) -> (Problem, Isometry3<f64>) {
    let x = pose(r);
    let mut pb = Problem::default();
    let mut world_dirs: Vec<nalgebra::Vector3<f64>> = Vec::new();
    for &(rel, mk, fk) in specs {
        let reuse = r.gen_bool(0.4);
        let mi = match pb.mobile.iter().position(|e| e.kind() == mk) {
            Some(i) if reuse => i,
            _ => {
                let mut e = element(r, mk);
                // Nearly parallel or perpendicular to an earlier mobile direction.
                let earlier: Vec<_> = pb
                    .mobile
                    .iter()
                    .map(direction_of)
                    .filter(|d| d.norm() > 0.5)
                    .collect();
                if mk != ElementKind::Point && !earlier.is_empty() && r.gen_bool(0.6) {
                    let d = earlier[r.gen_range(0..earlier.len())];
                    e = redirected(&e, near_special(r, &d));
                }
                pb.mobile.push(e);
                pb.mobile.len() - 1
            }
        };
        let mut f0 = element(r, fk);
        if fk != ElementKind::Point && r.gen_bool(0.7) {
            // Near a special angle from the mobile element at X*, or from
            // an earlier fixed direction.
            let md = direction_of(&pb.mobile[mi].transformed(&x));
            let base = if md.norm() > 0.5 && (world_dirs.is_empty() || r.gen_bool(0.5)) {
                md
            } else if !world_dirs.is_empty() {
                world_dirs[r.gen_range(0..world_dirs.len())]
            } else {
                unit(r)
            };
            f0 = redirected(&f0, near_special(r, &base));
        }
        let (f, value, sense, side) = make_satisfied(r, rel, &pb.mobile[mi], f0, &x);
        if fk != ElementKind::Point {
            world_dirs.push(direction_of(&f));
        }
        pb.fixed.push(f);
        let mut c = Constraint::new(rel, mi, pb.fixed.len() - 1, value);
        c.sense = sense;
        c.side = side;
        pb.constraints.push(c);
    }
    let s = [1e-3, 1.0, 1.0, 1e2][r.gen_range(0..4)];
    scaled(&pb, &x, s)
}

/// Random sets of 2–6 with near-degenerate directions and scaled
/// coordinates: no wrong answer (a returned pose off a constraint, or X*
/// missing from a complete answer, such as a satisfiable set called
/// incompatible).
#[test]
fn near_degenerate_sets() {
    let cat = catalogue();
    let tally = std::cell::RefCell::new(Tally::default());
    let failures = std::cell::RefCell::new(Vec::new());
    let mut runner = runner(cases_from_env(400));
    let res = runner.run(&(0u64..u64::MAX, 2usize..=6), |(seed, n)| {
        let mut r = rng(seed ^ 0xDE6E);
        let specs: Vec<_> = (0..n).map(|_| cat[r.gen_range(0..cat.len())]).collect();
        let (pb, x) = build_degenerate(&mut r, &specs);
        if let Err(e) = check_with(&pb, &x, &mut tally.borrow_mut(), &mut r, false) {
            failures
                .borrow_mut()
                .push(format!("seed {seed} n {n} {specs:?}: {e}"));
        }
        Ok(())
    });
    res.unwrap();
    let (tally, failures) = (tally.into_inner(), failures.into_inner());
    println!(
        "near-degenerate sets: {tally:?}; not-decoupled share {:.1} %",
        100.0 * tally.not_decoupled as f64 / tally.cases as f64
    );
    for f in failures.iter().take(80) {
        println!("FAILURE {f}");
    }
    assert!(
        failures.is_empty(),
        "{} wrong answers in {} cases",
        failures.len(),
        tally.cases
    );
}

/// Whether every solution of `a` is in the set `b` describes (a pose of
/// `b`, or one its subspace projects onto itself).
fn covered(a: &pmf::SolveReport, b: &pmf::SolveReport) -> bool {
    a.solutions.iter().all(|s| {
        let x = s.representative;
        b.solutions.iter().any(|t| {
            if t.dof() == 0 {
                same_pose(&t.representative, &x, POSE_TOL)
            } else {
                t.project(&x, None)
                    .is_some_and(|(_, y)| same_pose(&y, &x, POSE_TOL))
            }
        })
    })
}

/// The reference pose only chooses representatives: the same random sets
/// solved with the identity and with a random reference give the same
/// solution sets (same count, each contained in the other).
#[test]
fn the_solution_set_does_not_depend_on_the_reference() {
    let cat = catalogue();
    let mismatches = std::cell::RefCell::new(Vec::new());
    let mut runner = runner(cases_from_env(400));
    let compared = std::cell::Cell::new(0);
    let counts = std::cell::Cell::new(0);
    let res = runner.run(&(0u64..u64::MAX, 2usize..=6), |(seed, n)| {
        let mut r = rng(seed);
        let specs: Vec<_> = (0..n).map(|_| cat[r.gen_range(0..cat.len())]).collect();
        let (pb, _) = build(&mut r, &specs, true);
        let other = pose(&mut r);
        let a = pmf::solve_with(&pb, &pmf::SolveOptions { reference: None }).unwrap();
        let b = pmf::solve_with(
            &pb,
            &pmf::SolveOptions {
                reference: Some(other),
            },
        )
        .unwrap();
        if !(a.complete && b.complete) {
            // A partial answer says so; only complete sets must agree.
            return Ok(());
        }
        compared.set(compared.get() + 1);
        if a.solutions.len() != b.solutions.len() {
            counts.set(counts.get() + 1);
        }
        if a.solutions.len() != b.solutions.len() || !covered(&a, &b) || !covered(&b, &a) {
            mismatches.borrow_mut().push(format!(
                "seed {seed} n {n}: {} vs {} solutions ({:?} / {:?})",
                a.solutions.len(),
                b.solutions.len(),
                a.status,
                b.status
            ));
        }
        Ok(())
    });
    res.unwrap();
    let mismatches = mismatches.into_inner();
    println!(
        "reference independence: {} sets compared, {} differ ({} in the number of solutions)",
        compared.get(),
        mismatches.len(),
        counts.get()
    );
    for m in mismatches.iter().take(10) {
        println!("DIFFERS {m}");
    }
    assert_eq!(
        counts.get(),
        0,
        "the number of solutions depends on the reference"
    );
    // Known limit (issue #10, open): where a subspace's translational piece
    // is nearly tangent, projection resolves the rotation to ~1e-8 rad and
    // the translation moves by up to 1e-3 m, so a few sets (0.3 % at 2000
    // cases) fail the 1e-6 containment test one way. Bounded, not hidden.
    assert!(
        mismatches.len() * 100 <= compared.get(),
        "{} of {} sets differ",
        mismatches.len(),
        compared.get()
    );
}

/// Sets of [`near_degenerate_sets`] beyond its default count that were
/// answered wrong once, `(seed, n)`: none may be now.
#[test]
fn near_degenerate_sets_once_wrong() {
    // A plane exactly parallel to a line and to another plane, and two
    // cylinders on the line the planes leave: the excess residuals saw
    // only the duplicated plane's (zero at every rotation), the search
    // took any rotation for a root, and the set was called incompatible.
    // Two fixed lines 6.8e-9 rad from parallel, a plane at a distance from
    // one and a point at a distance from the other: the cone of the plane's
    // normal, built with the lines taken as parallel, was exact at its
    // representative and missed by up to 1e-6 in a patch of its angles
    // (found at 20 000 cases).
    let once = [
        (2_827_129_842_210_348_627u64, 5usize),
        (14_704_792_005_902_494_908, 3),
    ];
    let cat = catalogue();
    for (seed, n) in once {
        let mut r = rng(seed ^ 0xDE6E);
        let specs: Vec<_> = (0..n).map(|_| cat[r.gen_range(0..cat.len())]).collect();
        let (pb, x) = build_degenerate(&mut r, &specs);
        let mut tally = Tally::default();
        check_with(&pb, &x, &mut tally, &mut r, false)
            .unwrap_or_else(|e| panic!("seed {seed} n {n}: {e}"));
    }
}

/// Wall-clock figures (a measurement, it checks nothing): random consistent
/// sets of 2–6 and of 7–12 constraints, `PMF_ORACLE_CASES` (2000) each,
/// each the mean of 3 solves: median, 90th and 99th percentile, slowest
/// (µs), over every set and over the answers claimed complete. `cargo
/// test --release --test oracle timing -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing() {
    // PMF_SLOW=µs: why the sets slower than that took long.
    let slow: Option<f64> = std::env::var("PMF_SLOW").ok().and_then(|v| v.parse().ok());
    for (lo, hi) in [(2usize, 6usize), (7, 12)] {
        let (mut t, mut certain) = (Vec::new(), Vec::new());
        for seed in 0..cases_from_env(2000) as u64 {
            let n = lo + (seed as usize % (hi - lo + 1));
            let (pb, _, _) = random_set(seed, n);
            let t0 = std::time::Instant::now();
            let mut complete = false;
            for _ in 0..3 {
                complete = std::hint::black_box(solve(&pb).ok()).is_some_and(|r| r.complete);
            }
            let us = t0.elapsed().as_secs_f64() * 1e6 / 3.0;
            t.push(us);
            if complete {
                certain.push(us);
            }
            if slow.is_some_and(|s| us > s) {
                println!("SLOW n {n} seed {seed} {us:.0} µs: complete {complete}");
                for d in solve(&pb).map(|r| r.diagnoses).unwrap_or_default() {
                    println!(
                        "SLOW n {n} seed {seed} {us:.0} µs: {:?} {}",
                        d.status, d.reason
                    );
                }
            }
        }
        for (t, which) in [(&mut t, "sets"), (&mut certain, "complete answers")] {
            t.sort_by(f64::total_cmp);
            let q = |f: f64| t[((t.len() - 1) as f64 * f) as usize];
            println!(
                "{which} of {lo}–{hi}: p50 {:.1} µs, p90 {:.1}, p99 {:.1}, slowest {:.1} ({} sets)",
                q(0.5),
                q(0.9),
                q(0.99),
                q(1.0),
                t.len()
            );
        }
    }
}

/// Replays one random set: `PMF_SEED=… PMF_N=… cargo test --test oracle replay -- --ignored --nocapture`
/// (`PMF_DEGENERATE=1` for one of [`near_degenerate_sets`]; `PMF_PRACTICAL=k`
/// and no `PMF_N` for seed `PMF_SEED` of the k-th (from 0) of
/// [`practical_configurations`]; `PMF_SCAN=1` scans each 1-DOF solution's
/// parameter for its instance nearest X*; `PMF_SV=1` prints the
/// Jacobian's singular values at X*).
#[test]
#[ignore]
fn replay() {
    let seed: u64 = std::env::var("PMF_SEED").unwrap().parse().unwrap();
    let practical: Option<usize> = std::env::var("PMF_PRACTICAL")
        .ok()
        .map(|v| v.parse().unwrap());
    let degenerate = std::env::var("PMF_DEGENERATE").is_ok();
    let (pb, x, mut r) = if let Some(k) = practical {
        let (name, gen) = practical::configurations().swap_remove(k);
        println!("{name} seed {seed}");
        let mut r = rng(100_000 * (k as u64 + 1) + seed);
        let (pb, x) = gen(&mut r);
        // PMF_TWIN: its redundant twin, as `practical_configurations_with_redundant_extras`.
        let pb = if std::env::var("PMF_TWIN").is_ok() {
            let extra = with_extras(&mut r, &pb, &x, 1 + seed as usize % 2);
            rounded(&mut r, &extra, 1e-11)
        } else {
            pb
        };
        (pb, x, r)
    } else {
        let n: usize = std::env::var("PMF_N").unwrap().parse().unwrap();
        let cat = catalogue();
        let mut r = rng(if degenerate { seed ^ 0xDE6E } else { seed });
        let specs: Vec<_> = (0..n).map(|_| cat[r.gen_range(0..cat.len())]).collect();
        let (pb, x) = if degenerate {
            build_degenerate(&mut r, &specs)
        } else {
            build(&mut r, &specs, true)
        };
        (pb, x, r)
    };
    let (pb, x) = match std::env::var("PMF_SCALE").ok().and_then(|v| v.parse().ok()) {
        Some(s) => scaled(&pb, &x, s),
        None => (pb, x),
    };
    println!("{pb:#?}\nX* = {x:?}");
    for c in &pb.constraints {
        println!("residual at X*: {:e}", residual(&pb, c, &x));
    }
    let rep = solve(&pb).unwrap();
    // PMF_REPS=N: solve N times more, timed (for a profiler).
    if let Some(reps) = std::env::var("PMF_REPS")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    {
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            std::hint::black_box(solve(&pb).ok());
        }
        println!(
            "{:.1} µs a solve",
            t0.elapsed().as_secs_f64() * 1e6 / f64::from(reps)
        );
    }
    if std::env::var("PMF_OTHER_REFERENCE").is_ok() {
        let other = pose(&mut r);
        let b = pmf::solve_with(
            &pb,
            &pmf::SolveOptions {
                reference: Some(other),
            },
        )
        .unwrap();
        for s in &b.solutions {
            println!("WITH OTHER REFERENCE: {:?} dof {}", s.describe(), s.dof());
        }
        for (i, s) in rep.solutions.iter().enumerate() {
            for (j, t) in b.solutions.iter().enumerate() {
                let y = t.project(&s.representative, None).map(|(_, y)| y);
                println!(
                    "a{i} in b{j}: {:?}",
                    y.map(|y| (
                        (y.translation.vector - s.representative.translation.vector).norm(),
                        y.rotation.angle_to(&s.representative.rotation)
                    ))
                );
            }
        }
    }
    println!("{:?} {:?}", rep.status, rep.diagnoses);
    for s in &rep.solutions {
        println!(
            "{:?} dof {} rep {:?}",
            s.describe(),
            s.dof(),
            s.representative
        );
        if std::env::var("PMF_SCAN").is_ok() && s.dof() == 1 {
            let mut best = (f64::INFINITY, 0.0);
            let mut valid = 0;
            for k in 0..200000 {
                let phi = -7.0 + 14.0 * k as f64 / 200000.0;
                if let Some(y) = s.instance(&[phi]) {
                    valid += 1;
                    let d = y.rotation.angle_to(&x.rotation);
                    if d < best.0 {
                        best = (d, phi);
                    }
                }
            }
            println!(
                "  SCAN best dR {:e} at φ {} ({} valid of 200000)",
                best.0, best.1, valid
            );
            let r = x.rotation.to_rotation_matrix();
            let rp = s.rotation.project(&r, None);
            println!(
                "  rotation.project {:?}",
                rp.map(|(p, y)| (p, y.angle_to(&r)))
            );
        }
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
/// (`PMF_WHY=1` prints the diagnoses of the sets left not decoupled,
/// `PMF_WHY_INCOMPLETE=1` those of every answer not claimed complete,
/// `PMF_LIST_NUMERIC=1` the random sets the numeric stage contributed to.)
fn cases_from_env(default: u32) -> u32 {
    std::env::var("PMF_ORACLE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
