//! Incompatible sets built on purpose (DESIGN.md 3.7 (d)): each must come
//! back incompatible, complete, with the minimal conflicting subset of
//! input constraints named (an unrelated satisfiable constraint is added to
//! each, and must not be named).

mod common;

use nalgebra::{
    Isometry3, Point3, Quaternion, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};
use pmf::task::Task;
use pmf::{solve, Constraint, Element, Line, Plane, Problem, Relation, Status};

/// `pair` (two constraints on mobile point 0) and a satisfiable third one:
/// the mobile plane parallel to a fixed plane.
fn with_bystander(fixed: [Element; 2], pair: [(Relation, f64); 2]) -> Problem {
    let mut pb = Problem {
        mobile: vec![
            Element::Point(Point3::origin()),
            Element::Plane(Plane::new(Point3::new(0.0, 0.0, 1.0), Vector3::x()).unwrap()),
        ],
        fixed: fixed.to_vec(),
        constraints: vec![
            Constraint::new(pair[0].0, 0, 0, pair[0].1),
            Constraint::new(pair[1].0, 0, 1, pair[1].1),
        ],
    };
    pb.fixed.push(Element::Plane(
        Plane::new(Point3::origin(), Vector3::y()).unwrap(),
    ));
    pb.constraints
        .push(Constraint::new(Relation::Parallel, 1, 2, 0.0));
    pb
}

fn assert_incompatible(pb: &Problem, what: &str) {
    let r = solve(pb).unwrap();
    assert_eq!(r.status, Status::Incompatible, "{what}: {:?}", r.diagnoses);
    assert!(r.complete, "{what}");
    assert_eq!(r.conflicting, vec![0, 1], "{what}: {:?}", r.diagnoses);
}

fn point(x: f64, y: f64, z: f64) -> Element {
    Element::Point(Point3::new(x, y, z))
}

#[test]
fn concentric_spheres_a_point_at_distances_1_and_3_from_one_point() {
    let pb = with_bystander(
        [point(1.0, 2.0, 3.0), point(1.0, 2.0, 3.0)],
        [(Relation::Distance, 1.0), (Relation::Distance, 3.0)],
    );
    assert_incompatible(&pb, "concentric spheres");
}

#[test]
fn disjoint_spheres_a_point_near_two_points_far_apart() {
    let pb = with_bystander(
        [point(0.0, 0.0, 0.0), point(1.0, 0.0, 0.0)],
        [(Relation::Distance, 0.1), (Relation::Distance, 0.1)],
    );
    assert_incompatible(&pb, "disjoint spheres");
}

#[test]
fn sphere_and_line_a_point_near_a_point_and_on_a_far_line() {
    let line = Element::Line(Line::new(Point3::new(0.0, 2.0, 0.0), Vector3::x()).unwrap());
    let pb = with_bystander(
        [point(0.0, 0.0, 0.0), line],
        [(Relation::Distance, 0.5), (Relation::Coincident, 0.0)],
    );
    assert_incompatible(&pb, "sphere and line");
}

#[test]
fn parallel_lines_a_point_on_a_line_and_near_a_parallel_line_3_away() {
    let l0 = Element::Line(Line::new(Point3::origin(), Vector3::z()).unwrap());
    let l1 = Element::Line(Line::new(Point3::new(3.0, 0.0, 0.0), Vector3::z()).unwrap());
    let pb = with_bystander(
        [l0, l1],
        [(Relation::Coincident, 0.0), (Relation::Distance, 1.0)],
    );
    assert_incompatible(&pb, "parallel lines");
}

/// A solvable task with a dead branch whose rewritten rotational
/// constraints miss each other by only 4.5 mrad (benches/tasks, seed 327
/// of the practical tetrahedra): its two poses come back, complete, X*
/// among them, and the dead branch is named incompatible. Its deadness is
/// checked here by a sweep: with the apex on the seat and the edge point
/// at the other place the sphere about the seat meets the rail, the face
/// point's circle about that axis stays off the wall.
#[test]
fn a_dead_branch_missing_by_milliradians_is_named_and_the_live_poses_kept() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches/tasks/tetrahedron_dead_branch.yaml");
    let pb = Task::load(&path)
        .unwrap()
        .compile("tetrahedron")
        .unwrap()
        .problem;
    let q = Quaternion::new(
        0.9408431949828373,
        -0.051084784814481546,
        -0.06082337034050001,
        0.3294008877270482,
    );
    let x = Isometry3::from_parts(
        Translation3::new(0.5115202003372583, 0.2065602117121954, 0.49812452418658104),
        UnitQuaternion::from_quaternion(q),
    );
    assert!(
        common::max_residual(&pb, &x) < 1e-12,
        "X* is not a pose of the task"
    );
    let r = solve(&pb).unwrap();
    assert!(r.complete);
    assert_eq!(r.solutions.len(), 2, "{:?}", r.diagnoses);
    for s in &r.solutions {
        assert_eq!(s.dof(), 0);
        assert!(common::max_residual(&pb, &s.representative) < 1e-9);
    }
    let near = |s: &pmf::Solution| {
        (s.representative.inverse() * x)
            .to_homogeneous()
            .iter()
            .zip(nalgebra::Matrix4::<f64>::identity().iter())
            .all(|(a, b)| (a - b).abs() < 1e-9)
    };
    assert!(r.solutions.iter().any(near), "X* is missing");
    assert!(
        r.diagnoses
            .iter()
            .any(|d| d.status == Status::Incompatible && d.constraints == vec![0, 1, 2]),
        "{:?}",
        r.diagnoses
    );
    // The dead branch by construction.
    let pt = |e: &Element| match e {
        Element::Point(p) => p.coords,
        _ => unreachable!(),
    };
    let (apex, edge, face) = (pt(&pb.mobile[0]), pt(&pb.mobile[1]), pt(&pb.mobile[2]));
    let seat = pt(&pb.fixed[0]);
    let (Element::Line(rail), Element::Plane(wall)) = (&pb.fixed[1], &pb.fixed[2]) else {
        unreachable!()
    };
    let (o, d) = (rail.point.coords - seat, rail.dir.into_inner());
    let radius = (edge - apex).norm();
    let (b, c) = (o.dot(&d), o.norm_squared() - radius * radius);
    let live = x * Point3::from(edge);
    let dead = [-b - (b * b - c).sqrt(), -b + (b * b - c).sqrt()]
        .map(|s| seat + o + d * s)
        .into_iter()
        .find(|w| (w - live.coords).norm() > 1e-3)
        .expect("two places on the rail");
    let axis = Unit::new_normalize(dead - seat);
    let onto = Rotation3::rotation_between(&(edge - apex), &axis).unwrap();
    let steps = 20_000;
    let lever = (face - apex).norm();
    let nearest = (0..steps)
        .map(|k| {
            let turn =
                Rotation3::from_axis_angle(&axis, std::f64::consts::TAU * k as f64 / steps as f64);
            let at = Point3::from(seat + turn * onto * (face - apex));
            wall.signed_distance(&at).abs()
        })
        .fold(f64::INFINITY, f64::min);
    // Between samples the face point moves at most lever · π / steps.
    let proven = nearest - lever * std::f64::consts::PI / steps as f64;
    assert!(proven > 1e-4, "the dead branch reaches the wall: {nearest}");
}
