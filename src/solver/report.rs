//! The report of a solve: duplicate solutions removed and the overall
//! status, with the conflicting and redundant input constraints.

use nalgebra::{Isometry3, Vector3};

use super::sink::Sink;
use super::SolveReport;
use crate::rotation::RotFamily;
use crate::solution::{Solution, Status};
use crate::tol::LINEAR_EPS;
use crate::translation::distance_to;

/// The report of a solve: duplicates removed, diagnoses sorted and
/// deduplicated, the overall status and the conflicting and redundant
/// input constraints.
pub(super) fn finish(sink: Sink) -> SolveReport {
    let Sink {
        mut solutions,
        mut diagnoses,
        ..
    } = sink;
    dedupe(&mut solutions);
    diagnoses.sort_by(|a, b| {
        (a.status as u8, &a.constraints, &a.reason).cmp(&(
            b.status as u8,
            &b.constraints,
            &b.reason,
        ))
    });
    diagnoses.dedup();
    let complete = !diagnoses.iter().any(|d| d.status == Status::NotDecoupled);
    let mut redundant: Vec<usize> = solutions
        .iter()
        .flat_map(|s| s.redundant.iter().copied())
        .collect();
    redundant.sort_unstable();
    redundant.dedup();
    let status = if solutions.is_empty() {
        if complete {
            Status::Incompatible
        } else {
            Status::NotDecoupled
        }
    } else if solutions.iter().all(|s| s.dof() == 0) {
        if redundant.is_empty() {
            Status::WellConstrained
        } else {
            Status::Redundant
        }
    } else {
        Status::UnderConstrained
    };
    let mut conflicting = Vec::new();
    if solutions.is_empty() {
        for d in diagnoses
            .iter()
            .filter(|d| d.status == Status::Incompatible)
        {
            conflicting.extend_from_slice(&d.constraints);
        }
        conflicting.sort_unstable();
        conflicting.dedup();
    }
    SolveReport {
        status,
        solutions,
        diagnoses,
        complete,
        conflicting,
        redundant,
    }
}

/// Removes solutions that describe the same poses (in place: the kept
/// ones are not copied).
fn dedupe(sols: &mut Vec<Solution>) {
    if sols.len() < 2 {
        return;
    }
    // Poses are the same when they agree; subspaces of the same DOF when
    // each holds the other's representative and an instance of the one
    // away from its representative (their representatives can differ:
    // two parametrisations of one subspace need not project the reference
    // onto the same pose).
    let holds = |o: &Solution, x: &Isometry3<f64>| {
        o.project(x, None).is_some_and(|(_, p)| same_pose(&p, x))
    };
    // Cheap first: a representative surely off the other's family, or,
    // where that is one rotation, off a locus of its translations there
    // (the distance to a locus is exact: more than twice the tolerance is
    // beyond any pose of the other's pieces).
    let off = |o: &Solution, x: &Isometry3<f64>| {
        let r = x.rotation.to_rotation_matrix();
        if o.rotation.surely_farther(&r, SAME_POSE_TOL) {
            return true;
        }
        let (RotFamily::Fixed(at), None) = (&o.rotation, &o.manifold) else {
            return false;
        };
        let t = x.translation.vector;
        o.trans
            .iter()
            .any(|c| distance_to(&c.locus(at), &t) > 2.0 * SAME_POSE_TOL)
    };
    let same = |o: &Solution, s: &Solution| {
        if s.dof() == 0 {
            return same_pose(&o.representative, &s.representative);
        }
        if s.rotation.dof() > 0
            && s.rotation == o.rotation
            && s.trans_dof == o.trans_dof
            && *s.trans == *o.trans
        {
            // Pieces of one translational intersection along one
            // rotational family: where the rotation varies, projection
            // follows the nearest piece, so they are one subspace (the
            // pieces can swap along the family).
            return true;
        }
        if s.rotation.dof() == 0
            && s.manifold.is_none()
            && o.manifold.is_none()
            && s.rotation == o.rotation
            && s.component != o.component
            && *s.trans == *o.trans
        {
            // Two pieces of one translational intersection at one
            // rotation: its components, apart by construction.
            return false;
        }
        !off(o, &s.representative)
            && !off(s, &o.representative)
            && holds(o, &s.representative)
            && holds(s, &o.representative)
            && away_instance(s).is_some_and(|x| holds(o, &x))
    };
    // Cheap keys first (DOF and, for poses, the translation, contiguous):
    // the full comparison runs only on pairs that pass them.
    let keys: Vec<(usize, Vector3<f64>)> = sols
        .iter()
        .map(|s| (s.dof(), s.representative.translation.vector))
        .collect();
    let near = |a: &(usize, Vector3<f64>), b: &(usize, Vector3<f64>)| {
        a.0 == b.0 && (a.0 > 0 || (a.1 - b.1).norm_squared() < SAME_POSE_TOL * SAME_POSE_TOL)
    };
    // Poses can only be near poses whose x is within the tolerance of
    // theirs: from `SORTED_FROM` solutions on they meet only their
    // neighbours in x order (32 poses are then not 496 pairs); below, the
    // order costs more than the pairs.
    let sorted = sols.len() >= SORTED_FROM;
    let mut by_x: Vec<usize> = Vec::new();
    let mut rank = Vec::new();
    if sorted {
        by_x.extend((0..sols.len()).filter(|&i| keys[i].0 == 0));
        by_x.sort_by(|&i, &j| keys[i].1.x.total_cmp(&keys[j].1.x));
        rank.resize(sols.len(), 0);
        for (k, &i) in by_x.iter().enumerate() {
            rank[i] = k;
        }
    }
    let mut keep: Vec<bool> = Vec::with_capacity(sols.len());
    for i in 0..sols.len() {
        let x = keys[i].1.x;
        let dup_of =
            |j: usize| j < i && keep[j] && near(&keys[j], &keys[i]) && same(&sols[j], &sols[i]);
        let dup = if sorted && keys[i].0 == 0 {
            let (below, above) = (&by_x[..rank[i]], &by_x[rank[i] + 1..]);
            below
                .iter()
                .rev()
                .take_while(|&&j| x - keys[j].1.x <= SAME_POSE_TOL)
                .any(|&j| dup_of(j))
                || above
                    .iter()
                    .take_while(|&&j| keys[j].1.x - x <= SAME_POSE_TOL)
                    .any(|&j| dup_of(j))
        } else {
            (0..i).any(dup_of)
        };
        keep.push(!dup);
    }
    if keep.iter().all(|&k| k) {
        return;
    }
    let mut k = keep.iter();
    sols.retain(|_| *k.next().unwrap_or(&true));
}

/// An instance of subspace `s` away from its representative (every
/// parameter moved by the first of [`AWAY_STEPS`] that has one), if one
/// exists. Both ways: a representative can sit at the end of its range
/// (two branches of a two-angle family meet at a fold, where both project
/// the reference), and a subspace with no other instance to compare is
/// not taken for another's duplicate.
fn away_instance(s: &Solution) -> Option<Isometry3<f64>> {
    AWAY_STEPS.iter().find_map(|d| {
        let mut p = s.representative_params.clone();
        p.iter_mut().for_each(|x| *x += d);
        s.instance(&p)
    })
}

/// From this many solutions on, [`dedupe`] compares a pose only with its
/// neighbours in x order.
const SORTED_FROM: usize = 12;

/// Parameter steps (radians or metres) [`away_instance`] tries, in order.
const AWAY_STEPS: [f64; 6] = [0.3, -0.3, 0.1, -0.1, 0.03, -0.03];

/// Two poses closer than this (metres, radians) are the same solution.
const SAME_POSE_TOL: f64 = 1e3 * LINEAR_EPS;

fn same_pose(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < SAME_POSE_TOL
        && crate::geometry::rotation_distance(&a.rotation, &b.rotation) < SAME_POSE_TOL
}

impl SolveReport {
    /// Index of the solution nearest to `x` (translation in metres plus
    /// rotation in radians to its projection of `x`); `None` when there is
    /// no solution.
    pub fn nearest(&self, x: &Isometry3<f64>) -> Option<usize> {
        let distance = |s: &Solution| {
            let y = s
                .project(x, None)
                .map(|(_, y)| y)
                .unwrap_or(s.representative);
            (y.translation.vector - x.translation.vector).norm() + y.rotation.angle_to(&x.rotation)
        };
        let mut best = (f64::INFINITY, 0);
        for (i, s) in self.solutions.iter().enumerate() {
            let d = distance(s);
            if d < best.0 {
                best = (d, i);
            }
        }
        (!self.solutions.is_empty()).then_some(best.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use rand::{Rng, SeedableRng};

    /// Poses with copies (moved by less than the tolerance, on either
    /// side, in any order) keep the first of each group, in order: what
    /// comparing every pair keeps, below [`SORTED_FROM`] solutions and
    /// from it on.
    #[test]
    fn copies_of_a_pose_keep_the_first_and_the_order() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for case in 0..200 {
            let n = rng.gen_range(1..12);
            let distinct: Vec<Isometry3<f64>> = (0..n)
                .map(|_| {
                    // Some share their x, so x alone does not tell them apart.
                    let x = if rng.gen_bool(0.3) {
                        0.5
                    } else {
                        rng.gen_range(-1.0..1.0)
                    };
                    Isometry3::from_parts(
                        Translation3::new(x, rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)),
                        UnitQuaternion::from_euler_angles(rng.gen(), rng.gen(), rng.gen()),
                    )
                })
                .collect();
            let mut poses = Vec::new();
            for _ in 0..3 * n {
                let mut x = distinct[rng.gen_range(0..n)];
                x.translation.vector.x += rng.gen_range(-0.3..0.3) * SAME_POSE_TOL;
                poses.push(x);
            }
            let want: Vec<Isometry3<f64>> =
                poses
                    .iter()
                    .enumerate()
                    .fold(Vec::new(), |mut kept, (i, x)| {
                        if !poses[..i]
                            .iter()
                            .any(|y| same_pose(y, x) && kept.contains(y))
                        {
                            kept.push(*x);
                        }
                        kept
                    });
            let mut sols: Vec<Solution> = poses
                .iter()
                .map(|x| Solution::pinned(x, Vec::new(), Default::default()))
                .collect();
            dedupe(&mut sols);
            let got: Vec<Isometry3<f64>> = sols.iter().map(|s| s.representative).collect();
            assert_eq!(got, want, "case {case}");
            assert!(got.len() <= n, "case {case}");
        }
    }
}
