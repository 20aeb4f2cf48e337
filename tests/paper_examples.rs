//! The paper's examples and the shipped task files, solved through the
//! task format and checked geometrically.

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use pmf::solver::{solve_with, SolveOptions};
use pmf::task::Entry;
use pmf::task::{Task, TaskError};
use pmf::Status;
use std::path::Path;

fn load(name: &str) -> (Task, pmf::task::Compiled, pmf::SolveReport) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("config/tasks")
        .join(name);
    let task = Task::load(&path).unwrap();
    let c = task.compile(name).unwrap();
    let r = solve_with(
        &c.problem,
        &SolveOptions {
            reference: c.reference,
        },
    )
    .unwrap();
    for s in &r.solutions {
        assert!(common::max_residual(&c.problem, &s.representative) < 1e-9);
    }
    (task, c, r)
}

fn pose_xyz_yaw(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
    )
}

fn has_pose(r: &pmf::SolveReport, x: &Isometry3<f64>) -> bool {
    r.solutions
        .iter()
        .any(|s| common::same_pose(&s.representative, x, 1e-9))
}

/// Base at (0.5, −0.15, 0.7); corner at base (0.4 + dv, 0.01 + dh, 0.1).
#[test]
fn assembly_sequence_a_to_d_gives_the_expected_poses() {
    let cases = [
        ("assembly_a.yaml", 0.05, 0.04, 0.35),
        ("assembly_b.yaml", 0.0, 0.04, 0.35),
        ("assembly_c.yaml", 0.0, 0.0, 0.35),
        ("assembly_d.yaml", 0.0, 0.0, 0.0),
    ];
    for (file, dv, dh, alpha) in cases {
        let (_, _, r) = load(file);
        let (x, y, z) = (0.5 + 0.4 + dv, -0.15 + 0.01 + dh, 0.7 + 0.1);
        assert!(r.complete);
        assert!(
            r.solutions.iter().all(|s| s.dof() == 0),
            "{file}: fully constrained"
        );
        if alpha > 0.0 {
            // The cover turned by ±α about the base's top-face normal.
            assert_eq!(r.status, Status::WellConstrained, "{file}");
            assert_eq!(r.solutions.len(), 2, "{file}");
            assert!(has_pose(&r, &pose_xyz_yaw(x, y, z, alpha)), "{file}");
            assert!(has_pose(&r, &pose_xyz_yaw(x, y, z, -alpha)), "{file}");
        } else {
            assert_eq!(r.solutions.len(), 1, "{file}");
            assert!(has_pose(&r, &pose_xyz_yaw(x, y, z, 0.0)), "{file}");
        }
    }
}

#[test]
fn assembly_follows_a_moved_base_without_restating_the_task() {
    let (mut task, _, _) = load("assembly_c.yaml");
    // Turn the base by 0.6 rad about z and move it.
    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.6);
    task.fixed[0].pose.position = [-0.2, 0.4, 0.3];
    task.fixed[0].pose.orientation = [q.i, q.j, q.k, q.w];
    let c = task.compile("moved").unwrap();
    let r = solve_with(&c.problem, &SolveOptions::default()).unwrap();
    let base = Isometry3::from_parts(Translation3::new(-0.2, 0.4, 0.3), q);
    for yaw in [0.35, -0.35] {
        let expected = base * pose_xyz_yaw(0.4, 0.01, 0.1, yaw);
        assert!(has_pose(&r, &expected), "yaw {yaw}");
    }
}

#[test]
fn painting_task_has_three_dof_in_the_wall_plane() {
    let (_, c, r) = load("painting.yaml");
    assert_eq!(r.status, Status::UnderConstrained);
    assert_eq!(r.solutions.len(), 1);
    let s = &r.solutions[0];
    assert_eq!(s.dof(), 3);
    assert_eq!(s.rotation.dof(), 1);
    // A master pose off the plane and tilted projects onto x = 0.8 with the
    // nozzle (mobile z) along +x, keeping y, z and the turn about x.
    let tilt = UnitQuaternion::from_euler_angles(0.3, 1.2, -0.2);
    let master = Isometry3::from_parts(Translation3::new(0.55, 0.3, -0.4), tilt);
    let (_, p) = s.project(&master, None).unwrap();
    assert!((p.translation.x - 0.8).abs() < 1e-12);
    assert!((p.translation.y - 0.3).abs() < 1e-12 && (p.translation.z + 0.4).abs() < 1e-12);
    let nozzle = p.rotation * Vector3::z();
    assert!((nozzle - Vector3::x()).norm() < 1e-12);
    assert!(common::max_residual(&c.problem, &p) < 1e-12);
    // Translations in the plane and rotations about its normal stay inside.
    let moved = Isometry3::from_parts(
        Translation3::new(0.0, 0.7, -0.2),
        UnitQuaternion::from_euler_angles(0.9, 0.0, 0.0),
    ) * p;
    let (_, q) = s.project(&moved, None).unwrap();
    assert!(common::same_pose(&q, &moved, 1e-12));
}

#[test]
fn thirty_two_distinct_solutions_each_checked() {
    let (_, c, r) = load("thirty_two.yaml");
    assert_eq!(r.status, Status::WellConstrained);
    assert_eq!(r.solutions.len(), 32);
    for (i, a) in r.solutions.iter().enumerate() {
        assert!(common::max_residual(&c.problem, &a.representative) < 1e-9);
        for b in &r.solutions[i + 1..] {
            assert!(!common::same_pose(
                &a.representative,
                &b.representative,
                1e-6
            ));
        }
    }
}

#[test]
fn incompatible_point_pairs_name_both_constraints() {
    let (_, _, r) = load("incompatible.yaml");
    assert_eq!(r.status, Status::Incompatible);
    assert!(r.solutions.is_empty());
    assert_eq!(r.conflicting, vec![0, 1]);
}

#[test]
fn task_errors_name_file_entry_and_field() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/painting.yaml"),
    )
    .unwrap();
    let bad_id = base.replace("fixed: wall_plane", "fixed: wal_plane");
    let e = Task::parse(&bad_id, "p.yaml")
        .unwrap()
        .compile("p.yaml")
        .unwrap_err();
    assert!(
        matches!(&e, TaskError::Invalid { file, entry, field, .. } if file == "p.yaml" && *entry == Entry::Constraint(0) && *field == "fixed"),
        "{e}"
    );
    let zero = base.replace("normal: [-1, 0, 0]", "normal: [0, 0, 0]");
    let e = Task::parse(&zero, "p.yaml")
        .unwrap()
        .compile("p.yaml")
        .unwrap_err();
    assert!(
        matches!(&e, TaskError::Invalid { field, .. } if *field == "normal"),
        "{e}"
    );
    let parallel_points = "mobile: {name: m, elements: [{id: a, kind: point, point: [0,0,0]}]}\nfixed: [{name: f, elements: [{id: b, kind: point, point: [0,0,0]}]}]\nconstraints: [{relation: parallel, mobile: a, fixed: b}]\n";
    let e = Task::parse(parallel_points, "q.yaml")
        .unwrap()
        .compile("q.yaml")
        .unwrap_err();
    assert!(
        matches!(&e, TaskError::Invalid { field, .. } if *field == "relation"),
        "{e}"
    );
    let nan = base.replace("value: 0.2", "value: .nan");
    let e = Task::parse(&nan, "p.yaml")
        .unwrap()
        .compile("p.yaml")
        .unwrap_err();
    assert!(
        matches!(&e, TaskError::Invalid { field, .. } if *field == "value"),
        "{e}"
    );
    let e = Task::parse("mobile: [", "r.yaml").unwrap_err();
    assert!(matches!(&e, TaskError::Parse { file, .. } if file == "r.yaml"));
}

#[test]
fn cli_prints_json_with_every_solution() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pmf"))
        .args(["solve", "--json"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/thirty_two.yaml"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "well_constrained");
    assert_eq!(v["solutions"].as_array().unwrap().len(), 32);
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_pmf"))
        .args(["solve", "/nonexistent.yaml"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent.yaml"));
}

/// A reader that closes the pipe early (`pmf solve … --json | head -1`):
/// the CLI ends quietly, no panic, no backtrace.
#[test]
fn cli_output_into_a_closed_pipe_ends_quietly() {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pmf"))
        .args(["solve", "--json"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/thirty_two.yaml"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Closed before the CLI writes: every write meets a broken pipe.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn tetrahedron_321_fixture_is_located_by_sequential_pinning() {
    let (_, c, r) = load("tetrahedron_321.yaml");
    assert_eq!(r.status, Status::WellConstrained);
    assert!(r.complete);
    // The fixture was built around the part at (0.5, 0.2, 0), unrotated.
    assert!(has_pose(&r, &pose_xyz_yaw(0.5, 0.2, 0.0, 0.0)));
    assert_eq!(r.solutions.len(), 2, "{:?}", r.diagnoses);
    assert!(r.solutions.iter().all(|s| s.dof() == 0));
    assert_eq!(c.problem.constraints.len(), 3);
}
