//! How far apart two translational loci are: the distance between their
//! nearest points, in closed form. A rule that finds two loci disjoint
//! reports it, and a gap wide enough against the task's extent proves the
//! branch incompatible without the numeric stage's search
//! (`solver::branch`).
//!
//! Directions are parallel as the rules decide it (within
//! [`ANGULAR_EPS`]): two planes that close to parallel are a gap apart,
//! not meeting far away, as the intersection treats them.

use arrayvec::ArrayVec;
use nalgebra::Vector3;

use super::{intersect_into, Piece, Pieces, TransFail};
use crate::fundamental::Locus;
use crate::tol::ANGULAR_EPS;

type V = Vector3<f64>;

/// Distance of point `x` from locus `l` (metres).
pub fn distance_to(l: &Locus, x: &V) -> f64 {
    match l {
        Locus::Plane { n, c } => (n.dot(x) - c).abs(),
        Locus::Line { p, d } => (x - p).cross(d).norm(),
        Locus::Point { p } => (x - p).norm(),
        Locus::Sphere { c, r } => ((x - c).norm() - r).abs(),
        Locus::Cylinder { a, d, r } => ((x - a).cross(d).norm() - r).abs(),
    }
}

/// Whether unit directions `a` and `b` are parallel (or antiparallel).
fn parallel(a: &V, b: &V) -> bool {
    a.cross(b).norm() <= ANGULAR_EPS
}

/// Distance between an axis `(p, d)` and another `(q, e)` (unit
/// directions): the common perpendicular's length, or the distance of
/// `q` from the first when they are parallel.
fn axes_apart(p: &V, d: &V, q: &V, e: &V) -> f64 {
    let w = q - p;
    let n = d.cross(e);
    if n.norm() <= ANGULAR_EPS {
        w.cross(d).norm()
    } else {
        w.dot(&n).abs() / n.norm()
    }
}

/// How far apart two spheres (or circles, or coaxial-parallel cylinders)
/// of radii `r1` and `r2` are whose centres (axes) are `s` apart: the gap
/// beside each other or nested, 0 when they meet.
fn rounds_apart(s: f64, r1: f64, r2: f64) -> f64 {
    (s - r1 - r2).max((r1 - r2).abs() - s).max(0.0)
}

/// Order of the locus kinds, so that each pair is handled once.
fn rank(l: &Locus) -> u8 {
    match l {
        Locus::Point { .. } => 0,
        Locus::Plane { .. } => 1,
        Locus::Line { .. } => 2,
        Locus::Sphere { .. } => 3,
        Locus::Cylinder { .. } => 4,
    }
}

/// The distance (metres) between the nearest points of loci `a` and `b`:
/// 0 when they meet.
pub fn gap(a: &Locus, b: &Locus) -> f64 {
    let (a, b) = if rank(a) <= rank(b) { (a, b) } else { (b, a) };
    use Locus::*;
    match (a, b) {
        (Point { p }, other) => distance_to(other, p),
        (Plane { n, c }, Plane { n: m, c: k }) if parallel(n, m) => {
            (c - k * n.dot(m).signum()).abs()
        }
        (Plane { n, c }, Line { p, d }) if n.dot(d).abs() <= ANGULAR_EPS => (n.dot(p) - c).abs(),
        (Plane { n, c }, Sphere { c: s, r }) => ((n.dot(s) - c).abs() - r).max(0.0),
        (Plane { n, c }, Cylinder { a, d, r }) if n.dot(d).abs() <= ANGULAR_EPS => {
            ((n.dot(a) - c).abs() - r).max(0.0)
        }
        (Line { p, d }, Line { p: q, d: e }) => axes_apart(p, d, q, e),
        (Line { p, d }, Sphere { c, r }) => ((c - p).cross(d).norm() - r).max(0.0),
        (Line { p, d }, Cylinder { d: e, .. }) if parallel(d, e) => distance_to(b, p),
        (Line { p, d }, Cylinder { a, d: e, r }) => (axes_apart(p, d, a, e) - r).max(0.0),
        (Sphere { c, r }, Sphere { c: k, r: s }) => rounds_apart((c - k).norm(), *r, *s),
        // An infinite cylinder leaves any sphere: only a sphere inside it
        // or beside it misses it.
        (Sphere { c, r }, Cylinder { a, d, r: s }) => {
            let axis = (c - a).cross(d).norm();
            (axis - r - s).max(s - r - axis).max(0.0)
        }
        (Cylinder { a, d, r }, Cylinder { a: q, d: e, r: s }) if parallel(d, e) => {
            rounds_apart((q - a).cross(d).norm(), *r, *s)
        }
        (Cylinder { a, d, r }, Cylinder { a: q, d: e, r: s }) => {
            (axes_apart(a, d, q, e) - r - s).max(0.0)
        }
        // Planes, a plane and a line, a plane and a cylinder that are not
        // parallel meet.
        _ => 0.0,
    }
}

/// Whether these loci provably do not meet (their intersection is empty,
/// or overdetermined and inconsistent).
fn fails<T>(items: &[T], locus: &impl Fn(&T) -> Locus) -> bool {
    let mut out = Pieces::new();
    matches!(
        intersect_into(items.iter().map(locus), &mut out),
        Err(TransFail::Empty | TransFail::Inconsistent { .. })
    )
}

/// A minimal subset of failing `items` (deletion filter: one is dropped
/// when the others, at least two, still fail without it), with the loci
/// `locus` gives them.
pub fn minimal_conflict<T: Clone, const N: usize>(
    items: &ArrayVec<T, N>,
    locus: impl Fn(&T) -> Locus,
) -> ArrayVec<T, N> {
    let mut kept = items.clone();
    let mut k = 0;
    while k < kept.len() {
        let mut without = kept.clone();
        without.remove(k);
        if without.len() >= 2 && fails(&without, &locus) {
            kept = without;
        } else {
            k += 1;
        }
    }
    kept
}

/// How far apart the loci of a minimal conflict are, on the scale of
/// [`gap`] (twice how far each would have to move for them to meet): a
/// pair's gap, a triple's [`triple_gap`]; 0 for more.
pub fn conflict_gap<T>(kept: &[T], locus: impl Fn(&T) -> Locus) -> f64 {
    match kept {
        [a, b] => gap(&locus(a), &locus(b)),
        [a, b, c] => triple_gap(&locus(a), &locus(b), &locus(c)),
        _ => 0.0,
    }
}

/// Samples of a circle or an ellipse for [`piece_apart`]; between two,
/// the distance to a locus changes by at most the largest semi-axis times
/// π / this.
const CURVE_SAMPLES: usize = 256;

/// How much farther from the intersection of two surfaces than from
/// either a point can be, to first order (for moves small beside their
/// radii): 1 / sin(θ/2) for surfaces meeting at the angle θ between their
/// normals (θ ≤ π/2 taken on the acute side), the half-diagonal of the
/// rhombus where two slabs of half-width δ cross. The least angle along
/// the intersection is taken; none for other kinds, or surfaces tangent.
fn crossing_factor(a: &Locus, b: &Locus) -> Option<f64> {
    use Locus::*;
    let (a, b) = if rank(a) <= rank(b) { (a, b) } else { (b, a) };
    // |cos θ| at the most tangent point of the intersection.
    let cos = match (a, b) {
        (Plane { n, .. }, Plane { n: m, .. }) => n.dot(m).abs(),
        (Plane { n, c }, Sphere { c: s, r }) => ((n.dot(s) - c) / r).abs(),
        (Plane { n, c }, Cylinder { a, d, r }) if n.dot(d).abs() <= ANGULAR_EPS => {
            ((n.dot(a) - c) / r).abs()
        }
        (Plane { n, .. }, Cylinder { d, .. }) => (1.0 - n.dot(d).powi(2)).max(0.0).sqrt(),
        (Sphere { c, r }, Sphere { c: k, r: s }) => {
            ((r * r + s * s - (c - k).norm_squared()) / (2.0 * r * s)).abs()
        }
        _ => return None,
    };
    let half = ((1.0 - cos.min(1.0)) / 2.0).sqrt();
    (half > 1e-6).then(|| 1.0 / half)
}

/// A lower bound on the distance between piece `p` of an intersection and
/// locus `l`: exact for a point or a line, sampled with its Lipschitz
/// margin for a circle or an ellipse; none for surfaces.
fn piece_apart(p: &Piece, l: &Locus) -> Option<f64> {
    let curve = |c: V, a: f64, b: f64, e1: V, e2: V| {
        let least = (0..CURVE_SAMPLES)
            .map(|k| {
                let (s, co) = (std::f64::consts::TAU * k as f64 / CURVE_SAMPLES as f64).sin_cos();
                distance_to(l, &(c + e1 * (a * co) + e2 * (b * s)))
            })
            .fold(f64::INFINITY, f64::min);
        (least - a.max(b) * std::f64::consts::PI / CURVE_SAMPLES as f64).max(0.0)
    };
    match *p {
        Piece::Point(x) => Some(distance_to(l, &x)),
        Piece::Line { o, d } => Some(gap(&Locus::Line { p: o, d }, l)),
        Piece::Circle { c, r, e1, e2 } => Some(curve(c, r, r, e1, e2)),
        Piece::Ellipse { c, a, b, e1, e2 } => Some(curve(c, a, b, e1, e2)),
        _ => None,
    }
}

/// The crossing factor's margin for curved surfaces: their slabs' crossing
/// is a rhombus to first order only.
const CURVATURE_MARGIN: f64 = 2.0;

/// The first order holds for moves up to this share of the surfaces'
/// radii; a triple measured farther is not measured.
const FLAT_SHARE: f64 = 0.1;

/// How far apart three loci that fail together (each pair meeting) are,
/// on the scale of [`gap`]: a point within δ of two surfaces crossing
/// with factor κ ([`crossing_factor`]) is within κ·δ of their
/// intersection, so it is within δ of the third only if δ·(1 + κ) reaches
/// the intersection's distance `D` from it; twice D / (1 + 2κ) (the
/// [`CURVATURE_MARGIN`]), the best of the three ways to pair them (0 when
/// none is measured, or the move is not small beside the radii:
/// [`FLAT_SHARE`]).
fn triple_gap(a: &Locus, b: &Locus, c: &Locus) -> f64 {
    let mut best = 0.0f64;
    for (p, q, third) in [(a, b, c), (a, c, b), (b, c, a)] {
        let Some(kappa) = crossing_factor(p, q) else {
            continue;
        };
        let mut pieces = Pieces::new();
        if intersect_into([*p, *q].into_iter(), &mut pieces).is_err() || pieces.is_empty() {
            continue;
        }
        let apart = pieces
            .iter()
            .map(|x| piece_apart(x, third))
            .try_fold(f64::INFINITY, |m, d| d.map(|d| m.min(d)));
        // The rhombus holds while the move to the intersection is small
        // beside the surfaces' radii.
        let radius = |l: &Locus| match l {
            Locus::Sphere { r, .. } | Locus::Cylinder { r, .. } => *r,
            _ => f64::INFINITY,
        };
        let flat = FLAT_SHARE * radius(p).min(radius(q));
        if let Some(d) = apart.filter(|d| kappa * d / (1.0 + kappa) <= flat) {
            best = best.max(2.0 * d / (1.0 + CURVATURE_MARGIN * kappa));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn v(x: f64, y: f64, z: f64) -> V {
        V::new(x, y, z)
    }

    fn unit(g: &mut impl Rng) -> V {
        loop {
            let w = v(
                g.gen_range(-1.0..1.0),
                g.gen_range(-1.0..1.0),
                g.gen_range(-1.0..1.0),
            );
            if (0.1..1.0).contains(&w.norm()) {
                return w.normalize();
            }
        }
    }

    fn near(g: &mut impl Rng) -> V {
        unit(g) * g.gen_range(0.0..1.5)
    }

    /// A constraint with the objects' roles exchanged holds as far at the
    /// inverse pose as the constraint at the pose, and one with each
    /// frame moved as far at the translation moved to match: every kind,
    /// at random poses (its locus's distance from the translation is the
    /// constraint's residual in metres, the same in either object's frame).
    #[test]
    fn an_exchanged_or_shifted_constraint_is_as_far_from_holding() {
        use crate::fundamental::Translational;
        use crate::geometry::{Line, Plane};
        use nalgebra::{Point3, Rotation3};
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..200 {
            let p = |g: &mut rand_chacha::ChaCha8Rng| Point3::from(near(g));
            let line = |g: &mut rand_chacha::ChaCha8Rng| Line::new(p(g), unit(g)).unwrap();
            let plane = |g: &mut rand_chacha::ChaCha8Rng| Plane::new(p(g), unit(g)).unwrap();
            let r = g.gen_range(0.0..1.0);
            let all = [
                Translational::PointPoint {
                    pm: p(&mut g),
                    pf: p(&mut g),
                    r,
                },
                Translational::PointLine {
                    pm: p(&mut g),
                    lf: line(&mut g),
                    r,
                },
                Translational::LinePoint {
                    lm: line(&mut g),
                    pf: p(&mut g),
                    r,
                },
                Translational::PointPlane {
                    pm: p(&mut g),
                    pf: plane(&mut g),
                },
                Translational::PlanePoint {
                    pm: plane(&mut g),
                    pf: p(&mut g),
                },
            ];
            let rot = Rotation3::from_scaled_axis(unit(&mut g) * g.gen_range(0.0..3.1));
            let t = near(&mut g);
            let (m, f) = (near(&mut g), near(&mut g));
            for c in all {
                let here = distance_to(&c.locus(&rot), &t);
                let there =
                    distance_to(&c.exchanged().locus(&rot.inverse()), &-(rot.inverse() * t));
                assert!((here - there).abs() < 1e-12, "{c:?}: {here} vs {there}");
                assert_eq!(c.exchanged().exchanged(), c);
                // Each frame moved: as far at t − f + R m.
                let shifted = distance_to(&c.shifted(&m, &f).locus(&rot), &(t - f + rot * m));
                assert!((here - shifted).abs() < 1e-12, "{c:?}: {here} vs {shifted}");
            }
        }
    }

    /// A random locus of each kind, about the origin.
    fn locus(g: &mut impl Rng, kind: u8) -> Locus {
        match kind {
            0 => Locus::Point { p: near(g) },
            1 => Locus::Plane {
                n: unit(g),
                c: g.gen_range(-1.5..1.5),
            },
            2 => Locus::Line {
                p: near(g),
                d: unit(g),
            },
            3 => Locus::Sphere {
                c: near(g),
                r: g.gen_range(0.05..1.5),
            },
            _ => Locus::Cylinder {
                a: near(g),
                d: unit(g),
                r: g.gen_range(0.05..1.5),
            },
        }
    }

    /// A point of `l`, at random (within a few metres of its centre).
    fn sample(g: &mut impl Rng, l: &Locus) -> V {
        let across = |g: &mut _, d: &V| {
            let w = unit(g);
            (w - d * w.dot(d)).normalize()
        };
        match l {
            Locus::Point { p } => *p,
            Locus::Plane { n, c } => n * *c + across(g, n) * g.gen_range(0.0..4.0),
            Locus::Line { p, d } => p + d * g.gen_range(-4.0..4.0),
            Locus::Sphere { c, r } => c + unit(g) * *r,
            Locus::Cylinder { a, d, r } => a + d * g.gen_range(-4.0..4.0) + across(g, d) * *r,
        }
    }

    #[test]
    fn gaps_known_by_construction() {
        let sphere = |c: V, r: f64| Locus::Sphere { c, r };
        let cylinder = |a: V, d: V, r: f64| Locus::Cylinder { a, d, r };
        let o = V::zeros();
        let cases = [
            // Beside each other, nested, meeting.
            (sphere(o, 1.0), sphere(v(3.0, 0.0, 0.0), 0.5), 1.5),
            (sphere(o, 2.0), sphere(v(0.2, 0.0, 0.0), 0.5), 1.3),
            (sphere(o, 1.0), sphere(v(1.2, 0.0, 0.0), 0.5), 0.0),
            // A face on the far side of a sphere, and a tilted one.
            (Locus::Plane { n: V::z(), c: -2.5 }, sphere(o, 1.0), 1.5),
            (
                Locus::Plane { n: V::z(), c: 3.0 },
                Locus::Plane { n: -V::z(), c: 1.0 },
                4.0,
            ),
            (
                Locus::Plane { n: V::z(), c: 3.0 },
                Locus::Plane {
                    n: v(0.0, 0.6, 0.8),
                    c: 1.0,
                },
                0.0,
            ),
            (
                Locus::Plane { n: V::z(), c: 0.7 },
                Locus::Line { p: o, d: V::x() },
                0.7,
            ),
            // Skew lines a metre apart, a line past a sphere.
            (
                Locus::Line { p: o, d: V::x() },
                Locus::Line {
                    p: V::z(),
                    d: V::y(),
                },
                1.0,
            ),
            (
                Locus::Line {
                    p: V::z() * 3.0,
                    d: V::x(),
                },
                sphere(o, 1.0),
                2.0,
            ),
            // A sphere inside a cylinder, beside it; nested cylinders;
            // skew cylinders; an axis inside a cylinder.
            (
                sphere(v(0.5, 0.0, 9.0), 0.25),
                cylinder(o, V::z(), 1.0),
                0.25,
            ),
            (sphere(v(3.0, 0.0, 9.0), 0.5), cylinder(o, V::z(), 1.0), 1.5),
            (sphere(o, 5.0), cylinder(o, V::z(), 1.0), 0.0),
            (
                cylinder(o, V::z(), 2.0),
                cylinder(V::x() * 0.5, V::z(), 1.0),
                0.5,
            ),
            (
                cylinder(o, V::x(), 1.0),
                cylinder(V::z() * 5.0, V::y(), 2.0),
                2.0,
            ),
            (
                Locus::Line {
                    p: v(0.3, 0.0, 0.0),
                    d: V::z(),
                },
                cylinder(o, V::z(), 1.0),
                0.7,
            ),
            (
                Locus::Point {
                    p: v(0.0, 4.0, 0.0),
                },
                cylinder(o, V::z(), 1.0),
                3.0,
            ),
        ];
        for (a, b, want) in cases {
            for (x, y) in [(a, b), (b, a)] {
                let got = gap(&x, &y);
                assert!((got - want).abs() < 1e-12, "{x:?} {y:?}: {got} for {want}");
            }
        }
    }

    #[test]
    fn three_loci_that_fail_together_are_measured_through_two_of_them() {
        // Two perpendicular faces meet in the z axis, 2 m from a sphere:
        // a crossing factor of √2.
        let x0 = Locus::Plane { n: V::x(), c: 0.0 };
        let y0 = Locus::Plane { n: V::y(), c: 0.0 };
        let ball = Locus::Sphere {
            c: v(3.0, 0.0, 0.0),
            r: 1.0,
        };
        let want = 2.0 * 2.0 / (1.0 + CURVATURE_MARGIN * 2f64.sqrt());
        for (a, b, c) in [(x0, y0, ball), (ball, x0, y0), (y0, ball, x0)] {
            assert!((triple_gap(&a, &b, &c) - want).abs() < 1e-12);
        }
        // Three faces through one point meet.
        let z0 = Locus::Plane { n: V::z(), c: 0.0 };
        assert_eq!(triple_gap(&x0, &y0, &z0), 0.0);
    }

    #[test]
    fn a_point_near_three_loci_that_fail_together_is_half_their_gap_from_one() {
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut measured = 0;
        for case in 0..6000u32 {
            let kinds = [
                (case % 3) as u8 + 1,
                (case / 3 % 3) as u8 + 1,
                (case / 9 % 4) as u8 + 1,
            ];
            let [a, b, c] = kinds.map(|k| locus(&mut g, k));
            let loci = [a, b, c];
            let meets = |x: &[Locus]| intersect_into(x.iter().copied(), &mut Pieces::new()).is_ok();
            if meets(&loci) || !meets(&[a, b]) || !meets(&[a, c]) || !meets(&[b, c]) {
                continue;
            }
            let w = triple_gap(&a, &b, &c);
            if w == 0.0 {
                continue;
            }
            measured += 1;
            // Points on each pair's intersection, and jittered about them:
            // none is within w / 2 of all three.
            for (p, q) in [(a, b), (a, c), (b, c)] {
                let mut pieces = Pieces::new();
                intersect_into([p, q].into_iter(), &mut pieces).unwrap();
                for piece in &pieces {
                    for _ in 0..100 {
                        let t: Vec<f64> =
                            (0..piece.dof()).map(|_| g.gen_range(-4.0..4.0)).collect();
                        let x = piece.at(&t) + near(&mut g) * w;
                        let worst = loci.iter().map(|l| distance_to(l, &x)).fold(0.0, f64::max);
                        assert!(
                            worst >= w / 2.0 - 1e-12,
                            "{loci:?}: gap {w}, a point within {worst}"
                        );
                    }
                }
            }
        }
        assert!(measured > 100, "only {measured} triples measured");
    }

    #[test]
    fn a_gap_is_no_wider_than_any_two_points_and_zero_where_the_intersection_meets() {
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut apart = 0;
        for case in 0..3000u32 {
            let (a, b) = (
                locus(&mut g, (case % 5) as u8),
                locus(&mut g, (case / 5 % 5) as u8),
            );
            let w = gap(&a, &b);
            assert!(w >= 0.0);
            for _ in 0..200 {
                let (x, y) = (sample(&mut g, &a), sample(&mut g, &b));
                assert!(
                    (x - y).norm() >= w - 1e-12,
                    "{a:?} {b:?}: gap {w}, points {}",
                    (x - y).norm()
                );
            }
            // The closed-form intersection, an independent reading: empty
            // exactly where the gap is not zero (skew cylinders it leaves).
            let mut out = Pieces::new();
            match intersect_into([a, b].into_iter(), &mut out) {
                Ok(()) => assert!(w < 1e-7, "{a:?} {b:?} meet, gap {w}"),
                Err(TransFail::Unsupported { .. }) => {}
                Err(e) => {
                    assert!(w > 0.0, "{a:?} {b:?}: {e:?}, gap 0");
                    apart += 1;
                }
            }
        }
        assert!(apart > 300, "only {apart} disjoint pairs");
    }
}
