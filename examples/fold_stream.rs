//! The slave-safe target stream through a fold (README "Slave-safe
//! targets"): the two-angle task (config/tasks/two_angle_fold.yaml), a
//! master turning once about the vertical in 4 s, then still for 2 s. Prints
//! one CSV line a tick: time, the projected and the published target's
//! angle from the first target (rad), the published target's angular speed
//! (rad/s) and acceleration (rad/s²), the projection's angular speed, and the
//! state. `test/plot_fold_stream.py` draws it; `launch_scripts/demo_fold.sh`
//! runs both.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pmf::guidance::{step, GuidanceParams, Input, Memory};
use pmf::solver::solve;
use pmf::task::Task;

fn main() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/two_angle_fold.yaml");
    let p = Task::load(&path).unwrap().compile("fold").unwrap().problem;
    let rep = solve(&p).unwrap();
    // Branch −1: its folds leap furthest (0.40 rad in a tick).
    let s = &rep.solutions[1];
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let dt = 1e-3;
    let mut first: Option<UnitQuaternion<f64>> = None;
    let mut last: Option<(UnitQuaternion<f64>, UnitQuaternion<f64>)> = None;
    let mut last_w = 0.0f64;
    let mut last_wv = nalgebra::Vector3::zeros();
    println!("t,projected_angle,target_angle,target_speed,target_accel,projected_speed,state");
    for i in 0..=6000 {
        let t = i as f64 * dt;
        let u = (t / 4.0).min(1.0);
        let master = Isometry3::from_parts(
            Translation3::new(0.1, 0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.4, 0.2, std::f64::consts::TAU * u),
        );
        let input = Input {
            master: Some(&master),
            age: 0.0,
            subspace: Some(s),
            incompatible: false,
            enabled: true,
            present: true,
            dt,
            sample_time: t,
            advance: true,
        };
        let out = step(&input, &gp, &mut mem);
        let (Some(target), Some(projected)) = (out.target, out.projected) else {
            continue;
        };
        let r0 = *first.get_or_insert(target.rotation);
        let (mut speed, mut accel, mut pspeed) = (0.0, 0.0, 0.0);
        if let Some((t_prev, p_prev)) = last {
            let w = (target.rotation * t_prev.inverse()).scaled_axis() / dt;
            speed = w.norm();
            accel = (w - last_wv).norm() / dt;
            pspeed = projected.rotation.angle_to(&p_prev) / dt;
            last_wv = w;
        }
        last_w = last_w.max(speed);
        last = Some((target.rotation, projected.rotation));
        println!(
            "{t:.3},{:.6},{:.6},{speed:.6},{accel:.6},{pspeed:.6},{}",
            projected.rotation.angle_to(&r0),
            target.rotation.angle_to(&r0),
            out.state.text()
        );
    }
    eprintln!(
        "largest target angular speed {last_w:.4} rad/s (limit {})",
        gp.limits.angular_speed
    );
}
