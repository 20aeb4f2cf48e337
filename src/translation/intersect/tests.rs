//! The closed forms, each against the geometry it should give.
use super::*;

fn plane(n: [f64; 3], c: f64) -> Locus {
    Locus::Plane {
        n: V::from(n).normalize(),
        c,
    }
}

fn sphere(c: [f64; 3], r: f64) -> Locus {
    Locus::Sphere { c: V::from(c), r }
}

fn run(loci: &[Locus]) -> Result<Pieces, TransFail> {
    let mut out = Pieces::new();
    intersect_into(loci.iter().copied(), &mut out).map(|()| out)
}

fn points(p: &Pieces) -> Vec<V> {
    p.iter()
        .map(|x| match x {
            Piece::Point(t) => *t,
            other => panic!("not a point: {other:?}"),
        })
        .collect()
}

#[test]
fn plane_plane_is_their_line() {
    let p = run(&[plane([0.0, 0.0, 1.0], 1.0), plane([0.0, 1.0, 0.0], 2.0)]).unwrap();
    let [Piece::Line { o, d }] = p.as_slice() else {
        panic!("{p:?}")
    };
    assert!((o - V::new(0.0, 2.0, 1.0)).dot(&V::y()).abs() < 1e-12);
    assert!((o.z - 1.0).abs() < 1e-12 && d.x.abs() > 1.0 - 1e-12);
}

#[test]
fn parallel_planes_apart_are_inconsistent() {
    let e = run(&[plane([0.0, 0.0, 1.0], 1.0), plane([0.0, 0.0, 1.0], 2.0)]).unwrap_err();
    assert!(
        matches!(e, TransFail::Inconsistent { which: 1, .. }),
        "{e:?}"
    );
}

#[test]
fn plane_sphere_is_a_circle_and_a_far_plane_misses() {
    let p = run(&[plane([0.0, 0.0, 1.0], 0.6), sphere([0.0, 0.0, 0.0], 1.0)]).unwrap();
    let [Piece::Circle { c, r, .. }] = p.as_slice() else {
        panic!("{p:?}")
    };
    assert!((c - V::new(0.0, 0.0, 0.6)).norm() < 1e-12 && (r - 0.8).abs() < 1e-12);
    let e = run(&[plane([0.0, 0.0, 1.0], 1.5), sphere([0.0, 0.0, 0.0], 1.0)]).unwrap_err();
    assert_eq!(e, TransFail::Empty);
}

#[test]
fn three_spheres_meet_in_two_points_symmetric_about_their_centres_plane() {
    // Trilateration: centres on z = 0, the points at ±z.
    let x = V::new(0.3, 0.2, 0.5);
    let cs = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let loci: Vec<Locus> = cs
        .iter()
        .map(|c| sphere(*c, (x - V::from(*c)).norm()))
        .collect();
    let p = points(&run(&loci).unwrap());
    assert_eq!(p.len(), 2);
    assert!(p.iter().any(|t| (t - x).norm() < 1e-9));
    assert!(p.iter().any(|t| (t - V::new(x.x, x.y, -x.z)).norm() < 1e-9));
}

#[test]
fn line_cylinder_meet_in_two_points() {
    // The x axis against a cylinder of radius 1 about the z axis.
    let line = Locus::Line {
        p: V::zeros(),
        d: V::x(),
    };
    let cyl = Locus::Cylinder {
        a: V::zeros(),
        d: V::z(),
        r: 1.0,
    };
    let mut p = points(&run(&[line, cyl]).unwrap());
    p.sort_by(|a, b| a.x.total_cmp(&b.x));
    assert!((p[0] + V::x()).norm() < 1e-12 && (p[1] - V::x()).norm() < 1e-12);
}

#[test]
fn plane_and_a_cylinder_parallel_to_it_are_two_lines_and_an_oblique_one_an_ellipse() {
    let axis_x = Locus::Cylinder {
        a: V::zeros(),
        d: V::x(),
        r: 1.0,
    };
    let p = run(&[plane([0.0, 0.0, 1.0], 0.6), axis_x]).unwrap();
    assert_eq!(p.len(), 2);
    for piece in &p {
        let Piece::Line { o, d } = piece else {
            panic!("{piece:?}")
        };
        assert!((o.y.abs() - 0.8).abs() < 1e-12 && (o.z - 0.6).abs() < 1e-12);
        assert!(d.x.abs() > 1.0 - 1e-12);
    }
    let tilted = Locus::Cylinder {
        a: V::zeros(),
        d: V::new(0.0, 0.6, 0.8),
        r: 1.0,
    };
    let p = run(&[plane([0.0, 0.0, 1.0], 0.0), tilted]).unwrap();
    let [Piece::Ellipse { a, b, .. }] = p.as_slice() else {
        panic!("{p:?}")
    };
    assert!((a - 1.25).abs() < 1e-12 && (b - 1.0).abs() < 1e-12);
}

#[test]
fn concentric_spheres_of_different_radii_are_inconsistent() {
    let e = run(&[sphere([1.0, 2.0, 3.0], 1.0), sphere([1.0, 2.0, 3.0], 3.0)]).unwrap_err();
    assert!(matches!(e, TransFail::Inconsistent { .. }), "{e:?}");
}

#[test]
fn a_sphere_with_a_cylinder_it_misses_is_empty() {
    let cyl = Locus::Cylinder {
        a: V::new(0.0, 0.0, 5.0),
        d: V::x(),
        r: 1.0,
    };
    // The axis passes 5 from the centre: 3 between the surfaces.
    let e = run(&[sphere([0.0, 0.0, 0.0], 1.0), cyl]).unwrap_err();
    assert_eq!(e, TransFail::Empty);
}

#[test]
fn an_ellipse_projection_is_the_nearest_point_with_its_parameter_in_range() {
    use std::f64::consts::{PI, TAU};
    // Long and thin (a plane nearly along a cylinder's axis, as the fuzz
    // found it: Newton on the angle crossed ±π and, from inside near the
    // far end, converged to a farther point), either axis the longer, and
    // nearly a circle; points inside and out, on the axes and the centre.
    for (a, b) in [(46.7, 2.96), (2.96, 46.7), (1.0, 1.0 + 1e-12), (3.0, 2.0)] {
        let e = Piece::Ellipse {
            c: V::zeros(),
            a,
            b,
            e1: V::x(),
            e2: V::y(),
        };
        let samples: Vec<V> = (0..40000)
            .map(|i| e.at(&[f64::from(i) / 40000.0 * TAU]))
            .collect();
        let mut points = vec![
            V::zeros(),
            V::new(0.0, 0.5 * b, 0.2),
            V::new(0.5 * a, 0.0, 0.0),
        ];
        for i in 0..24 {
            for r in [0.1, 0.6, 0.93, 0.999, 1.0, 1.2, 3.0] {
                let phi = f64::from(i) / 24.0 * TAU + 0.01;
                points.push(V::new(r * a * phi.cos(), r * b * phi.sin(), 1.0));
            }
        }
        for t in points {
            let (p, at) = e.project(&t);
            assert!((-PI..=PI).contains(&p[0]), "{a}×{b}: {t:?}: φ = {}", p[0]);
            assert!((e.at(&p) - at).norm() < 1e-12);
            let d = (at - t).norm();
            let nearest = samples
                .iter()
                .map(|q| (q - t).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(d <= nearest + 1e-9, "{a}×{b}: {t:?}: {d} > {nearest}");
        }
    }
}

#[test]
fn a_conics_samples_from_the_table_are_its_points_at_the_sample_angles() {
    // Bit for bit: the roots on a circle or an ellipse are sought from the
    // same samples as when each was evaluated at its angle.
    let circle = run(&[plane([0.3, -0.2, 1.0], 0.4), sphere([0.1, 0.2, 0.3], 1.3)]).unwrap();
    let tilted = Locus::Cylinder {
        a: V::new(0.2, -0.1, 0.0),
        d: V::new(0.0, 0.6, 0.8),
        r: 0.7,
    };
    let ellipse = run(&[plane([0.1, 0.0, 1.0], 0.2), tilted]).unwrap();
    for piece in [circle[0], ellipse[0]] {
        assert!(
            matches!(piece, Piece::Circle { .. } | Piece::Ellipse { .. }),
            "{piece:?}"
        );
        for (i, &(c, s)) in turn_samples().iter().enumerate() {
            let phi = -PI + TAU * i as f64 / ROOT_SAMPLES as f64;
            assert_eq!(
                piece.conic_at(c, s),
                Some(piece.at(&[phi])),
                "{piece:?} at {phi}"
            );
        }
    }
    assert_eq!(Piece::Point(V::zeros()).conic_at(1.0, 0.0), None);
}
