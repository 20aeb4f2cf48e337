//! A proven lower bound on how far every rotation stays from satisfying a
//! set of rotational constraints, from the angle a rotation keeps.
//!
//! A rotation keeps the angle γ between two mobile vectors `uᵢ`, `uⱼ`. The
//! four unit vectors `vᵢ`, `R uᵢ`, `R uⱼ`, `vⱼ` close a spherical
//! quadrilateral with sides θᵢ = ∠(R uᵢ, vᵢ), γ, θⱼ and β = ∠(vᵢ, vⱼ), and
//! each side is at most the sum of the other three; so is each side of the
//! one through `−R uⱼ` and `−vⱼ` (sides θᵢ, π − γ, θⱼ, π − β). If every
//! constraint held within `r` (θ within `r` of its α), those six
//! inequalities would hold with the α's and a slack of 2r: where the α's
//! break one by δ, every rotation misses one of the two constraints by at
//! least δ/2.
//!
//! A rotation also keeps the determinant of three mobile vectors. If each
//! `R uₖ` is within αₖ + r of `vₖ` (a chord of at most αₖ + r), the
//! determinant of the `R uₖ` differs from that of the `vₖ` by at most the
//! sum of the chords (multilinear, unit columns), so a difference Δ of the
//! two determinants proves a miss of (Δ − Σαₖ)/3: three faces of a box on
//! three faces of a corner with their senses open, the mirrored branches
//! (each pair of normals allowed, the handedness not: Δ = 2). No tolerance
//! is involved.

use std::f64::consts::TAU;

use crate::fundamental::{Rotational, Tagged};
use crate::geometry::angle_between;

/// A lower bound (radians) on the largest residual of `rot` at any
/// rotation: 0 when no pair or triple of constraints proves more.
pub(crate) fn miss_bound(rot: &[Tagged<Rotational>]) -> f64 {
    let mut bound = 0.0f64;
    for (k, a) in rot.iter().enumerate() {
        for (l, b) in rot.iter().enumerate().skip(k + 1) {
            bound = bound.max(pair_bound(&a.c, &b.c));
            for c in &rot[l + 1..] {
                bound = bound.max(triple_bound(&a.c, &b.c, &c.c));
            }
        }
    }
    bound
}

/// The bound of three constraints from the determinant a rotation keeps.
fn triple_bound(a: &Rotational, b: &Rotational, c: &Rotational) -> f64 {
    let mobile = a.um.dot(&b.um.cross(&c.um));
    let fixed = a.uf.dot(&b.uf.cross(&c.uf));
    ((mobile - fixed).abs() - (a.alpha + b.alpha + c.alpha)).max(0.0) / 3.0
}

/// The bound of one pair of constraints.
fn pair_bound(a: &Rotational, b: &Rotational) -> f64 {
    let gamma = angle_between(&a.um, &b.um);
    let beta = angle_between(&a.uf, &b.uf);
    let (ai, aj) = (a.alpha, b.alpha);
    let excess = [
        beta - (ai + gamma + aj),
        gamma - (ai + beta + aj),
        ai - aj - beta - gamma,
        aj - ai - beta - gamma,
        ai - aj + beta + gamma - TAU,
        aj - ai + beta + gamma - TAU,
    ];
    excess.into_iter().fold(0.0, f64::max) / 2.0
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::fundamental::Sources;
    use nalgebra::Vector3;
    use std::f64::consts::FRAC_PI_2;

    pub(crate) fn tagged(um: Vector3<f64>, uf: Vector3<f64>, alpha: f64) -> Tagged<Rotational> {
        let dir = |v: Vector3<f64>| nalgebra::Unit::new_normalize(v);
        Tagged {
            c: Rotational {
                um: dir(um),
                uf: dir(uf),
                alpha,
            },
            src: Sources::default(),
        }
    }

    #[test]
    fn an_axis_along_a_face_normal_cannot_be_aligned_with_the_face_reversed() {
        // A peg's axis along its face's normal, in a hole whose axis is
        // along its face's normal: the axes aligned and the faces opposed.
        let (a, n) = (Vector3::z(), Vector3::new(0.3, -0.2, 0.9));
        let rot = [tagged(a, n, 0.0), tagged(a, -n, 0.0)];
        assert!((miss_bound(&rot) - FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn a_box_mirrored_into_a_corner_misses_by_two_thirds() {
        // Each pair of normals can be turned onto its pair of faces; all
        // three only with the handedness kept.
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let kept = [tagged(x, y, 0.0), tagged(y, z, 0.0), tagged(z, x, 0.0)];
        assert_eq!(miss_bound(&kept), 0.0);
        let mirrored = [tagged(x, y, 0.0), tagged(y, z, 0.0), tagged(z, -x, 0.0)];
        assert!((miss_bound(&mirrored) - 2.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn two_angles_between_the_same_vectors_miss_by_half_their_difference() {
        let (u, v) = (Vector3::x(), Vector3::y());
        let rot = [tagged(u, v, 0.4), tagged(u, v, 0.7)];
        assert!((miss_bound(&rot) - 0.15).abs() < 1e-15);
    }
}
