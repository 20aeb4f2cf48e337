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
