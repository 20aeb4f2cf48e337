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

/// A live branch stays live where the rules decide a near-tangency with a
/// tolerance (the thresholds that prove dead branches follow the task's
/// features: they must not kill it). A tetrahedron placed 3-2-1 at a
/// sampled pose X*, its rail tilted ε from tangent to the sphere about
/// the seat, so the rail meets that sphere at X*'s edge point and again
/// 2·r·ε away: for ε from 1e-9 to 1e-5 the rules may merge the two roots
/// (within their discriminant's rounding) and move the pin by up to r·ε.
/// Every other case the wall is tangent to the face point's circle too.
/// Every answer verifies, and a complete one holds a pose near X*: within
/// 2·r·ε, and as far again as a tangency's conditioning lets a pose hold
/// every constraint within the promise.
#[test]
fn a_live_branch_near_a_tangency_is_kept() {
    use rand::Rng;
    let mut rng = common::rng(27);
    let mut checked = 0;
    for case in 0..300 {
        let x = common::pose(&mut rng);
        let (apex, edge, face) = (
            common::vec3(&mut rng, 1.0),
            common::vec3(&mut rng, 1.0),
            common::vec3(&mut rng, 1.0),
        );
        let r = (edge - apex).norm();
        if r < 0.2 || (face - apex).norm() < 0.2 || (face - edge).norm() < 0.2 {
            continue;
        }
        let (seat, on_rail, on_wall) = (
            x * Point3::from(apex),
            x * Point3::from(edge),
            x * Point3::from(face),
        );
        let n = (on_rail - seat).normalize();
        let tangent = n.cross(&common::unit(&mut rng)).normalize();
        let eps: f64 = [1e-9, 1e-8, 1e-7, 3e-7, 1e-6, 3e-6, 1e-5][case % 7];
        // Tilted towards the seat: the second meeting is 2·r·ε along it.
        let dir = tangent * eps.cos() - n * eps.sin();
        // Every other case, the wall is tangent to the circle the face
        // point can take about the seat–edge axis: the rotation is then a
        // double root too, and a moved pin leaves the rewritten rotational
        // constraints missing by about the pin's move over the lever.
        let wall = if case % 2 == 0 {
            common::unit(&mut rng)
        } else {
            let radial = (on_wall - seat) - n * n.dot(&(on_wall - seat));
            (radial.normalize() + n * rng.gen_range(-1.0..1.0)).normalize()
        };
        let pb = Problem {
            mobile: [apex, edge, face]
                .map(|p| Element::Point(Point3::from(p)))
                .to_vec(),
            fixed: vec![
                Element::Point(seat),
                Element::Line(Line::new(on_rail, dir).unwrap()),
                Element::Plane(Plane::new(on_wall, wall).unwrap()),
            ],
            constraints: (0..3)
                .map(|k| Constraint::new(Relation::Coincident, k, k, 0.0))
                .collect(),
        };
        assert!(common::max_residual(&pb, &x) < 1e-12);
        let report = solve(&pb).unwrap();
        for s in &report.solutions {
            let res = common::max_residual(&pb, &s.representative);
            assert!(
                res < 1e-9,
                "case {case} ε {eps:e}: a pose with residual {res:e}"
            );
        }
        if !report.complete {
            continue;
        }
        let apart = |s: &pmf::Solution| {
            let d = s.representative.inverse() * x;
            d.translation.vector.norm() + d.rotation.angle()
        };
        let nearest = report
            .solutions
            .iter()
            .map(apart)
            .fold(f64::INFINITY, f64::min);
        // At a tangency a pose √(lever · miss) from the double root holds
        // every constraint within the promise (the rail near the seat's
        // sphere); behind two nested ones (the wall near the face point's
        // circle too) the fourth root.
        let lever = (face - apex).norm().max(r);
        let miss = (2.0 * r * eps + 1e-9) / lever;
        let slack = 4.0
            * lever
            * if case % 2 == 0 {
                miss.sqrt()
            } else {
                miss.sqrt().sqrt()
            };
        assert!(
            nearest < 2.0 * r * eps + slack,
            "case {case} ε {eps:e}: complete, but no pose near X* (nearest {nearest:e}); {:?}",
            report.diagnoses
        );
        checked += 1;
    }
    assert!(checked > 150, "only {checked} complete answers");
}

/// A mobile face (through its origin, normal z) 0.2 from the floor z = 0
/// and `reach` from the point (1, 2, 1): the face is level, so its height
/// is 0.2 (or −0.2) and the point's distance to it is 0.8 or 1.2 (or 1.2,
/// 0.8 below the floor), whatever the turn about z.
fn face_above_floor_at_a_distance_from_a_point(reach: f64) -> Problem {
    Problem {
        mobile: vec![Element::Plane(
            Plane::new(Point3::origin(), Vector3::z()).unwrap(),
        )],
        fixed: vec![
            Element::Plane(Plane::new(Point3::origin(), Vector3::z()).unwrap()),
            point(1.0, 2.0, 1.0),
        ],
        constraints: vec![
            Constraint::new(Relation::Distance, 0, 0, 0.2),
            Constraint::new(Relation::Distance, 0, 1, reach),
        ],
    }
}

#[test]
fn a_level_face_too_near_a_point_above_the_floor_is_proven_incompatible() {
    // Each branch's loci are two parallel planes of translations (one of
    // them the fixed point's on the turning face): apart at every turn,
    // which the rules see once the face's parallelism orients it.
    let pb = face_above_floor_at_a_distance_from_a_point(0.5);
    assert_incompatible(&pb, "a level face 0.5 from a point 1 above the floor");
}

#[test]
fn a_level_face_at_the_point_s_distance_is_every_turn_and_slide_of_one_height() {
    let pb = face_above_floor_at_a_distance_from_a_point(0.8);
    let r = solve(&pb).unwrap();
    assert_eq!(r.status, Status::UnderConstrained, "{:?}", r.diagnoses);
    assert!(r.complete, "{:?}", r.diagnoses);
    assert!(!r.solutions.is_empty());
    for s in &r.solutions {
        assert_eq!(s.dof(), 3, "{:?}", s.describe());
        // Spread instances: the face is at height 0.2 and level in each.
        for k in 0..16 {
            let p: Vec<f64> = (0..3)
                .map(|i| ((k * 3 + i) as f64 * 0.7).sin() * 2.0)
                .collect();
            let Some(x) = s.instance(&p) else { continue };
            assert!(
                common::max_residual(&pb, &x) < 1e-9,
                "{:?} at {p:?}",
                s.describe()
            );
            assert!(((x * Point3::origin()).z - 0.2).abs() < 1e-9);
            assert!((x * Vector3::z()).cross(&Vector3::z()).norm() < 1e-9);
        }
    }
}
