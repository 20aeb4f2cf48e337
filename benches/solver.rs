//! Solver benchmarks (criterion): one constraint, the 32-solution problem,
//! the 3-2-1 tetrahedron (sequential pinning), a rigid set only the
//! numeric stage solves (pin, sight line, face on a probe), a door on a
//! hinge whose turn the certified search finds, a peg in a hole with a
//! dead branch (the face's open sense), a box in a corner with four
//! mirrored ones, the painting
//! task, six point contacts (3-2-1) beside their redundant twin and a
//! ten-constraint block, two mobile objects (tray, then cup) beside the
//! first alone, and `project()` on an under-constrained subspace.
//! Paper figures (C++ on a 3.4 GHz Pentium 4): 0.05 ms for one constraint,
//! 1.5 ms for the 32-solution problem.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pmf::multi::MultiTask;
use pmf::solver::{solve, Problem};
use pmf::task::Task;
use std::path::Path;

fn problem(name: &str) -> Problem {
    problem_in("config/tasks", name)
}

/// A task of the benchmarks' own (`benches/tasks`), or a shipped one.
fn problem_in(dir: &str, name: &str) -> Problem {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir).join(name);
    Task::load(&path).unwrap().compile(name).unwrap().problem
}

fn benches(c: &mut Criterion) {
    let painting = problem("painting.yaml");
    let mut single = problem("assembly_d.yaml");
    single.constraints.truncate(1);
    // The same constraint with its sense left open: two branches.
    let mut either = single.clone();
    either.constraints[0].sense = pmf::catalogue::Sense::Either;
    let thirty_two = problem("thirty_two.yaml");
    let tetrahedron = problem("tetrahedron_321.yaml");
    c.bench_function("solve/one_constraint (plane-plane coincidence)", |b| {
        b.iter(|| solve(black_box(&single)).unwrap())
    });
    c.bench_function("solve/one_constraint_either_sense (2 branches)", |b| {
        b.iter(|| solve(black_box(&either)).unwrap())
    });
    c.bench_function("solve/thirty_two_solutions", |b| {
        b.iter(|| solve(black_box(&thirty_two)).unwrap())
    });
    c.bench_function("solve/tetrahedron_321 (point on point, line, plane)", |b| {
        b.iter(|| solve(black_box(&tetrahedron)).unwrap())
    });
    // A dead branch (the faces' open sense): its rotational constraints
    // rule it out, no search.
    let peg = problem("peg_in_hole.yaml");
    c.bench_function(
        "solve/peg_in_hole (a dead branch of the face's sense)",
        |b| b.iter(|| solve(black_box(&peg)).unwrap()),
    );
    // Four dead branches that every pair of constraints allows (the
    // mirrored ones): the determinant rules them out.
    let corner = problem("box_in_corner.yaml");
    c.bench_function(
        "solve/box_in_corner (senses open: 4 poses, 4 mirrored branches)",
        |b| b.iter(|| solve(black_box(&corner)).unwrap()),
    );
    // A clean practical configuration, its redundant twin (two extra
    // constraints, CAD rounding), and ten consistent constraints on one
    // block (issue #27: redundancy at the cost of the clean case).
    for (name, row) in [
        (
            "six_points_321.yaml",
            "solve/six_points_321 (clean, 4 poses)",
        ),
        (
            "six_points_321_redundant.yaml",
            "solve/six_points_321_redundant (+2 redundant, 1e-11 rounding)",
        ),
        (
            "block_ten_constraints.yaml",
            "solve/block_ten_constraints (10 consistent constraints, 2 poses)",
        ),
        (
            "tetrahedron_dead_branch.yaml",
            "solve/tetrahedron_dead_branch (3-2-1, a dead branch missing by 4.5 mrad, 2 poses)",
        ),
        (
            "pinned_two_distances.yaml",
            "solve/pinned_two_distances (ball joint and two distances: two-angle, 2 subspaces)",
        ),
        (
            "nozzle_reach_clearance.yaml",
            "solve/nozzle_reach_clearance (held attitude, tip on a sphere and a cylinder: 1 curve)",
        ),
        (
            "nozzle_axis_reach_clearance.yaml",
            "solve/nozzle_axis_reach_clearance (axis held, tip off it on a sphere and a cylinder: loops moved with the rotation)",
        ),
        (
            "rod_on_two_rails.yaml",
            "solve/rod_on_two_rails (two ends on two skew rails: the rod's angle to their normal, 2 DOF)",
        ),
        (
            "edge_face_axis_twelve_poses.yaml",
            "solve/edge_face_axis_twelve_poses (a cone of rotations searched whole: 12 poses, complete)",
        ),
        (
            "point_three_distances.yaml",
            "solve/point_three_distances (clean trilateration, 2 subspaces)",
        ),
        (
            "point_four_distances.yaml",
            "solve/point_four_distances (+1 distance, 1e-11 rounding, 1 subspace)",
        ),
        (
            "peg_in_hole_redundant.yaml",
            "solve/peg_in_hole_redundant (+1 redundant point on the axis, 1e-11 rounding)",
        ),
        (
            "pin_in_slot.yaml",
            "solve/pin_in_slot (clean: a slide and a turn, a dead branch)",
        ),
        (
            "pin_in_slot_redundant.yaml",
            "solve/pin_in_slot_redundant (+1 redundant point on the floor, 1e-11 rounding)",
        ),
        (
            "face_height_and_point.yaml",
            "solve/face_height_and_point (a face at a height and a distance: 2 dead branches, 2 subspaces)",
        ),
        (
            "rail_gap_height.yaml",
            "solve/rail_gap_height (two-angle certified searches, 16 poses)",
        ),
    ] {
        let p = problem_in("benches/tasks", name);
        c.bench_function(row, |b| b.iter(|| solve(black_box(&p)).unwrap()));
    }
    let door = problem("door_hinge.yaml");
    c.bench_function("solve/door_hinge (certified search, 2 poses)", |b| {
        b.iter(|| solve(black_box(&door)).unwrap())
    });
    let numeric = problem("pin_sight_touch.yaml");
    c.bench_function(
        "solve/pin_sight_touch (a pin and a sight line in closed form, 2 poses)",
        |b| b.iter(|| solve(black_box(&numeric)).unwrap()),
    );
    c.bench_function("solve/painting", |b| {
        b.iter(|| solve(black_box(&painting)).unwrap())
    });
    // Two mobile objects (a tray on a table, then a cup on the tray): the
    // whole tree, beside the tray's own task alone (the first level).
    let multi = MultiTask::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/multi/tray_cup.yaml"),
    )
    .unwrap();
    let tray = multi
        .object_task("tray", &Default::default())
        .compile("tray")
        .unwrap()
        .problem;
    c.bench_function("solve/tray_alone (first object of tray_cup)", |b| {
        b.iter(|| solve(black_box(&tray)).unwrap())
    });
    c.bench_function(
        "solve_multi/tray_cup (tray, then cup on it: compile and solve both)",
        |b| b.iter(|| black_box(&multi).solve().unwrap()),
    );
    let sol = solve(&painting).unwrap().solutions.remove(0);
    let master = Isometry3::from_parts(
        Translation3::new(0.55, 0.3, -0.4),
        UnitQuaternion::from_euler_angles(0.3, 1.2, -0.2),
    );
    c.bench_function("project/painting_subspace", |b| {
        b.iter(|| sol.project(black_box(&master), None).unwrap())
    });
    // Baseline in the same run: the cost of composing two isometries.
    c.bench_function("baseline/isometry_compose", |b| {
        b.iter(|| black_box(master) * black_box(master))
    });
}

criterion_group!(solver, benches);
criterion_main!(solver);
