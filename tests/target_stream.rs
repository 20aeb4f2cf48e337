//! The published target stream (issue #16): tick by tick, its speed and
//! acceleration stay within the motion limits (1 % margin), and every
//! target satisfies the task it is published for (independent residuals of
//! `common`), across a fold of a two-angle family, fixed-object steps (one
//! joined, one disconnected until the clutch re-engages) and task switches.

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use pmf::guidance::{step, GuidanceParams, Input, Memory, MotionLimits, Output, Pacer, State};
use pmf::task::Task;
use pmf::{solve, Problem, Solution};
use std::f64::consts::{FRAC_PI_2, TAU};
use std::path::Path;

/// A tick is 1 ms.
const DT: f64 = 1e-3;

/// Residual below which a target satisfies a task (m, rad).
const ON_TASK: f64 = 1e-9;

fn master(x: f64, y: f64, z: f64, r: f64, p: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn load(name: &str) -> Task {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("config/tasks/{name}.yaml"));
    Task::load(&path).unwrap()
}

/// A task's problem and its first solution.
fn solved(task: &Task) -> (Problem, Solution) {
    let problem = task.compile("t").unwrap().problem;
    let s = solve(&problem).unwrap().solutions.remove(0);
    (problem, s)
}

/// The painting task with its wall moved `dx` along x and turned `yaw`
/// about the vertical.
fn painting_moved(dx: f64, yaw: f64) -> (Problem, Solution) {
    let mut task = load("painting");
    for o in &mut task.fixed {
        o.pose.position[0] += dx;
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw)
            * UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                o.pose.orientation[3],
                o.pose.orientation[0],
                o.pose.orientation[1],
                o.pose.orientation[2],
            ));
        o.pose.orientation = [q.i, q.j, q.k, q.w];
    }
    solved(&task)
}

/// The published stream, checked as it comes, on its grid: one target per
/// advancing step (`DT` apart), the way a robot that takes one target per
/// cycle sees it and the way libfranka checks a Cartesian pose command:
/// speed, acceleration and jerk as norms of finite differences, the
/// rotation through the angle-axis of successive orientations. The
/// largest of each (linear, then angular).
struct Checker {
    limits: MotionLimits,
    last: Option<Isometry3<f64>>,
    velocity: Option<(Vector3<f64>, Vector3<f64>)>,
    accel: Option<(Vector3<f64>, Vector3<f64>)>,
    worst: [f64; 6],
}

impl Checker {
    fn new(limits: MotionLimits) -> Self {
        Checker {
            limits,
            last: None,
            velocity: None,
            accel: None,
            worst: [0.0; 6],
        }
    }

    /// A step's output; `advanced`: the stream advanced at it (a new grid
    /// sample), else the target must be the last one.
    fn record(&mut self, out: &Output, advanced: bool, what: &str) {
        let Some(x) = out.target else {
            // No target published: the arm holds the last one, at rest.
            self.last = None;
            return;
        };
        let Some(x0) = self.last else {
            self.last = Some(x);
            self.velocity = None;
            self.accel = None;
            return;
        };
        if !advanced {
            assert!(
                (x.translation.vector - x0.translation.vector).norm() < 1e-12
                    && x.rotation.angle_to(&x0.rotation) < 1e-12,
                "{what}: the target moved without the stream advancing"
            );
            return;
        }
        let h = DT;
        let v = (x.translation.vector - x0.translation.vector) / h;
        let w = (x.rotation * x0.rotation.inverse()).scaled_axis() / h;
        let (v0, w0) = self
            .velocity
            .unwrap_or((Vector3::zeros(), Vector3::zeros()));
        let (a, b) = ((v - v0) / h, (w - w0) / h);
        let (a0, b0) = self.accel.unwrap_or((Vector3::zeros(), Vector3::zeros()));
        let now = [
            v.norm(),
            w.norm(),
            a.norm(),
            b.norm(),
            (a - a0).norm() / h,
            (b - b0).norm() / h,
        ];
        let l = &self.limits;
        let bounds = [
            l.linear_speed,
            l.angular_speed,
            l.linear_accel,
            l.angular_accel,
            l.linear_jerk,
            l.angular_jerk,
        ];
        let names = [
            "speed",
            "angular speed",
            "acceleration",
            "angular acceleration",
            "jerk",
            "angular jerk",
        ];
        for k in 0..6 {
            assert!(
                now[k] <= 1.01 * bounds[k],
                "{what}: {} {:.4} over the limit {}",
                names[k],
                now[k],
                bounds[k]
            );
            self.worst[k] = self.worst[k].max(now[k]);
        }
        self.velocity = Some((v, w));
        self.accel = Some((a, b));
        self.last = Some(x);
    }
}

/// Step events (time, a master sample's wake-up or else a tick) in time
/// order, each with whether the stream advances at it (`Pacer`: once per
/// period, at its first sample or at the tick that ends it).
fn paced(mut events: Vec<(f64, bool)>) -> Vec<(f64, bool, bool)> {
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut pacer = Pacer::default();
    events
        .into_iter()
        .map(|(w, is_sample)| {
            let advance = if is_sample {
                pacer.on_input()
            } else {
                pacer.on_tick()
            };
            (w, is_sample, advance)
        })
        .collect()
}

/// One tick at time `t` (a new master sample each tick).
fn tick(mem: &mut Memory, gp: &GuidanceParams, s: &Solution, m: &Isometry3<f64>, t: f64) -> Output {
    ticked(mem, gp, s, m, t, true, true)
}

fn ticked(
    mem: &mut Memory,
    gp: &GuidanceParams,
    s: &Solution,
    m: &Isometry3<f64>,
    t: f64,
    enabled: bool,
    present: bool,
) -> Output {
    let input = Input {
        master: Some(m),
        age: 0.0,
        subspace: Some(s),
        incompatible: false,
        enabled,
        present,
        dt: DT,
        sample_time: t,
        advance: true,
    };
    step(&input, gp, mem)
}

fn assert_on(problem: &Problem, out: &Output, what: &str) {
    let x = out.target.expect("a target");
    let r = common::max_residual(problem, &x);
    assert!(r < ON_TASK, "{what}: the target is {r:e} off the task");
}

/// A full turn of the master about z drives the two-angle family's tracked
/// nearest rotation into its folds, where the projection leaps (0.1 rad
/// and more in one tick, up to 0.40 rad of the pose): the published target
/// travels the family there within the limits, on the task at every tick,
/// and settles on the projection once the master stops.
#[test]
fn a_fold_of_a_two_angle_family_is_travelled_within_the_limits() {
    let fold =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/two_angle_fold.yaml");
    let problem = Task::load(&fold).unwrap().compile("t").unwrap().problem;
    let rep = solve(&problem).unwrap();
    assert_eq!(rep.solutions.len(), 2);
    let gp = GuidanceParams::default();
    for s in &rep.solutions {
        let mut mem = Memory::default();
        let mut check = Checker::new(gp.limits);
        let (mut leap, mut prev): (f64, Option<Isometry3<f64>>) = (0.0, None);
        let mut out = None;
        // 4 s for the turn, then 2 s still.
        for i in 0..=6000 {
            let u = (i as f64 / 4000.0).min(1.0);
            let m = master(0.1, 0.2, 0.3, 0.4, 0.2, TAU * u);
            let t = i as f64 * DT;
            let o = tick(&mut mem, &gp, s, &m, t);
            check.record(&o, true, "fold sweep");
            assert_on(&problem, &o, "fold sweep");
            let p = o.projected.unwrap();
            if let Some(q) = prev {
                leap = leap.max(p.rotation.angle_to(&q.rotation));
            }
            prev = Some(p);
            out = Some(o);
        }
        let out = out.unwrap();
        println!(
            "fold sweep: projection leaps up to {leap:.3} rad in a tick; target at most {:.3} rad/s, {:.2} rad/s²; lag at rest {:.1e} rad",
            check.worst[1], check.worst[3], out.lag_angle
        );
        assert!(leap > 0.1, "the sweep crosses a fold ({leap} rad)");
        assert!(
            out.lag_distance < 1e-9 && out.lag_angle < 1e-9,
            "settled on the projection: {} m, {} rad",
            out.lag_distance,
            out.lag_angle
        );
    }
}

/// The master circles on the painting wall faster than the limits allow
/// (0.3 m/s); the wall is stepped by 1 cm and 3° (within the join limits:
/// the target joins the new subspace within the limits, then tracks it),
/// then by 5 cm and 30° (too far: disconnected, the target stops and the
/// pull ramps out; the clutch released and engaged again joins it).
#[test]
fn fixed_object_steps_are_joined_within_the_limits_or_wait_for_the_operator() {
    let (pa, sa) = solved(&load("painting"));
    let (pc, sc) = painting_moved(0.01, 3f64.to_radians());
    let (pb, sb) = painting_moved(0.05, 30f64.to_radians());
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut check = Checker::new(gp.limits);
    let circle = |t: f64| {
        let a = 3.0 * t;
        master(
            0.78,
            0.1 + 0.1 * a.cos(),
            0.2 + 0.1 * a.sin(),
            0.0,
            FRAC_PI_2,
            0.3 * a.sin(),
        )
    };
    let mut states = Vec::new();
    let mut note = |o: &Output| {
        if states.last() != Some(&o.state) {
            states.push(o.state);
        }
    };
    let mut t = 0.0;
    for _ in 0..1000 {
        t += DT;
        let o = tick(&mut mem, &gp, &sa, &circle(t), t);
        check.record(&o, true, "painting");
        assert_on(&pa, &o, "painting");
        note(&o);
    }
    let lagging = tick(&mut mem, &gp, &sa, &circle(t + DT), t + DT);
    t += DT;
    check.record(&lagging, true, "painting");
    assert!(lagging.lag_distance > 1e-3, "the master outruns the limits");
    // 1 cm and 3°: joined.
    mem.engage();
    let mut joined_at = None;
    for k in 0..1000 {
        t += DT;
        let o = tick(&mut mem, &gp, &sc, &circle(t), t);
        check.record(&o, true, "wall stepped 1 cm, 3°");
        note(&o);
        match o.state {
            State::Joining => assert!(joined_at.is_none(), "joins once"),
            State::Guiding => {
                joined_at.get_or_insert(k);
                assert_on(&pc, &o, "after joining");
            }
            s => panic!("state {s:?} after a small step"),
        }
    }
    let joined_at = joined_at.expect("joined");
    println!("joined the wall moved 1 cm and 3° in {joined_at} ms");
    // 5 cm and 30°: disconnected.
    mem.engage();
    let mut last = None;
    for _ in 0..500 {
        t += DT;
        let o = tick(&mut mem, &gp, &sb, &circle(t), t);
        check.record(&o, true, "wall stepped 5 cm, 30°");
        note(&o);
        assert_eq!(o.state, State::Disconnected);
        assert!(o.lag_distance > gp.join.distance || o.lag_angle > gp.join.angle);
        last = Some(o);
    }
    let held = last.unwrap();
    assert_eq!(
        held.force.norm() + held.torque.norm(),
        0.0,
        "pull ramped out"
    );
    // Stopped on the old subspace (the painting family's straight stop
    // stays on the wall plane).
    assert_on(&pc, &held, "disconnected");
    // The clutch released for 0.1 s and engaged again: joined.
    for _ in 0..100 {
        t += DT;
        let o = ticked(&mut mem, &gp, &sb, &circle(t), t, true, false);
        check.record(&o, true, "clutch released");
        assert_eq!(o.target, held.target, "held while released");
    }
    let mut guided = 0;
    for _ in 0..3000 {
        t += DT;
        let o = tick(&mut mem, &gp, &sb, &circle(t), t);
        check.record(&o, true, "re-engaged");
        note(&o);
        match o.state {
            State::Joining => assert_eq!(guided, 0, "joins once"),
            State::Guiding => {
                guided += 1;
                assert_on(&pb, &o, "after joining the far wall");
            }
            s => panic!("state {s:?} after re-engaging"),
        }
    }
    assert!(guided > 1000, "guiding on the far wall ({guided} ticks)");
    assert_eq!(
        states,
        [
            State::Guiding,
            State::Joining,
            State::Guiding,
            State::Disconnected,
            State::Joining,
            State::Guiding
        ]
    );
    println!(
        "steps: target at most {:.4} m/s, {:.3} rad/s, {:.3} m/s², {:.3} rad/s²",
        check.worst[0], check.worst[1], check.worst[2], check.worst[3]
    );
}

/// Task switches: to a task whose subspace holds the target (the painting
/// task again, re-solved: it connects, no join needed) and to one far from
/// it (the assembly's cover: disconnected until guidance is disabled and
/// enabled again, then joined within the limits).
#[test]
fn task_switches_connect_or_wait_for_the_operator() {
    let (pa, sa) = solved(&load("painting"));
    let (pb, sb) = solved(&load("assembly_b"));
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut check = Checker::new(gp.limits);
    let m = master(0.78, 0.1, 0.2, 0.0, FRAC_PI_2, 0.2);
    let mut t = 0.0;
    for _ in 0..500 {
        t += DT;
        let o = tick(&mut mem, &gp, &sa, &m, t);
        check.record(&o, true, "painting");
        assert_on(&pa, &o, "painting");
    }
    mem.engage();
    for _ in 0..200 {
        t += DT;
        let o = tick(&mut mem, &gp, &sa, &m, t);
        check.record(&o, true, "painting again");
        assert_eq!(o.state, State::Guiding, "connected: no join");
        assert_on(&pa, &o, "painting again");
    }
    mem.engage();
    for _ in 0..200 {
        t += DT;
        let o = tick(&mut mem, &gp, &sb, &m, t);
        check.record(&o, true, "switched to the cover");
        assert_eq!(o.state, State::Disconnected);
    }
    for _ in 0..50 {
        t += DT;
        let o = ticked(&mut mem, &gp, &sb, &m, t, false, true);
        check.record(&o, true, "disabled");
        assert_eq!(o.state, State::Disabled);
    }
    let mut guided = 0;
    for _ in 0..4000 {
        t += DT;
        let o = tick(&mut mem, &gp, &sb, &m, t);
        check.record(&o, true, "enabled again");
        match o.state {
            State::Joining => assert_eq!(guided, 0, "joins once"),
            State::Guiding => {
                guided += 1;
                assert_on(&pb, &o, "on the cover's subspace");
            }
            s => panic!("state {s:?}"),
        }
    }
    assert!(guided > 100, "joined the cover's subspace ({guided} ticks)");
}

/// The node's loop: ticks at 1 kHz between master samples that arrive
/// irregularly (0.2–0.8 ms into each millisecond, 2 % lost, stamped 0.1–0.4
/// ms before they arrive), through a 1 cm re-solve (joined), a 10 cm one
/// (disconnected) and a clutch cycle (joined): the stream, as stamped,
/// stays within the limits.
#[test]
fn ticks_between_irregular_samples_keep_the_stream_within_the_limits() {
    let (_pa, sa) = solved(&load("painting"));
    let (_pc, sc) = painting_moved(0.01, 0.0);
    let (_pb, sb) = painting_moved(0.11, 0.0);
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut check = Checker::new(gp.limits);
    let circle = |t: f64| {
        let a = 5.0 * t;
        master(
            0.78,
            0.1 + 0.1 * a.cos(),
            0.3 + 0.1 * a.sin(),
            0.0,
            FRAC_PI_2,
            0.0,
        )
    };
    let mut rng = 12345u64;
    let mut rnd = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut phase = 0;
    let mut last_step = 0.0;
    let mut sample: Option<(Isometry3<f64>, f64)> = None;
    let mut events: Vec<(f64, bool)> = Vec::new();
    for k in 0..8000 {
        let t = k as f64 * 1e-3;
        events.push((t + 0.0005, false)); // tick
        if rnd() > 0.02 {
            events.push((t + 0.0002 + 0.0006 * rnd(), true)); // sample arrival
        }
    }
    for (w, is_sample, advance) in paced(events) {
        let want = if w > 3.0 {
            2
        } else if w > 1.5 {
            1
        } else {
            0
        };
        if want != phase {
            phase = want;
            mem.engage();
        }
        let s = [&sa, &sc, &sb][phase];
        if is_sample {
            let st = w - 0.0001 - 0.0003 * rnd();
            sample = Some((circle(st), st));
        }
        let Some((m, st)) = sample else { continue };
        let input = Input {
            master: Some(&m),
            age: 0.0,
            subspace: Some(s),
            incompatible: false,
            enabled: true,
            present: !(3.5..3.6).contains(&w),
            dt: w - last_step,
            sample_time: st,
            advance,
        };
        last_step = w;
        let o = step(&input, &gp, &mut mem);
        check.record(&o, advance, &format!("{:?} at {w}", o.state));
    }
}

/// On a subspace only the numeric stage describes (a local chart: two
/// runners on two rails, a tool tip at a fixed reach), the stream moves
/// through the chart's parameters within the limits, on the task.
#[test]
fn on_a_numeric_subspace_the_stream_moves_through_the_chart_within_the_limits() {
    let task = load("two_rails_reach");
    let problem = task.compile("t").unwrap().problem;
    let s = solve(&problem).unwrap().solutions.remove(0);
    assert_eq!(s.method(), "numeric");
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut check = Checker::new(gp.limits);
    let base = s.representative;
    for i in 0..3000 {
        let t = i as f64 * DT;
        // The master sweeps 8 cm back and forth at up to 0.5 m/s.
        let a = 6.0 * t;
        let m = Translation3::new(0.08 * a.sin(), 0.04 * a.cos() - 0.04, 0.02 * a.sin()) * base;
        let o = tick(&mut mem, &gp, &s, &m, t);
        check.record(&o, true, "numeric chart");
        assert_on(&problem, &o, "numeric chart");
    }
    println!(
        "numeric chart: target at most {:.4} m/s, {:.3} rad/s, {:.3} m/s², {:.3} rad/s²",
        check.worst[0], check.worst[1], check.worst[2], check.worst[3]
    );
    let l = gp.limits;
    let reached = [
        check.worst[0] / l.linear_speed,
        check.worst[1] / l.angular_speed,
        check.worst[2] / l.linear_accel,
        check.worst[3] / l.angular_accel,
    ];
    assert!(
        reached.iter().any(|r| *r > 0.9),
        "a limit was reached: {reached:?}"
    );
}

/// Regression: samples that pause (the stream stops on the ticks, its clock
/// running on) and then resume with stamps behind that clock (delivered
/// late) must not freeze the stream: a new sample ends the pause, the
/// samples catch up, and the target follows again (an earlier version kept
/// running the clock on the ticks and never followed again).
#[test]
fn samples_resuming_behind_the_paused_clock_are_followed_again() {
    let (pa, sa) = solved(&load("painting"));
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut check = Checker::new(gp.limits);
    let mut t = 0.0;
    let moving = |t: f64| master(0.78, 0.1 * (3.0 * t).sin(), 0.2, 0.0, FRAC_PI_2, 0.0);
    for _ in 0..1000 {
        t += DT;
        let o = tick(&mut mem, &gp, &sa, &moving(t), t);
        check.record(&o, true, "moving");
    }
    // 30 ms without a new sample: the ticks see the last one again.
    let (last, last_t) = (moving(t), t);
    for _ in 0..30 {
        t += DT;
        let o = ticked(&mut mem, &gp, &sa, &last, last_t, true, true);
        check.record(&o, true, "paused");
    }
    // Samples again, stamped 25 ms late, the master still 5 cm away.
    let there = master(0.78, 0.15, 0.25, 0.0, FRAC_PI_2, 0.0);
    let mut out = None;
    for _ in 0..1500 {
        t += DT;
        let o = tick(&mut mem, &gp, &sa, &there, t - 0.025);
        check.record(&o, true, "resumed");
        assert_on(&pa, &o, "resumed");
        out = Some(o);
    }
    let out = out.unwrap();
    assert!(
        out.lag_distance < 1e-9 && out.lag_angle < 1e-9,
        "followed again: lag {} m",
        out.lag_distance
    );
}

/// Issue #25's scenario, in process: the master circles at 0.6 m/s (a
/// 0.2 m circle) while turning the nozzle about the wall normal by ±0.8 rad
/// (4.8 rad/s at most), both far over the limits, with samples at irregular
/// times and 5 % of them lost, then stops. On the grid (one target per
/// period, samples and ticks paced by `Pacer`) the stream keeps speed,
/// acceleration and jerk within the limits; it stays near the unlimited
/// projection (within the master's own circle: no drift), and is back on
/// it once the master has stopped.
#[test]
fn a_circle_turning_faster_than_the_limits_stays_near_the_projection() {
    let (pa, sa) = solved(&load("painting"));
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut check = Checker::new(gp.limits);
    let master_at = |t: f64| {
        let t = t.min(5.0);
        let turn = 0.8 * (6.0 * t).sin();
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), turn)
            * UnitQuaternion::from_euler_angles(0.0, FRAC_PI_2, 0.0);
        let (y, z) = (0.1 + 0.1 * (6.0 * t).cos(), 0.5 + 0.1 * (6.0 * t).sin());
        Isometry3::from_parts(Translation3::new(0.78, y, z), q)
    };
    let mut rng = 777u64;
    let mut rnd = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut events: Vec<(f64, bool)> = Vec::new();
    for k in 0..7000 {
        let t = k as f64 * DT;
        events.push((t + 0.0009, false));
        if rnd() > 0.05 {
            events.push((t + 0.0008 * rnd(), true));
        }
    }
    let (mut sample, mut last) = (None, 0.0);
    let (mut worst, mut worst_angle, mut out) = (0.0f64, 0.0f64, None);
    for (w, is_sample, advance) in paced(events) {
        if is_sample {
            sample = Some((master_at(w), w));
        }
        let Some((m, st)) = sample else { continue };
        let input = Input {
            master: Some(&m),
            age: w - st,
            subspace: Some(&sa),
            incompatible: false,
            enabled: true,
            present: true,
            dt: w - last,
            sample_time: st,
            advance,
        };
        last = w;
        let o = step(&input, &gp, &mut mem);
        check.record(&o, advance, &format!("circling at {w:.4}"));
        assert_on(&pa, &o, "circling");
        let (x, p) = (o.target.unwrap(), o.projected.unwrap());
        let dev = (x.translation.vector - p.translation.vector).norm();
        worst = worst.max(dev);
        worst_angle = worst_angle.max(x.rotation.angle_to(&p.rotation));
        // Within the master's circle (y in [0, 0.2], z in [0.4, 0.6]).
        let (y, z) = (x.translation.y, x.translation.z);
        assert!(
            (-1e-9..=0.2 + 1e-9).contains(&y) && (0.4 - 1e-9..=0.6 + 1e-9).contains(&z),
            "at {w:.4}: the target left the master's circle: y {y:.4}, z {z:.4}"
        );
        out = Some(o);
    }
    let out = out.unwrap();
    println!(
        "circle and turn: at most {:.4} m/s, {:.4} rad/s, {:.3} m/s², {:.3} rad/s², {:.1} m/s³, {:.1} rad/s³; \
         {worst:.4} m and {worst_angle:.3} rad from the projection",
        check.worst[0], check.worst[1], check.worst[2], check.worst[3], check.worst[4], check.worst[5]
    );
    assert!(worst < 0.2, "deviation {worst} m");
    assert!(
        out.lag_distance < 1e-9 && out.lag_angle < 1e-9,
        "back on the projection: {} m, {} rad",
        out.lag_distance,
        out.lag_angle
    );
    let l = gp.limits;
    // The limits bind: the angular speed, both accelerations, a jerk.
    assert!(check.worst[1] > 0.99 * l.angular_speed);
    assert!(check.worst[2] > 0.99 * l.linear_accel && check.worst[3] > 0.99 * l.angular_accel);
    assert!(check.worst[4] > 0.5 * l.linear_jerk || check.worst[5] > 0.5 * l.angular_jerk);
}
