//! The paper's rules (§2.2) with their expected outcomes.
use super::*;
use crate::geometry::{Line, Plane};
use nalgebra::{Point3, Vector3};
use std::f64::consts::FRAC_PI_2;

fn pp(p: [f64; 3], n: [f64; 3]) -> Plane {
    Plane::new(Point3::from(p), Vector3::from(n)).unwrap()
}

fn point_plane(pm: [f64; 3], pf: Plane, src: usize) -> Tagged<Translational> {
    Tagged {
        c: Translational::PointPlane {
            pm: Point3::from(pm),
            pf,
        },
        src: Sources::one(src),
    }
}

fn run(trans: Vec<Tagged<Translational>>) -> Vec<(Outcome, Branch)> {
    let mut out = Vec::new();
    let mut start = Branch {
        trans: trans.into(),
        ..Branch::default()
    };
    combine(&mut start, &mut Vec::new(), |o, b| out.push((o, b.clone())));
    out
}

fn alive(v: &[(Outcome, Branch)]) -> &Branch {
    match v {
        [(Outcome::Alive, b)] => b,
        other => panic!("expected one live branch, got {other:?}"),
    }
}

const SIGMA: [f64; 3] = [0.0, 0.0, 1.0];

#[test]
fn parallel_planes_closer_points_than_planes_are_incompatible() {
    // dm = 0.1 < df = 0.3.
    let out = run(vec![
        point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
        point_plane([0.1, 0.0, 0.0], pp([0.0, 0.0, 0.3], SIGMA), 1),
    ]);
    match &out[..] {
        [(Outcome::Incompatible { conflict, .. }, _)] => {
            assert_eq!(conflict.indices(), vec![0, 1])
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn parallel_planes_give_implicit_angle_acos_df_over_dm() {
    // dm = 0.5 ≥ df = 0.3 > 0: a(u_PQ, n_Σ→Π, acos(0.6)).
    let out = run(vec![
        point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
        point_plane([0.5, 0.0, 0.0], pp([0.0, 0.0, 0.3], [0.0, 0.0, -1.0]), 1),
    ]);
    let b = alive(&out);
    assert_eq!(b.trans.len(), 1);
    assert_eq!(b.rot.len(), 1);
    let r = b.rot[0].c;
    assert!((r.um.into_inner() - Vector3::x()).norm() < 1e-12);
    assert!((r.uf.into_inner() - Vector3::z()).norm() < 1e-12);
    assert!((r.alpha - 0.6f64.acos()).abs() < 1e-12);
}

#[test]
fn same_plane_distinct_points_give_a_right_angle() {
    // dm > df = 0: a(u_PQ, nΣ, π/2).
    let out = run(vec![
        point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
        point_plane([0.0, 0.2, 0.0], pp([1.0, 1.0, 0.0], SIGMA), 1),
    ]);
    let b = alive(&out);
    assert!((b.rot[0].c.alpha - FRAC_PI_2).abs() < 1e-12);
}

#[test]
fn same_point_same_plane_is_redundant() {
    // dm = df = 0.
    let out = run(vec![
        point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
        point_plane([0.0; 3], pp([2.0, 0.0, 0.0], SIGMA), 1),
    ]);
    let b = alive(&out);
    assert_eq!(b.trans.len(), 1);
    assert!(b.rot.is_empty());
    assert_eq!(&b.redundant[..], &[1]);
}

#[test]
fn one_point_on_two_crossing_planes_is_on_their_line() {
    // Σ ∦ Π, dm = 0: substitution by d(Pm, Lf, 0).
    let out = run(vec![
        point_plane([0.1, 0.0, 0.0], pp([0.0; 3], SIGMA), 0),
        point_plane([0.1, 0.0, 0.0], pp([0.0, 0.5, 0.0], [0.0, 1.0, 0.0]), 1),
    ]);
    let b = alive(&out);
    match b.trans[..] {
        [Tagged {
            c: Translational::PointLine { lf, r, .. },
            ref src,
        }] => {
            assert_eq!(r, 0.0);
            assert!(lf.dir.cross(&Vector3::x()).norm() < 1e-12);
            assert!(lf.distance_to(&Point3::new(7.0, 0.5, 0.0)) < 1e-12);
            assert_eq!(src.indices(), vec![0, 1]);
        }
        ref other => panic!("{other:?}"),
    }
}

#[test]
fn distinct_points_on_crossing_planes_give_nothing_new() {
    // Σ ∦ Π, dm ≠ 0.
    let out = run(vec![
        point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
        point_plane([0.3, 0.0, 0.0], pp([0.0; 3], [0.0, 1.0, 0.0]), 1),
    ]);
    let b = alive(&out);
    assert_eq!(b.trans.len(), 2);
    assert!(b.rot.is_empty());
}

fn point_point(pm: [f64; 3], pf: [f64; 3], r: f64, src: usize) -> Tagged<Translational> {
    Tagged {
        c: Translational::PointPoint {
            pm: Point3::from(pm),
            pf: Point3::from(pf),
            r,
        },
        src: Sources::one(src),
    }
}

#[test]
fn two_point_coincidences_with_mismatched_lengths_are_incompatible() {
    let out = run(vec![
        point_point([0.0; 3], [0.0; 3], 0.0, 0),
        point_point([0.1, 0.0, 0.0], [0.2, 0.0, 0.0], 0.0, 1),
    ]);
    match &out[..] {
        [(Outcome::Incompatible { conflict, .. }, _)] => {
            assert_eq!(conflict.indices(), vec![0, 1])
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn two_point_coincidences_with_equal_lengths_align_the_segments() {
    let out = run(vec![
        point_point([0.0; 3], [1.0, 1.0, 1.0], 0.0, 0),
        point_point([0.1, 0.0, 0.0], [1.0, 1.1, 1.0], 0.0, 1),
    ]);
    let b = alive(&out);
    assert!(b.rot[0].c.is_parallel());
    assert!((b.rot[0].c.uf.into_inner() - Vector3::y()).norm() < 1e-12);
}

#[test]
fn pinned_point_and_point_distance_give_the_law_of_cosines_angle() {
    // |PQ| = 0.3, |AB| = 0.4, d(Q, B) = 0.5: right angle.
    let out = run(vec![
        point_point([0.0; 3], [0.0; 3], 0.0, 0),
        point_point([0.3, 0.0, 0.0], [0.0, 0.4, 0.0], 0.5, 1),
    ]);
    let b = alive(&out);
    assert!((b.rot[0].c.alpha - FRAC_PI_2).abs() < 1e-12);
}

fn fixed_point_on_mobile_line(
    o: [f64; 3],
    d: [f64; 3],
    pf: [f64; 3],
    src: usize,
) -> Tagged<Translational> {
    Tagged {
        c: Translational::LinePoint {
            lm: Line::new(Point3::from(o), Vector3::from(d)).unwrap(),
            pf: Point3::from(pf),
            r: 0.0,
        },
        src: Sources::one(src),
    }
}

#[test]
fn a_fixed_point_on_a_mobile_line_off_the_pin_turns_the_line_s_two_points_onto_it() {
    // P = A = origin; the line y = 1 (z = 0) is 1 from P; F = (0, 0, √2)
    // is √2 from A: the line's points (±1, 1, 0), √2 from P, go to F.
    let out = run(vec![
        point_point([0.0; 3], [0.0; 3], 0.0, 0),
        fixed_point_on_mobile_line([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2f64.sqrt()], 1),
    ]);
    assert_eq!(out.len(), 2, "{out:?}");
    let mut xs: Vec<f64> = out
        .iter()
        .map(|(o, b)| {
            assert!(matches!(o, Outcome::Alive), "{o:?}");
            assert!(b
                .trans
                .iter()
                .all(|t| matches!(t.c, Translational::PointPoint { .. })));
            let rc = &b.rot[0].c;
            assert!(rc.is_parallel());
            assert!((rc.uf.into_inner() - Vector3::z()).norm() < 1e-12);
            // The rotated vector is the one from P to a point of the line √2 away.
            let u = rc.um.into_inner() * 2f64.sqrt();
            assert!((u.y - 1.0).abs() < 1e-12 && u.z.abs() < 1e-12, "{u:?}");
            u.x
        })
        .collect();
    xs.sort_by(f64::total_cmp);
    assert!(
        (xs[0] + 1.0).abs() < 1e-12 && (xs[1] - 1.0).abs() < 1e-12,
        "{xs:?}"
    );
}

#[test]
fn a_mobile_line_farther_from_the_pin_than_the_fixed_point_is_incompatible() {
    // The line is 1 from P; F is 0.5 from A: no point of the line can reach it.
    let out = run(vec![
        point_point([0.0; 3], [0.0; 3], 0.0, 0),
        fixed_point_on_mobile_line([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.5], 1),
    ]);
    match &out[..] {
        [(Outcome::Incompatible { conflict, miss, .. }, _)] => {
            assert_eq!(conflict.iter().collect::<Vec<_>>(), vec![0, 1]);
            assert!((miss - 0.5).abs() < 1e-12, "{miss}");
        }
        other => panic!("{other:?}"),
    }
}

/// A branch whose mobile plane (through the origin, normal z) a
/// parallelism keeps level (input 2): the mobile point (0, 0, 0.5) on the
/// fixed plane z = 0 (input 0), and fixed point `q` on the mobile plane
/// (input 1).
fn level_plane_through(q: [f64; 3]) -> Vec<(Outcome, Branch)> {
    let z = Vector3::z_axis();
    let mut start = Branch {
        trans: vec![
            point_plane([0.0, 0.0, 0.5], pp([0.0; 3], [0.0, 0.0, 1.0]), 0),
            Tagged {
                c: Translational::PlanePoint {
                    pm: pp([0.0; 3], [0.0, 0.0, 1.0]),
                    pf: Point3::from(q),
                },
                src: Sources::one(1),
            },
        ]
        .into(),
        rot: vec![Tagged {
            c: Rotational::new(z, z, 0.0),
            src: Sources::one(2),
        }]
        .into(),
        ..Branch::default()
    };
    let mut out = Vec::new();
    combine(&mut start, &mut Vec::new(), |o, b| out.push((o, b.clone())));
    out
}

#[test]
fn a_fixed_point_on_a_mobile_plane_a_parallelism_levels_is_a_plane_that_does_not_turn() {
    // The point puts the mobile plane at z = −0.5, the fixed point at z = 1:
    // no rotation about z reconciles them, which the loci (one of them
    // turning with the rotation) alone leave to a search.
    match &level_plane_through([3.0, 4.0, 1.0])[..] {
        [(Outcome::Incompatible { conflict, miss, .. }, _)] => {
            assert_eq!(conflict.indices(), vec![0, 1, 2]);
            // Taken on the other constraint's point: one point on two
            // parallel planes 1.5 apart.
            assert!((miss - 1.5).abs() < 1e-12, "{miss}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_level_plane_through_its_fixed_point_names_only_the_repeated_height_redundant() {
    // The fixed point at z = −0.5: both fix the same height; the angle the
    // pair implies is the parallelism again. Only the second height is
    // redundant: the parallelism and the first still hold the branch.
    let out = level_plane_through([3.0, 4.0, -0.5]);
    let b = alive(&out);
    assert_eq!(b.trans.len(), 1);
    assert_eq!(b.rot.len(), 1);
    assert_eq!(b.redundant.to_vec(), vec![1]);
}

/// Rails and a line through points (two points on two lines, a point on
/// a line and one at a distance from it, and their duals), solved end to
/// end from a pose sampled at random that satisfies them by construction.
mod rails {
    use crate::geometry::{Element, Line};
    use crate::solver::max_residual;
    use crate::{solve, Constraint, Problem, Relation, SolveReport, Status};
    use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
    use rand::{Rng, SeedableRng};

    type Rng8 = rand_chacha::ChaCha8Rng;

    fn v(g: &mut Rng8) -> Vector3<f64> {
        Vector3::new(
            g.gen_range(-1.0..1.0),
            g.gen_range(-1.0..1.0),
            g.gen_range(-1.0..1.0),
        )
    }

    fn line(p: Point3<f64>, d: Vector3<f64>) -> Line {
        Line::new(p, d).unwrap()
    }

    fn pose(g: &mut Rng8) -> Isometry3<f64> {
        let axis = Unit::new_normalize(v(g));
        Isometry3::from_parts(
            Translation3::from(v(g)),
            UnitQuaternion::from_axis_angle(&axis, g.gen_range(-3.0..3.0)),
        )
    }

    /// The answer is complete, in closed form, of `dof`, holds `x`, and
    /// every solution and some instances of each satisfy every
    /// constraint; the rule `why` made it so.
    fn holds(pb: &Problem, x: &Isometry3<f64>, dof: usize, why: &str) -> SolveReport {
        let rep = holds_near_degenerate(pb, x, dof, why);
        assert!(rep.complete, "{:?}", rep.diagnoses);
        rep
    }

    /// [`holds`], not claimed complete: near a degenerate configuration
    /// (lines parallel to rounding) the rules decide with a tolerance.
    fn holds_near_degenerate(
        pb: &Problem,
        x: &Isometry3<f64>,
        dof: usize,
        why: &str,
    ) -> SolveReport {
        assert!(max_residual(pb, x) < 1e-12);
        let rep = solve(pb).unwrap();
        assert!(!rep.solutions.is_empty());
        let mut near = false;
        for s in &rep.solutions {
            assert_eq!(s.method(), "symbolic", "{:?}", s.describe());
            assert_eq!(s.dof(), dof, "{:?}", s.describe());
            assert!(s.notes.iter().any(|n| n.starts_with(why)), "{:?}", s.notes);
            assert!(max_residual(pb, &s.representative) < 1e-9);
            for k in 0..8 {
                let p: Vec<f64> = (0..dof).map(|i| 0.37 * (k + i) as f64 - 1.1).collect();
                if let Some(y) = s.instance(&p) {
                    assert!(max_residual(pb, &y) < 1e-9, "{:?}", s.describe());
                }
            }
            if let Some((_, y)) = s.project(x, None) {
                let twist = (y.translation.vector - x.translation.vector).norm()
                    + y.rotation.angle_to(&x.rotation);
                near |= twist < 1e-7;
            }
        }
        assert!(near, "X* is in no solution");
        rep
    }

    #[test]
    fn a_rod_s_ends_on_two_crossing_rails_are_at_an_angle_to_their_normal() {
        let mut g = Rng8::seed_from_u64(11);
        for _ in 0..60 {
            let x = pose(&mut g);
            let (p, q) = (Point3::from(v(&mut g)), Point3::from(v(&mut g)));
            let pb = Problem {
                mobile: vec![Element::Point(p), Element::Point(q)],
                fixed: vec![
                    Element::Line(line(x * p, v(&mut g))),
                    Element::Line(line(x * q, v(&mut g))),
                ],
                constraints: vec![
                    Constraint::new(Relation::Coincident, 0, 0, 0.0),
                    Constraint::new(Relation::Coincident, 1, 1, 0.0),
                ],
            };
            let rep = holds(&pb, &x, 2, "two mobile points on two crossing fixed lines");
            // Rails farther apart than the rod is long: incompatible.
            let (Element::Line(l1), Element::Line(l2)) = (pb.fixed[0], pb.fixed[1]) else {
                unreachable!()
            };
            let n = l1.dir.cross(&l2.dir).normalize();
            let h = n.dot(&(l2.point - l1.point));
            let mut apart = pb.clone();
            apart.fixed[1] = Element::Line(line(
                l2.point + n * (((q - p).norm() + 0.01) * h.signum() - h),
                l2.dir.into_inner(),
            ));
            let far = solve(&apart).unwrap();
            assert_eq!(far.status, Status::Incompatible, "{far:?}");
            assert!(far.complete && rep.complete);
        }
    }

    #[test]
    fn a_rod_s_ends_on_two_parallel_rails_keep_its_direction() {
        let mut g = Rng8::seed_from_u64(12);
        for k in 0..60 {
            let x = pose(&mut g);
            let (p, q) = (Point3::from(v(&mut g)), Point3::from(v(&mut g)));
            let d = v(&mut g);
            // Exactly parallel, or as CAD rounding leaves it.
            let d2 = if k % 2 == 0 { d } else { d + v(&mut g) * 1e-12 };
            let pb = Problem {
                mobile: vec![Element::Point(p), Element::Point(q)],
                fixed: vec![
                    Element::Line(line(x * p, d)),
                    Element::Line(line(x * q, d2)),
                ],
                constraints: vec![
                    Constraint::new(Relation::Coincident, 0, 0, 0.0),
                    Constraint::new(Relation::Coincident, 1, 1, 0.0),
                ],
            };
            let why = "two mobile points on two parallel fixed lines";
            if k % 2 == 0 {
                holds(&pb, &x, 2, why);
            } else {
                holds_near_degenerate(&pb, &x, 2, why);
            }
        }
    }

    #[test]
    fn two_fixed_points_on_two_mobile_lines_fix_their_normal_s_angle() {
        let mut g = Rng8::seed_from_u64(13);
        for k in 0..80 {
            let x = pose(&mut g);
            let (m1, m2) = (
                line(Point3::from(v(&mut g)), v(&mut g)),
                line(Point3::from(v(&mut g)), v(&mut g)),
            );
            let m2 = if k % 2 == 0 {
                m2
            } else {
                line(m2.point, m1.dir.into_inner())
            };
            let on = |l: &Line, s: f64| x * (l.point + l.dir.into_inner() * s);
            let pb = Problem {
                mobile: vec![Element::Line(m1), Element::Line(m2)],
                fixed: vec![Element::Point(on(&m1, 0.3)), Element::Point(on(&m2, -0.6))],
                constraints: vec![
                    Constraint::new(Relation::Coincident, 0, 0, 0.0),
                    Constraint::new(Relation::Coincident, 1, 1, 0.0),
                ],
            };
            let why = if k % 2 == 0 {
                "two fixed points on two crossing mobile lines"
            } else {
                "two fixed points on two parallel mobile lines"
            };
            holds(&pb, &x, 2, why);
        }
    }

    #[test]
    fn a_point_on_a_line_and_one_at_a_distance_from_it_fix_their_angle() {
        let mut g = Rng8::seed_from_u64(14);
        for _ in 0..60 {
            let x = pose(&mut g);
            let (p, q) = (Point3::from(v(&mut g)), Point3::from(v(&mut g)));
            let l = line(x * p, v(&mut g));
            let r = l.distance_to(&(x * q));
            let pb = Problem {
                mobile: vec![Element::Point(p), Element::Point(q)],
                fixed: vec![Element::Line(l)],
                constraints: vec![
                    Constraint::new(Relation::Coincident, 0, 0, 0.0),
                    Constraint::new(Relation::Distance, 1, 0, r),
                ],
            };
            holds(
                &pb,
                &x,
                3,
                "mobile point on a fixed line, another at a distance",
            );
            // A distance beyond the points' own: incompatible, complete.
            let mut far = pb.clone();
            far.constraints[1].value = (q - p).norm() + 0.01;
            let rep = solve(&far).unwrap();
            assert_eq!(rep.status, Status::Incompatible, "{rep:?}");
            assert!(rep.complete);
        }
    }

    #[test]
    fn a_line_through_a_point_and_at_a_distance_from_another_fixes_its_angle() {
        let mut g = Rng8::seed_from_u64(15);
        for _ in 0..60 {
            let x = pose(&mut g);
            let m = line(Point3::from(v(&mut g)), v(&mut g));
            let a = x * (m.point + m.dir.into_inner() * 0.4);
            let b = Point3::from(v(&mut g));
            let r = m.transformed(&x).distance_to(&b);
            let pb = Problem {
                mobile: vec![Element::Line(m)],
                fixed: vec![Element::Point(a), Element::Point(b)],
                constraints: vec![
                    Constraint::new(Relation::Coincident, 0, 0, 0.0),
                    Constraint::new(Relation::Distance, 0, 1, r),
                ],
            };
            holds(
                &pb,
                &x,
                3,
                "fixed point on a mobile line, another at a distance",
            );
        }
    }
}
