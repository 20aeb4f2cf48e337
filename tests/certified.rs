//! The certified search along a family of rotations (DESIGN.md 3.10),
//! checked against an independent count of the roots: a door on a hinge
//! whose lower corner rests on a sloping floor and whose handle is at a
//! given distance from a fixed point. The hinge leaves a turn θ about it
//! (and the door upside down); the floor fixes the height for each θ; the
//! distance is a condition on θ alone, with a few roots. The solver must
//! return exactly the poses of those roots, say the list is complete, and
//! call the set incompatible (complete too) when the point is out of reach.
//! And a sight line held in a face beside a look-at (two angles: the
//! family's sibling branch holds a curve of poses, this one none), whose
//! empty branch must be proven so, against a brute-force sweep.

mod common;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use pmf::{solve, Constraint, Element, Line, Plane, Problem, Relation, Status};
use std::f64::consts::PI;

/// The door's hinge axis (mobile frame), handle and lower corner.
const HANDLE: [f64; 3] = [0.8, 0.05, 1.0];
const CORNER: [f64; 3] = [0.9, 0.0, -1.0];

/// The floor's normal (world frame): sloping, so height and turn couple.
fn floor_normal() -> Vector3<f64> {
    Vector3::new(0.25, -0.4, 1.0).normalize()
}

/// The problem for a door at turn `theta`, height `s` (the pose X*), with
/// the handle `reach` from the fixed point, which lies along `dir` from the
/// handle: X* satisfies every constraint by construction.
fn door(theta: f64, s: f64, reach: f64, dir: Vector3<f64>) -> (Problem, Isometry3<f64>) {
    let x = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, s),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    );
    let handle = Point3::from(HANDLE);
    let corner = Point3::from(CORNER);
    let target = x * handle + dir.normalize() * reach;
    let floor = Plane::new(x * corner, floor_normal()).unwrap();
    let pb = Problem {
        mobile: vec![
            Element::Line(Line::new(Point3::origin(), Vector3::z()).unwrap()),
            Element::Point(handle),
            Element::Point(corner),
        ],
        fixed: vec![
            Element::Line(Line::new(Point3::origin(), Vector3::z()).unwrap()),
            Element::Point(target),
            Element::Plane(floor),
        ],
        constraints: vec![
            Constraint::new(Relation::Coincident, 0, 0, 0.0),
            Constraint::new(Relation::Distance, 1, 1, reach),
            Constraint::new(Relation::Coincident, 2, 2, 0.0),
        ],
    };
    (pb, x)
}

/// The poses of the door that satisfy the problem, found without the
/// solver: for each orientation about the hinge (upright or upside down)
/// and each of 400 000 turns, the height from the floor, then the handle's
/// distance error; each sign change refined by bisection.
fn roots_by_brute_force(pb: &Problem) -> Vec<Isometry3<f64>> {
    let (Element::Point(target), Element::Plane(floor)) = (pb.fixed[1], pb.fixed[2]) else {
        unreachable!()
    };
    let reach = pb.constraints[1].value;
    let (handle, corner) = (Point3::from(HANDLE), Point3::from(CORNER));
    let n = floor.normal.into_inner();
    let mut out = Vec::new();
    for flip in [
        Rotation3::identity(),
        Rotation3::from_axis_angle(&Vector3::x_axis(), PI),
    ] {
        let pose = |th: f64| {
            let r = Rotation3::from_axis_angle(&Vector3::z_axis(), th) * flip;
            // n·(R c + (0, 0, s) − p) = 0.
            let s = n.dot(&(floor.point.coords - r * corner.coords)) / n.z;
            Isometry3::from_parts(Translation3::new(0.0, 0.0, s), r.into())
        };
        let f = |th: f64| (pose(th) * handle - target).norm() - reach;
        let steps = 400_000;
        let at = |i: usize| -PI + 2.0 * PI * i as f64 / steps as f64;
        for i in 0..steps {
            let (mut a, mut b) = (at(i), at(i + 1));
            if f(a) == 0.0 {
                out.push(pose(a));
                continue;
            }
            if f(a).signum() == f(b).signum() {
                continue;
            }
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if f(a).signum() == f(m).signum() {
                    a = m;
                } else {
                    b = m;
                }
            }
            out.push(pose(0.5 * (a + b)));
        }
    }
    out
}

fn same_pose(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < 1e-7
        && a.rotation.angle_to(&b.rotation) < 1e-7
}

#[test]
fn a_door_on_a_hinge_has_exactly_the_roots_a_brute_force_count_finds() {
    let mut tried = 0;
    for (k, (theta, s, dir)) in [
        (0.4, 0.1, Vector3::new(1.0, 0.5, 0.2)),
        (-2.0, -0.3, Vector3::new(-0.3, 1.0, 0.0)),
        (2.9, 0.7, Vector3::new(0.0, 0.2, 1.0)),
        (-0.9, 0.0, Vector3::new(0.6, -0.6, -0.5)),
    ]
    .into_iter()
    .enumerate()
    {
        for reach in [0.3, 1.2] {
            let (pb, x) = door(theta, s, reach, dir);
            let expected = roots_by_brute_force(&pb);
            assert!(
                expected.iter().any(|y| same_pose(y, &x)),
                "case {k}: X* is a root"
            );
            let report = solve(&pb).unwrap();
            assert!(
                report.complete,
                "case {k} reach {reach}: {:?}",
                report.diagnoses
            );
            assert_eq!(
                report.solutions.len(),
                expected.len(),
                "case {k} reach {reach}: {:?}",
                report
                    .solutions
                    .iter()
                    .map(|s| s.representative)
                    .collect::<Vec<_>>()
            );
            for y in &expected {
                assert!(
                    report
                        .solutions
                        .iter()
                        .any(|s| s.dof() == 0 && same_pose(&s.representative, y)),
                    "case {k} reach {reach}: root {y:?} missing"
                );
            }
            // Found by the certified search, not by a closed form.
            assert!(
                report
                    .solutions
                    .iter()
                    .all(|s| s.notes.iter().any(|n| n.contains("certified search"))),
                "case {k} reach {reach}: {:?}",
                report
                    .solutions
                    .iter()
                    .map(|s| s.notes.to_vec())
                    .collect::<Vec<_>>()
            );
            tried += 1;
        }
    }
    assert_eq!(tried, 8);
}

#[test]
fn a_door_whose_handle_cannot_reach_the_point_is_proven_incompatible() {
    // Move the fixed point 3 m from the handle's reach along the floor.
    let (mut pb, _) = door(0.4, 0.1, 0.2, Vector3::new(1.0, 0.0, 0.0));
    if let Element::Point(p) = &mut pb.fixed[1] {
        *p = Point3::new(5.0, 0.0, 0.0);
    }
    assert!(roots_by_brute_force(&pb).is_empty());
    let report = solve(&pb).unwrap();
    assert_eq!(
        report.status,
        Status::Incompatible,
        "{:?}",
        report.diagnoses
    );
    assert!(report.complete, "{:?}", report.diagnoses);
}

/// The poses of a look-at twin (a sight line `(o, d)` through a target
/// `tp`, a point `p` at distance `rho` from `q`, a face of normal `nm`
/// parallel to a line `l`, the sight in a plane of normal `np`), swept
/// without the solver: `R d` over the whole circle normal to `np` (`n`
/// steps), the turn about it where `R nm ⊥ l` in closed form, then the
/// two places along the sight where the distance holds.
struct LookAt {
    o: Vector3<f64>,
    d: Vector3<f64>,
    tp: Vector3<f64>,
    p: Vector3<f64>,
    q: Vector3<f64>,
    rho: f64,
    nm: Vector3<f64>,
    l: Vector3<f64>,
    np: Vector3<f64>,
}

impl LookAt {
    fn of(pb: &Problem) -> LookAt {
        let find = |rel: Relation, pick: &dyn Fn(&Element, &Element) -> bool| {
            pb.constraints
                .iter()
                .find(|c| c.relation == rel && pick(&pb.mobile[c.mobile], &pb.fixed[c.fixed]))
                .unwrap()
        };
        let sight = find(Relation::Coincident, &|m, f| {
            matches!((m, f), (Element::Line(_), Element::Point(_)))
        });
        let dist = find(Relation::Distance, &|m, f| {
            matches!((m, f), (Element::Point(_), Element::Point(_)))
        });
        let par = find(Relation::Parallel, &|_, _| true);
        let held = find(Relation::Coincident, &|m, f| {
            matches!((m, f), (Element::Line(_), Element::Plane(_)))
        });
        let (Element::Line(s), Element::Point(tp)) =
            (pb.mobile[sight.mobile], pb.fixed[sight.fixed])
        else {
            unreachable!()
        };
        let (Element::Point(p), Element::Point(q)) = (pb.mobile[dist.mobile], pb.fixed[dist.fixed])
        else {
            unreachable!()
        };
        let (Element::Plane(face), Element::Line(l)) = (pb.mobile[par.mobile], pb.fixed[par.fixed])
        else {
            unreachable!()
        };
        let Element::Plane(wall) = pb.fixed[held.fixed] else {
            unreachable!()
        };
        LookAt {
            o: s.point.coords,
            d: s.dir.into_inner(),
            tp: tp.coords,
            p: p.coords,
            q: q.coords,
            rho: dist.value,
            nm: face.normal.into_inner(),
            l: l.dir.into_inner(),
            np: wall.normal.into_inner(),
        }
    }

    fn sweep(&self, n: usize) -> Vec<Isometry3<f64>> {
        let e1 = self.np.cross(&Vector3::new(0.3, -0.7, 0.2)).normalize();
        let e2 = self.np.cross(&e1);
        let mut out = Vec::new();
        for i in 0..n {
            let a = 2.0 * PI * i as f64 / n as f64;
            let w = Unit::new_normalize(e1 * a.cos() + e2 * a.sin());
            let r0 = Rotation3::rotation_between(&self.d, &w).unwrap();
            let m = r0 * self.nm;
            let (along, across) = (m.dot(&w), m - w.into_inner() * m.dot(&w));
            // (Rot(w, b) m)·l = c + A cos b + B sin b.
            let (c, ca, cb) = (
                along * w.dot(&self.l),
                across.dot(&self.l),
                w.cross(&m).dot(&self.l),
            );
            let x = -c / ca.hypot(cb);
            if x.abs() > 1.0 {
                continue;
            }
            for b in [cb.atan2(ca) + x.acos(), cb.atan2(ca) - x.acos()] {
                let r = Rotation3::from_axis_angle(&w, b) * r0;
                // The mobile point at λ along the sight: v − λ w from q.
                let v = self.tp - self.q + r * (self.p - self.o);
                let foot = v.dot(&w);
                let gap2 = self.rho * self.rho - (v - w.into_inner() * foot).norm_squared();
                if gap2 < 0.0 {
                    continue;
                }
                for lam in [foot - gap2.sqrt(), foot + gap2.sqrt()] {
                    let t = self.tp - r * self.o - w.into_inner() * lam;
                    out.push(Isometry3::from_parts(
                        Translation3::from(t),
                        UnitQuaternion::from_rotation_matrix(&r),
                    ));
                }
            }
        }
        out
    }
}

#[test]
fn a_sight_held_in_a_face_has_its_empty_branch_proven_empty() {
    use common::{practical, rng, rounded, with_extras};
    // The look-at configuration's redundant twin (seed 320 of the
    // practical timing): its sight also lies in a fixed plane.
    let (name, gen) = practical::configurations()[9];
    assert!(name.starts_with("look-at"));
    let mut r = rng(100_000 * 10 + 320);
    let (clean, x) = gen(&mut r);
    let extra = with_extras(&mut r, &clean, &x, 1);
    let pb = rounded(&mut r, &extra, 1e-11);
    let report = solve(&pb).unwrap();
    assert!(report.complete, "{:?}", report.diagnoses);
    assert!(
        report
            .diagnoses
            .iter()
            .any(|d| d.status == Status::Incompatible && d.reason.contains("certified search")),
        "{:?}",
        report.diagnoses
    );
    let swept = LookAt::of(&pb).sweep(4000);
    assert!(swept.len() > 1000, "{}", swept.len());
    assert!(swept.iter().any(|y| common::same_pose(y, &x, 1e-2)));
    for y in &swept {
        assert!(common::max_residual(&pb, y) < 1e-9);
        // Where the sight touches the sphere the translation moves as a
        // square root of the rotation's rounding: 1e-5.
        assert!(
            report.solutions.iter().any(|s| s
                .project(y, None)
                .is_some_and(|(_, z)| common::same_pose(&z, y, 1e-5))),
            "pose {y:?} not in {:?}",
            report
                .solutions
                .iter()
                .map(|s| s.describe())
                .collect::<Vec<_>>()
        );
    }
}

/// A frame of three rods (mobile lines): the first through a ring at
/// `rings[0]`, the second through a ring at `rings[1]`, the third lying on a
/// table (`table`). Each rod through a ring is two equations on the
/// translation, the rod on the table one on the rotation and one on the
/// translation: isolated poses, none in closed form.
struct Rods {
    rods: [(Point3<f64>, Vector3<f64>); 3],
    rings: [Point3<f64>; 2],
    table: (Point3<f64>, Vector3<f64>),
}

impl Rods {
    /// The rods at pose `x`, the rings at the given points along the
    /// first two, the table through the third, tilted about it.
    fn at(x: &Isometry3<f64>) -> Rods {
        let rods = [
            (
                Point3::new(-0.34, -0.51, -0.58),
                Vector3::new(-0.20, -0.94, 0.26),
            ),
            (
                Point3::new(0.55, -0.22, -0.19),
                Vector3::new(0.03, -0.52, 0.85),
            ),
            (
                Point3::new(-0.15, 0.20, 0.75),
                Vector3::new(0.35, 0.93, 0.11),
            ),
        ]
        .map(|(o, d)| (o, d.normalize()));
        let on = |(o, d): (Point3<f64>, Vector3<f64>), s: f64| x * (o + d * s);
        let across = (x * rods[2].1)
            .cross(&Vector3::new(0.1, -0.2, 1.0))
            .normalize();
        Rods {
            rods,
            rings: [on(rods[0], 0.7), on(rods[1], -0.4)],
            table: (on(rods[2], 0.3), across),
        }
    }

    fn problem(&self) -> Problem {
        let line = |(o, d): (Point3<f64>, Vector3<f64>)| Element::Line(Line::new(o, d).unwrap());
        Problem {
            mobile: self.rods.iter().map(|&r| line(r)).collect(),
            fixed: vec![
                Element::Point(self.rings[0]),
                Element::Point(self.rings[1]),
                Element::Plane(Plane::new(self.table.0, self.table.1).unwrap()),
            ],
            constraints: (0..3)
                .map(|k| Constraint::new(Relation::Coincident, k, k, 0.0))
                .collect(),
        }
    }

    /// The equations at pose `x`, written from the definitions: each
    /// ring on its rod (`(p − X o) × X d = 0`), the third rod's point and
    /// direction in the table.
    fn equations(&self, x: &Isometry3<f64>) -> Vec<f64> {
        let mut g = Vec::with_capacity(8);
        for (ring, &(o, d)) in self.rings.iter().zip(&self.rods) {
            g.extend((ring - x * o).cross(&(x * d)).iter());
        }
        let ((o, d), (q, n)) = (self.rods[2], self.table);
        g.push(n.dot(&(x * o - q)));
        g.push(n.dot(&(x * d)));
        g
    }

    /// Every pose a damped Gauss–Newton reaches from `starts` random
    /// poses (residual below 1e-11), one of each: an independent sample of
    /// the roots, not a proof.
    fn roots_by_descent(&self, starts: usize) -> Vec<Isometry3<f64>> {
        let mut r = common::rng(7);
        let mut out: Vec<Isometry3<f64>> = Vec::new();
        for _ in 0..starts {
            let mut x = common::pose(&mut r);
            for _ in 0..200 {
                let g = nalgebra::DVector::from_vec(self.equations(&x));
                let mut j = nalgebra::DMatrix::zeros(g.len(), 6);
                for k in 0..6 {
                    let mut dx = [0.0; 6];
                    dx[k] = 1e-7;
                    let gk = nalgebra::DVector::from_vec(self.equations(&nudged(&x, &dx)));
                    j.set_column(k, &((gk - &g) / 1e-7));
                }
                let jt = j.transpose();
                let a = &jt * &j + nalgebra::DMatrix::identity(6, 6) * 1e-9;
                let Some(step) = a.cholesky().map(|c| c.solve(&(-(&jt * &g)))) else {
                    break;
                };
                let step: Vec<f64> = step.iter().map(|v| v.clamp(-0.3, 0.3)).collect();
                x = nudged(&x, &step.try_into().unwrap());
            }
            let worst = self
                .equations(&x)
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            if worst < 1e-11 && !out.iter().any(|y| same_pose(y, &x)) {
                out.push(x);
            }
        }
        out
    }
}

/// Pose `x` moved by `dx` (translation, then a turn by the rotation vector).
fn nudged(x: &Isometry3<f64>, dx: &[f64; 6]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(x.translation.vector + Vector3::new(dx[0], dx[1], dx[2])),
        UnitQuaternion::from_scaled_axis(Vector3::new(dx[3], dx[4], dx[5])) * x.rotation,
    )
}

#[test]
fn three_rods_through_two_rings_and_on_a_table_have_every_root_proven() {
    for (k, axis) in [
        Vector3::new(-0.66, 0.39, -0.05),
        Vector3::new(0.2, 0.9, -0.4),
        Vector3::new(0.0, 0.0, 1.0),
    ]
    .into_iter()
    .enumerate()
    {
        let x = Isometry3::from_parts(
            Translation3::new(0.37, 0.96, -0.01),
            UnitQuaternion::from_scaled_axis(axis * (1.0 + 0.4 * k as f64)),
        );
        let rods = Rods::at(&x);
        let pb = rods.problem();
        let report = solve(&pb).unwrap();
        // Proven: the certified search left no interval of the rotation
        // undecided (before, the loci that turn with the rods left every
        // translation open along them, and the list was not complete).
        assert!(report.complete, "case {k}: {:?}", report.diagnoses);
        let poses: Vec<Isometry3<f64>> =
            report.solutions.iter().map(|s| s.representative).collect();
        assert!(report.solutions.iter().all(|s| s.dof() == 0), "case {k}");
        for y in &poses {
            let worst = rods.equations(y).iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(worst < 1e-9, "case {k}: {y:?} misses by {worst:e}");
            assert!(common::max_residual(&pb, y) < 1e-9, "case {k}");
        }
        assert!(
            poses.iter().any(|y| same_pose(y, &x)),
            "case {k}: X* missing"
        );
        let sampled = rods.roots_by_descent(300);
        assert!(
            sampled.len() >= 2,
            "case {k}: {} roots sampled",
            sampled.len()
        );
        for y in &sampled {
            assert!(
                poses.iter().any(|p| same_pose(p, y)),
                "case {k}: a root the descent reached is missing: {y:?}"
            );
        }
    }
}

/// The benchmark's edge in a face, point on a face, face at a distance
/// from a point and axis through a pin (`benches/tasks/
/// edge_face_axis_twelve_poses.yaml`): a cone of rotations the rules
/// leave whole, searched over both its parameters. Each of the 12 poses
/// returned holds every constraint (checked by the tests' own
/// evaluation), they are distinct, the reference pose the task was built
/// from is one of them, and the list is proven complete.
#[test]
fn an_edge_in_a_face_with_an_axis_through_a_pin_has_twelve_poses_all_proven() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches/tasks/edge_face_axis_twelve_poses.yaml");
    let task = pmf::task::Task::load(&path).unwrap();
    let compiled = task.compile("edge_face_axis_twelve_poses.yaml").unwrap();
    let (pb, x) = (&compiled.problem, compiled.reference.unwrap());
    assert!(common::max_residual(pb, &x) < 1e-12);
    let rep = solve(pb).unwrap();
    assert!(rep.complete, "{:?}", rep.diagnoses);
    assert_eq!(rep.status, Status::WellConstrained, "{:?}", rep.diagnoses);
    let poses: Vec<Isometry3<f64>> = rep
        .solutions
        .iter()
        .map(|s| s.instance(&[]).unwrap())
        .collect();
    assert_eq!(poses.len(), 12);
    for (k, p) in poses.iter().enumerate() {
        assert!(common::max_residual(pb, p) < 1e-9, "pose {k}: {p:?}");
        for q in &poses[..k] {
            assert!(!same_pose(p, q), "pose {k} twice");
        }
    }
    assert!(
        poses.iter().any(|p| same_pose(p, &x)),
        "the reference is missing"
    );
}
