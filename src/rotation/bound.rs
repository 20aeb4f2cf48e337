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
//! least δ/2. No tolerance is involved; the bound only sees pairs, so a
//! conflict of three constraints that every pair allows gives 0.

use std::f64::consts::TAU;

use crate::fundamental::{Rotational, Tagged};
use crate::geometry::angle_between;

/// A lower bound (radians) on the largest residual of `rot` at any
/// rotation: 0 when no pair of constraints proves more.
pub(crate) fn miss_bound(rot: &[Tagged<Rotational>]) -> f64 {
    let mut bound = 0.0f64;
    for (k, a) in rot.iter().enumerate() {
        for b in &rot[k + 1..] {
            bound = bound.max(pair_bound(&a.c, &b.c));
        }
    }
    bound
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
    fn two_angles_between_the_same_vectors_miss_by_half_their_difference() {
        let (u, v) = (Vector3::x(), Vector3::y());
        let rot = [tagged(u, v, 0.4), tagged(u, v, 0.7)];
        assert!((miss_bound(&rot) - 0.15).abs() < 1e-15);
    }
}
