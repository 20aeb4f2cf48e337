//! How far apart two translational loci are: the distance between their
//! nearest points, in closed form. A rule that finds two loci disjoint
//! reports it, and a gap wide enough against the task's extent proves the
//! branch incompatible without the numeric stage's search
//! (`solver::branch`).
//!
//! Directions are parallel as the rules decide it (within
//! [`ANGULAR_EPS`]): two planes that close to parallel are a gap apart,
//! not meeting far away, as the intersection treats them.

use nalgebra::Vector3;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::translation::{intersect_into, Pieces};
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
                Err(crate::translation::TransFail::Unsupported { .. }) => {}
                Err(e) => {
                    assert!(w > 0.0, "{a:?} {b:?}: {e:?}, gap 0");
                    apart += 1;
                }
            }
        }
        assert!(apart > 300, "only {apart} disjoint pairs");
    }
}
