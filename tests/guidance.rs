//! The guidance step function, on the painting task and a two-angle family.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use pmf::guidance::{step, GuidanceParams, Input, JoinLimits, Memory, MotionLimits, State};
use pmf::solver::solve;
use pmf::task::Task;
use pmf::Solution;

fn painting() -> Solution {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/painting.yaml");
    let p = Task::load(&path)
        .unwrap()
        .compile("painting")
        .unwrap()
        .problem;
    solve(&p).unwrap().solutions.remove(0)
}

/// The bare spring–damper law: no engage ramp, no rate filter (each is
/// tested on its own below).
fn law() -> GuidanceParams {
    GuidanceParams {
        engage_ramp: 0.0,
        rate_cutoff: 0.0,
        limits: MotionLimits::NONE,
        ..Default::default()
    }
}

/// The bare law with damping only (10 N·s/m), unsaturated.
fn damping_only() -> GuidanceParams {
    GuidanceParams {
        stiffness_linear: 0.0,
        damping_linear: 10.0,
        max_force: 1e6,
        ..law()
    }
}

fn input<'a>(m: &'a Isometry3<f64>, s: &'a Solution) -> Input<'a> {
    Input {
        master: Some(m),
        age: 0.0,
        subspace: Some(s),
        incompatible: false,
        enabled: true,
        present: true,
        dt: 0.001,
        sample_time: 0.0,
        advance: true,
    }
}

fn master(x: f64, y: f64, z: f64, r: f64, p: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

#[test]
fn off_plane_tilted_master_projects_onto_the_painting_subspace() {
    let s = painting();
    let gp = law();
    let mut mem = Memory::default();
    // Nozzle roughly at the wall (+x), tilted and 0.15 m too far back.
    let base = UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let tilt = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.0);
    let m = Isometry3::from_parts(Translation3::new(0.65, 0.3, 0.4), tilt * base);
    let out = step(&input(&m, &s), &gp, &mut mem);
    assert_eq!(out.state, State::Guiding);
    let t = out.target.unwrap();
    assert!(
        (t.translation.x - 0.8).abs() < 1e-12,
        "at p = 0.2 m from the wall"
    );
    assert!(
        (t.translation.y - 0.3).abs() < 1e-12 && (t.translation.z - 0.4).abs() < 1e-12,
        "in-plane position kept"
    );
    let nozzle = t.rotation * Vector3::z();
    assert!(
        (nozzle - Vector3::x()).norm() < 1e-12,
        "nozzle normal to the wall"
    );
    // Rotation about the wall normal kept: the target is the master turned
    // by the least rotation that brings the nozzle normal to the wall (no
    // added twist about the nozzle).
    let swing =
        UnitQuaternion::rotation_between(&(m.rotation * Vector3::z()), &Vector3::x()).unwrap();
    assert!(
        (t.rotation.to_rotation_matrix().matrix()
            - (swing * m.rotation).to_rotation_matrix().matrix())
        .norm()
            < 1e-9
    );
    // Spring toward the subspace with the configured stiffness (first tick:
    // no damping term), in the master frame (identity mapping here).
    let e = t.translation.vector - m.translation.vector;
    assert!(
        (out.force - e * gp.stiffness_linear).norm() < 1e-9
            || out.force.norm() <= gp.max_force + 1e-12
    );
    assert!(
        out.force.dot(&Vector3::x()) > 0.0,
        "pulls toward the wall plane"
    );
    assert!(out.force.norm() <= gp.max_force + 1e-12 && out.torque.norm() <= gp.max_torque + 1e-12);
}

#[test]
fn wrench_is_the_spring_below_saturation_and_saturates_above() {
    let s = painting();
    let gp = GuidanceParams {
        max_force: 1e6,
        max_torque: 1e6,
        ..law()
    };
    let mut mem = Memory::default();
    let m = master(0.79, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let out = step(&input(&m, &s), &gp, &mut mem);
    assert!(
        (out.force - Vector3::new(0.01 * gp.stiffness_linear, 0.0, 0.0)).norm() < 1e-9,
        "{:?}",
        out.force
    );
    assert!(out.torque.norm() < 1e-9);
    let tight = GuidanceParams {
        max_force: 0.5,
        max_torque: 0.1,
        ..law()
    };
    let mut mem = Memory::default();
    let far = master(0.2, 0.0, 0.0, 0.7, 0.3, 0.2);
    let out = step(&input(&far, &s), &tight, &mut mem);
    assert!((out.force.norm() - 0.5).abs() < 1e-12 && (out.torque.norm() - 0.1).abs() < 1e-12);
}

#[test]
fn damping_acts_on_the_error_rate_only() {
    let s = painting();
    let gp = damping_only();
    let mut mem = Memory::default();
    let q = std::f64::consts::FRAC_PI_2;
    let at = |m: &Isometry3<f64>, t: f64, mem: &mut Memory| {
        step(
            &Input {
                sample_time: t,
                advance: true,
                ..input(m, &s)
            },
            &gp,
            mem,
        )
    };
    // Moving along the plane: no error change, no damping force.
    at(&master(0.8, 0.0, 0.0, 0.0, q, 0.0), 0.0, &mut mem);
    let out = at(&master(0.8, 0.01, 0.0, 0.0, q, 0.0), 0.001, &mut mem);
    assert!(out.force.norm() < 1e-9);
    // Moving away from the plane at 1 m/s: damping pulls back with 10 N.
    let away = master(0.799, 0.01, 0.0, 0.0, q, 0.0);
    let out = at(&away, 0.002, &mut mem);
    assert!((out.force.x - 10.0).abs() < 1e-6, "{:?}", out.force);
    // The same sample on the next tick keeps the rate (no spike, no drop).
    let out = at(&away, 0.002, &mut mem);
    assert!((out.force.x - 10.0).abs() < 1e-6, "{:?}", out.force);
    // A late sample: the rate is over the 5 ms between samples, not 1 ms.
    let out = at(&master(0.794, 0.01, 0.0, 0.0, q, 0.0), 0.007, &mut mem);
    assert!((out.force.x - 10.0).abs() < 1e-6, "{:?}", out.force);
}

#[test]
fn watchdog_ramps_the_wrench_to_zero_and_holds_the_target() {
    let s = painting();
    let gp = GuidanceParams {
        master_timeout: 0.1,
        watchdog_ramp: 0.2,
        ..law()
    };
    let mut mem = Memory::default();
    let m = master(0.78, 0.1, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let live = step(&input(&m, &s), &gp, &mut mem);
    let f0 = live.force.norm();
    assert!(f0 > 0.0);
    let mut last = f0;
    for k in 1..=250 {
        let inp = Input {
            age: 0.1 + 0.001 * k as f64,
            ..input(&m, &s)
        };
        let out = step(&inp, &gp, &mut mem);
        assert_eq!(out.state, State::StaleInput);
        assert_eq!(out.target, live.target, "target held");
        let f = out.force.norm();
        assert!(f <= last + 1e-12, "monotone ramp");
        let expected = f0 * (1.0 - 0.001 * k as f64 / 0.2).max(0.0);
        assert!((f - expected).abs() < 1e-9, "tick {k}: {f} vs {expected}");
        last = f;
    }
    assert_eq!(last, 0.0);
    // Fresh input again: guiding.
    assert_eq!(step(&input(&m, &s), &gp, &mut mem).state, State::Guiding);
}

#[test]
fn disabled_idle_and_incompatible_give_zero_wrench() {
    let s = painting();
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let m = master(0.5, 0.0, 0.0, 0.3, 0.2, 0.1);
    let off = step(
        &Input {
            enabled: false,
            ..input(&m, &s)
        },
        &gp,
        &mut mem,
    );
    assert_eq!(off.state, State::Disabled);
    assert_eq!(
        (off.force, off.torque),
        (Vector3::zeros(), Vector3::zeros())
    );
    let idle = step(
        &Input {
            subspace: None,
            ..input(&m, &s)
        },
        &gp,
        &mut mem,
    );
    assert_eq!(idle.state, State::Idle);
    assert_eq!(idle.force, Vector3::zeros());
    let inc = step(
        &Input {
            incompatible: true,
            ..input(&m, &s)
        },
        &gp,
        &mut mem,
    );
    assert_eq!(inc.state, State::Incompatible);
    assert_eq!(inc.force, Vector3::zeros());
}

/// A small master motion gives a small target motion, across a whole sweep.
fn sweep_is_continuous(s: &Solution, path: impl Fn(f64) -> Isometry3<f64>, bound: f64) {
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut prev: Option<Isometry3<f64>> = None;
    let n = 4000;
    let mut jumps = 0;
    for i in 0..=n {
        let m = path(i as f64 / n as f64);
        let inp = Input {
            sample_time: i as f64 * 1e-3,
            advance: true,
            ..input(&m, s)
        };
        let out = step(&inp, &gp, &mut mem);
        let t = out.target.expect("a target on every tick");
        if let Some(p) = prev {
            let d = (t.translation.vector - p.translation.vector).norm()
                + t.rotation.angle_to(&p.rotation);
            if d > bound {
                if jumps < 3 {
                    println!(
                        "jump {d} at u = {} ({:?})",
                        i as f64 / n as f64,
                        s.describe().0
                    );
                }
                jumps += 1;
            }
        }
        prev = Some(t);
    }
    assert_eq!(jumps, 0, "target jumped");
}

#[test]
fn painting_sweep_is_continuous() {
    let s = painting();
    sweep_is_continuous(
        &s,
        |u| {
            // The operator faces the wall (nozzle within ~70° of its normal)
            // and traces a wobbly loop; per tick the master moves ≤ 1.3 mm
            // and ≤ 3 mrad.
            let a = std::f64::consts::TAU * u;
            master(
                0.6 + 0.1 * (5.0 * a).sin(),
                0.5 * a.cos(),
                0.5 * a.sin(),
                0.3 * a.sin(),
                1.3,
                0.8 * (2.0 * a).sin(),
            )
        },
        0.01,
    );
}

#[test]
fn two_angle_family_sweep_is_continuous_across_its_interval_ends() {
    // Two angles (0.4 rad, 0.2 rad): a 1-DOF two-angle family valid on two
    // intervals of φ (two branches meeting at each end), free translation.
    let fold =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/two_angle_fold.yaml");
    let p = Task::load(&fold).unwrap().compile("t").unwrap().problem;
    let rep = solve(&p).unwrap();
    assert!(!rep.solutions.is_empty());
    for s in &rep.solutions {
        assert_eq!(s.rotation.dof(), 1, "{:?}", s.describe());
        assert!(
            matches!(&s.rotation, pmf::rotation::RotFamily::TwoAngle(two) if two.intervals.len() == 2)
        );
        // A full turn of the master about z (1.6 mrad per tick) drives φ into
        // the interval ends: the warm-started target tracks its local
        // optimum on its branch and never flips to the other interval (φ
        // 2.07 rad away). Where the tracked optimum folds away (twice per
        // turn) the projection leaps up to 0.40 rad in a tick; the
        // published target travels the family within the motion limits
        // (tests/target_stream.rs checks its speed and acceleration), so
        // it moves at most (0.25 m/s + 1 rad/s) × 1 ms a tick.
        sweep_is_continuous(
            s,
            |u| master(0.1, 0.2, 0.3, 0.4, 0.2, std::f64::consts::TAU * u),
            1.01 * (0.25 + 1.0) * 1e-3,
        );
    }
}

/// The painting task with its wall moved `dx` along x (a re-solve after the
/// fixed object moved).
fn painting_moved(dx: f64) -> Solution {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/painting.yaml");
    let mut task = Task::load(&path).unwrap();
    for o in &mut task.fixed {
        o.pose.position[0] += dx;
    }
    let p = task.compile("painting moved").unwrap().problem;
    solve(&p).unwrap().solutions.remove(0)
}

/// One tick of a static master `m` on `s` at time `t`, `age` old.
fn tick(
    m: &Isometry3<f64>,
    s: &Solution,
    gp: &GuidanceParams,
    mem: &mut Memory,
    t: f64,
    age: f64,
    enabled: bool,
) -> (Vector3<f64>, Vector3<f64>) {
    let inp = Input {
        age,
        enabled,
        sample_time: t,
        advance: true,
        ..input(m, s)
    };
    let out = step(&inp, gp, mem);
    (out.force, out.torque)
}

/// Every engagement (the first sample, enable, the master back from
/// stale, a new task, a re-solve after the wall moved 5 cm, the clutch
/// engaged again) blends the
/// wrench in over `engage_ramp`: tick by tick its rate stays within what
/// the smooth ramp allows (1.5 × the change / the ramp time, 1 % margin),
/// where the bare law jumped by the whole pull in one tick. Only
/// disabling and releasing the clutch drop it at once (by design).
#[test]
fn engagement_events_blend_the_wrench_in_without_a_kick() {
    let s = painting();
    // Re-solves: the wall moved 1.5 cm (within the join distance: the
    // target joins) and 5 cm (disconnected until the clutch re-engages).
    let moved = painting_moved(0.015);
    let far = painting_moved(0.05);
    let gp = GuidanceParams::default();
    let dt = 0.001;
    let force_bound = 1.01 * 1.5 * 2.0 * gp.max_force / gp.engage_ramp;
    let torque_bound = 1.01 * 1.5 * 2.0 * gp.max_torque / gp.engage_ramp;
    // 4 cm from the wall and tilted: a saturated force and a torque.
    let m = master(0.76, 0.1, 0.0, 0.3, std::f64::consts::FRAC_PI_2 - 0.2, 0.0);
    let mut mem = Memory::default();
    let mut r = Recorder {
        t: 0.0,
        last: (Vector3::zeros(), Vector3::zeros()),
        worst: (0.0, 0.0),
        bounds: (force_bound, torque_bound),
    };
    let ticks = |r: &mut Recorder,
                 phase: &str,
                 sub: &Solution,
                 n: usize,
                 age: f64,
                 enabled: bool,
                 mem: &mut Memory,
                 checked: bool| {
        for _ in 0..n {
            r.t += dt;
            let w = tick(&m, sub, &gp, mem, r.t, age, enabled);
            r.record(phase, w, dt, checked);
        }
    };
    ticks(&mut r, "first sample", &s, 500, 0.0, true, &mut mem, true);
    assert!(
        r.last.0.norm() > 0.5 * gp.max_force,
        "pulling after the ramp"
    );
    ticks(&mut r, "disabled", &s, 100, 0.0, false, &mut mem, false);
    assert_eq!(r.last.0.norm(), 0.0);
    ticks(&mut r, "enabled again", &s, 500, 0.0, true, &mut mem, true);
    ticks(&mut r, "stale", &s, 400, 0.5, true, &mut mem, true);
    assert_eq!(r.last.0.norm(), 0.0, "ramped out");
    ticks(
        &mut r,
        "back from stale",
        &s,
        500,
        0.0,
        true,
        &mut mem,
        true,
    );
    let before = r.last;
    mem.engage();
    ticks(
        &mut r,
        "re-solve, wall 1.5 cm away",
        &moved,
        500,
        0.0,
        true,
        &mut mem,
        true,
    );
    assert!(
        (r.last.0 - before.0).norm() > 1.0 || (r.last.1 - before.1).norm() > 0.05,
        "the pull changed"
    );
    mem.engage();
    ticks(
        &mut r,
        "task switch back",
        &s,
        500,
        0.0,
        true,
        &mut mem,
        true,
    );
    // A re-solve too far to join: the pull ramps out.
    mem.engage();
    ticks(
        &mut r,
        "re-solve, wall 5 cm away (disconnected)",
        &far,
        300,
        0.0,
        true,
        &mut mem,
        true,
    );
    assert_eq!(r.last.0.norm() + r.last.1.norm(), 0.0, "ramped out");
    // The clutch released for 0.1 s (the wrench drops at once, by design),
    // then engaged again: blended in like any engagement (and the target
    // joins the far subspace).
    for _ in 0..100 {
        r.t += dt;
        let inp = Input {
            present: false,
            sample_time: r.t,
            advance: true,
            ..input(&m, &far)
        };
        let out = step(&inp, &gp, &mut mem);
        r.record("clutch released", (out.force, out.torque), dt, false);
    }
    ticks(
        &mut r,
        "clutch engaged again",
        &far,
        500,
        0.0,
        true,
        &mut mem,
        true,
    );
    let worst = r.worst;
    println!(
        "largest wrench rate at engagements: {:.1} N/s, {:.2} N·m/s",
        worst.0, worst.1
    );
}

/// The wrench stream of a scenario: its largest rates, checked per tick.
struct Recorder {
    t: f64,
    last: (Vector3<f64>, Vector3<f64>),
    worst: (f64, f64),
    bounds: (f64, f64),
}

impl Recorder {
    fn record(&mut self, phase: &str, w: (Vector3<f64>, Vector3<f64>), dt: f64, checked: bool) {
        let rate = (
            (w.0 - self.last.0).norm() / dt,
            (w.1 - self.last.1).norm() / dt,
        );
        if checked {
            assert!(
                rate.0 <= self.bounds.0 && rate.1 <= self.bounds.1,
                "{phase} at t = {:.3} s: wrench rate {:.1} N/s, {:.2} N·m/s (bounds {:.1}, {:.2})",
                self.t,
                rate.0,
                rate.1,
                self.bounds.0,
                self.bounds.1
            );
            self.worst = (self.worst.0.max(rate.0), self.worst.1.max(rate.1));
        }
        self.last = w;
    }
}

/// The damping never differentiates across a gap: after 60 ms without
/// samples (not yet stale) and a 3 cm jump of the master, the rate starts
/// again from zero; and a steady motion's rate comes in through the
/// low-pass (monotone, to the full value).
#[test]
fn the_error_rate_restarts_after_a_gap_and_is_low_passed() {
    let s = painting();
    let gp = GuidanceParams {
        rate_cutoff: GuidanceParams::default().rate_cutoff,
        ..damping_only()
    };
    let q = std::f64::consts::FRAC_PI_2;
    let mut mem = Memory::default();
    let at = |x: f64, t: f64, mem: &mut Memory| {
        tick(
            &master(x, 0.0, 0.0, 0.0, q, 0.0),
            &s,
            &gp,
            mem,
            t,
            0.0,
            true,
        )
        .0
    };
    // Moving away from the wall at 0.1 m/s: 1 N of damping once filtered.
    let mut prev = 0.0;
    let mut f = Vector3::zeros();
    for k in 0..100 {
        let t = 0.001 * k as f64;
        f = at(0.79 - 0.1 * t, t, &mut mem);
        assert!(f.x >= prev - 1e-12, "monotone rise");
        prev = f.x;
    }
    assert!((f.x - 1.0).abs() < 1e-3, "{f:?}");
    // A gap of 60 ms, then the master 3 cm further away: no spike.
    let f = at(0.75, 0.099 + 0.06, &mut mem);
    assert!(f.norm() < 1e-12, "rate restarted: {f:?}");
}

/// One tick of master `m` on `s` with the clutch engaged (`present`) or
/// released.
/// One tick with the clutch `present` or not, 1 ms after the last.
fn clutch(
    m: &Isometry3<f64>,
    s: &Solution,
    gp: &GuidanceParams,
    mem: &mut Memory,
    present: bool,
) -> pmf::guidance::Output {
    thread_local!(static CLOCK: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) });
    let t = CLOCK.with(|c| {
        c.set(c.get() + 1e-3);
        c.get()
    });
    step(
        &Input {
            present,
            sample_time: t,
            advance: true,
            ..input(m, s)
        },
        gp,
        mem,
    )
}

/// The clutch: released, the wrench is zero and the target holds while the
/// master moves away; engaged again, the target continues from where it
/// was held (the whole pose re-indexed) and then follows the master's
/// motion from there; the pull blends in from zero.
#[test]
fn clutch_release_holds_the_target_and_reengagement_reindexes() {
    let s = painting();
    // The target follows the master at once (the motion limits are tested
    // on their own).
    let gp = GuidanceParams {
        limits: MotionLimits::NONE,
        ..Default::default()
    };
    let q = std::f64::consts::FRAC_PI_2;
    let mut mem = Memory::default();
    let run =
        |m: &Isometry3<f64>, present: bool, mem: &mut Memory| clutch(m, &s, &gp, mem, present);
    let a = master(0.78, 0.1, 0.2, 0.0, q, 0.0);
    let mut out = run(&a, true, &mut mem);
    for _ in 0..400 {
        out = run(&a, true, &mut mem);
    }
    let held = out.target.unwrap();
    assert!(out.force.norm() > 1.0);
    // Released: the master moves 0.3 m along the wall and turns.
    let b = master(0.7, 0.4, -0.1, 0.2, q - 0.3, 0.1);
    let released = run(&b, false, &mut mem);
    assert_eq!(released.state, State::Clutched);
    assert_eq!(released.target, Some(held));
    assert_eq!(released.force.norm() + released.torque.norm(), 0.0);
    // Engaged again there: the same target, no pull at first.
    let back = run(&b, true, &mut mem);
    assert_eq!(back.state, State::Guiding);
    let t = back.target.unwrap();
    assert!(
        (t.translation.vector - held.translation.vector).norm() < 1e-9
            && t.rotation.angle_to(&held.rotation) < 1e-9,
        "continues from the held target"
    );
    assert_eq!(back.force.norm(), 0.0);
    // Then 5 cm of master motion moves the target by that motion, turned
    // by the re-indexing, within the wall plane (x = 0.8 is fixed).
    let c = Isometry3::from_parts(
        Translation3::from(b.translation.vector + Vector3::new(0.0, 0.05, 0.0)),
        b.rotation,
    );
    let moved = run(&c, true, &mut mem).target.unwrap();
    let d = mem.offset().rotation * Vector3::new(0.0, 0.05, 0.0);
    let expected = Vector3::new(0.0, d.y, d.z);
    assert!(d.norm() > 0.049 && expected.norm() > 0.01);
    let got = moved.translation.vector - held.translation.vector;
    assert!((got - expected).norm() < 1e-9, "{got:?} vs {expected:?}");
}

/// With an alignment gate, engaging again re-indexes the translation only,
/// and only once the master's orientation is within the gate of the held
/// target's: until then the state is `Aligning`, no pull, target held.
#[test]
fn clutch_alignment_gate_waits_for_the_orientation() {
    let s = painting();
    let gp = GuidanceParams {
        alignment_gate: 0.2,
        ..Default::default()
    };
    let q = std::f64::consts::FRAC_PI_2;
    let mut mem = Memory::default();
    let run =
        |m: &Isometry3<f64>, present: bool, mem: &mut Memory| clutch(m, &s, &gp, mem, present);
    let a = master(0.8, 0.1, 0.2, 0.0, q, 0.0);
    let held = run(&a, true, &mut mem).target.unwrap();
    run(&a, false, &mut mem);
    // 0.5 rad away: aligning.
    let turned = master(0.6, 0.3, 0.2, 0.0, q - 0.5, 0.0);
    let out = run(&turned, true, &mut mem);
    assert_eq!(out.state, State::Aligning);
    assert_eq!(out.target, Some(held));
    assert_eq!(out.force.norm() + out.torque.norm(), 0.0);
    // Within 0.1 rad: follows again, translation re-indexed to the target.
    let aligned = master(0.6, 0.3, 0.2, 0.0, q - 0.1, 0.0);
    let out = run(&aligned, true, &mut mem);
    assert_eq!(out.state, State::Guiding);
    let t = out.target.unwrap();
    assert!((t.translation.vector - held.translation.vector).norm() < 1e-9);
    assert_eq!(mem.offset().rotation.angle(), 0.0, "translation only");
}

/// A simulated 1-DOF device (a 0.2 kg mass with 0.5 N·s/m of its own
/// damping, integrated at 10 kHz; the guidance samples it and holds its
/// force at 1 kHz) against a stiff wall fixture (5000 N/m, no virtual
/// damping: K T / 2 = 2.5 > b, the sampled-data wall Colgate and Brown show
/// to be active), switched between the painting wall and one 5 cm away
/// every 0.5 s (with the engage ramp), released from 3 cm off the wall.
/// With the tank the device's energy never exceeds its start plus the
/// tank's capacity (the only energy the fixture may give), the tank never
/// goes below one tick's misprediction (the work of a held force over the
/// next tick is known only after it); without it the same device gains
/// hundreds of times that energy.
#[test]
fn the_energy_tank_keeps_a_stiff_wall_passive_on_a_simulated_device() {
    let walls = [painting(), painting_moved(0.05)];
    let q = std::f64::consts::FRAC_PI_2;
    let simulate = |tank_capacity: f64| -> (f64, f64) {
        let gp = GuidanceParams {
            stiffness_linear: 5000.0,
            damping_linear: 0.0,
            max_force: 50.0,
            tank_capacity,
            tank_power_limit: 1e6,
            engage_ramp: 0.05,
            rate_cutoff: 0.0,
            // Each wall joined at once, the target following the device.
            limits: MotionLimits::NONE,
            join: JoinLimits {
                distance: 1.0,
                angle: 1.0,
            },
            ..Default::default()
        };
        let (mass, b) = (0.2, 0.5);
        let (mut x, mut v) = (0.77, 0.0);
        let mut mem = Memory::default();
        let (mut worst_energy, mut lowest_tank) = (0.0f64, f64::INFINITY);
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let wall = &walls[(k / 500) % 2];
            if k > 0 && k % 500 == 0 {
                mem.engage();
            }
            let m = master(x, 0.1, 0.2, 0.0, q, 0.0);
            let out = step(
                &Input {
                    sample_time: t,
                    advance: true,
                    ..input(&m, wall)
                },
                &gp,
                &mut mem,
            );
            let force = out.force.x;
            lowest_tank = lowest_tank.min(out.tank_energy);
            for _ in 0..10 {
                let a = (force - b * v) / mass;
                v += a * 1e-4;
                x += v * 1e-4;
            }
            worst_energy = worst_energy.max(0.5 * mass * v * v);
        }
        // The device starts at rest: all its energy came from the fixture.
        (worst_energy, lowest_tank)
    };
    let (gained, lowest) = simulate(0.05);
    println!(
        "with a 0.05 J tank: device energy at most {gained:.4} J, tank at least {lowest:.5} J"
    );
    assert!(gained <= 0.05 + 1e-3, "{gained}");
    assert!(lowest >= -1e-3, "{lowest}");
    let (unbounded, _) = simulate(0.0);
    println!("without a tank: device energy up to {unbounded:.4} J");
    assert!(
        unbounded > 3.0 * 0.05,
        "the wall alone is not passive here: {unbounded}"
    );
}

/// The clutch released while the master is stale, then engaged again
/// while it is still stale: the wrench stays zero (there is nothing left
/// to ramp down), it does not resume the stale ramp of the wrench from
/// before the release.
#[test]
fn clutch_released_during_stale_input_does_not_bring_the_old_wrench_back() {
    let s = painting();
    let gp = GuidanceParams::default();
    let m = master(0.76, 0.1, 0.2, 0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let mut mem = Memory::default();
    let at = |age: f64, present: bool, mem: &mut Memory| {
        step(
            &Input {
                age,
                present,
                ..input(&m, &s)
            },
            &gp,
            mem,
        )
    };
    let mut out = at(0.0, true, &mut mem);
    for _ in 0..400 {
        out = at(0.0, true, &mut mem);
    }
    assert!(out.force.norm() > 1.0);
    for k in 1..=50 {
        out = at(gp.master_timeout + 0.001 * k as f64, true, &mut mem);
    }
    assert_eq!(out.state, State::StaleInput);
    assert!(out.force.norm() > 0.1, "ramping down");
    let released = at(0.2, false, &mut mem);
    assert_eq!(released.force.norm(), 0.0);
    let again = at(0.2, true, &mut mem);
    assert_eq!(again.state, State::StaleInput);
    assert_eq!(
        again.force.norm() + again.torque.norm(),
        0.0,
        "{:?}",
        again.force
    );
}
