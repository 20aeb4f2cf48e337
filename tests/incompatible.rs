//! Incompatible sets built on purpose (DESIGN.md 3.7 (d)): each must come
//! back incompatible, complete, with the minimal conflicting subset of
//! input constraints named (an unrelated satisfiable constraint is added to
//! each, and must not be named).

use nalgebra::{Point3, Vector3};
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
