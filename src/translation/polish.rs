//! The last step of an intersection: a point where the loci meet is found
//! from some of them (three planes, a line and a sphere, differences of
//! spheres), and the others only checked. Where those it was found from
//! meet at a shallow angle, rounding of the input (fixed points off by
//! 1e-11 m) moves it along the shallow direction by far more than that,
//! and it misses the others; a few Gauss–Newton steps on all of them at
//! once bring it back to their common point, to the input's own misfit.

use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Vector3};

use crate::fundamental::Locus;

type V = Vector3<f64>;

/// Gauss–Newton steps at most (from a point within 1e-6 of the common one
/// each squares the error).
const STEPS: usize = 3;

/// A point whose largest residual is below this share of its distance
/// from the origin (plus one metre) is clean to rounding: left as it is.
const CLEAN: f64 = 1e-13;

/// Residual rows of one locus at `t`: (value, gradient), up to three.
fn rows(l: &Locus, t: &V, out: &mut ArrayVec<(f64, V), 48>) {
    let unit = |w: V| w.try_normalize(0.0).unwrap_or_else(V::zeros);
    match l {
        Locus::Plane { n, c } => out.push((n.dot(t) - c, *n)),
        Locus::Point { p } => {
            for k in 0..3 {
                out.push((t[k] - p[k], V::ith(k, 1.0)));
            }
        }
        Locus::Line { p, d } => {
            let w = (t - p) - d * d.dot(&(t - p));
            out.push((w.norm(), unit(w)));
        }
        Locus::Sphere { c, r } => out.push(((t - c).norm() - r, unit(t - c))),
        Locus::Cylinder { a, d, r } => {
            let w = (t - a) - d * d.dot(&(t - a));
            out.push((w.norm() - r, unit(w)));
        }
    }
}

/// The largest residual at `t` of the loci.
fn worst(loci: &[Locus], t: &V) -> f64 {
    let mut r = ArrayVec::new();
    let mut m = 0.0f64;
    for l in loci {
        r.clear();
        rows(l, t, &mut r);
        m = r.iter().map(|x| x.0.abs()).fold(m, f64::max);
    }
    m
}

/// `t` moved onto all of `loci` (at most 16) by Gauss–Newton, when it is
/// not clean and the steps lower its largest residual.
pub(super) fn polish_point(t: V, loci: &[Locus]) -> V {
    let mut best = (worst(loci, &t), t);
    if best.0 <= CLEAN * (1.0 + t.norm()) {
        return t;
    }
    let mut x = t;
    for _ in 0..STEPS {
        let (mut a, mut b) = (Matrix3::zeros(), V::zeros());
        let mut r = ArrayVec::new();
        for l in loci.iter().take(16) {
            rows(l, &x, &mut r);
        }
        for (f, g) in &r {
            a += g * g.transpose();
            b += g * *f;
        }
        let Some(inv) = a.try_inverse() else {
            break;
        };
        x -= inv * b;
        let m = worst(loci, &x);
        if m.is_nan() || m >= best.0 {
            break;
        }
        best = (m, x);
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_spheres_met_at_a_shallow_angle_and_a_plane_are_met_at_once() {
        // Spheres about three nearly collinear centres, all through p, and
        // a plane through p: from a point 1e-7 off, every residual comes
        // back to rounding.
        let p = V::new(0.3, -0.2, 0.5);
        let cs = [
            V::new(-1.0, 0.0, 0.0),
            V::new(1.0, 0.01, 0.0),
            V::new(2.0, 0.0, 0.02),
        ];
        let mut loci: Vec<Locus> = cs
            .iter()
            .map(|c| Locus::Sphere {
                c: *c,
                r: (p - c).norm(),
            })
            .collect();
        let n = V::new(0.2, 0.9, -0.1).normalize();
        loci.push(Locus::Plane { n, c: n.dot(&p) });
        let start = p + V::new(1e-7, -3e-8, 2e-7);
        assert!(worst(&loci, &start) > 1e-8);
        let x = polish_point(start, &loci);
        assert!(worst(&loci, &x) < 1e-14, "{}", worst(&loci, &x));
        assert!((x - p).norm() < 1e-12);
    }

    #[test]
    fn a_clean_point_is_left_as_it_is() {
        let p = V::new(1.0, 2.0, 3.0);
        let loci = [Locus::Point { p }, Locus::Plane { n: V::z(), c: 3.0 }];
        assert_eq!(polish_point(p, &loci), p);
    }
}
