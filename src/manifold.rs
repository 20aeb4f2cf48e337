//! Numeric subspaces (DESIGN.md 3.10): where the rewriting rules give no
//! closed form for an under-constrained branch, its solutions near a pose
//! the numeric stage found are described by the branch's equations and a
//! local chart at that pose.
//!
//! The chart: at the base pose `x0` the equations' Jacobian `J` (m × 6, on
//! twists: translation, then rotation vector, world frame) has rank
//! `6 − k`; its null space (`k` orthonormal tangent directions `T`) gives
//! the free parameters, its row space (`M`) the directions a pose is
//! corrected along. The instance at parameters `p` is `x0 ⊕ (T p + M λ)`
//! with `λ` found by Gauss–Newton so that every equation holds. The chart
//! is valid for `|pᵢ| ≤` [`CHART_RADIUS`] where that correction converges
//! (it ends where the subspace folds over the chart's tangent plane).
//!
//! Instances and projections run on fixed-size storage: no heap
//! allocation (they sit on the guidance path).

use nalgebra::{
    DMatrix, Isometry3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6,
};

use crate::combine::Branch;
use crate::fundamental::{Locus, Sources};
use crate::geometry::angle_between;
use crate::numeric::Params;

/// Most equations of one branch (three per constraint at most).
pub const MAX_EQUATIONS: usize = 3 * Sources::CAPACITY;

/// Half-width of the chart in each parameter (radians, or the task's
/// length along a translation: see [`Manifold::at`]): far enough to move
/// a hand-guided tool over a working region, near enough that the
/// correction along the row space stays well-conditioned on the
/// curvatures of point–line–plane loci.
pub const CHART_RADIUS: f64 = 1.0;

/// Gauss–Newton iterations of the correction onto the subspace (it
/// converges quadratically, to the differencing error, in 3–4 from a pose
/// within the chart).
const CHART_ITERATIONS: usize = 8;

/// Chord steps of the correction (each one evaluation of the equations):
/// near the base, where guidance works, they converge in a few.
const CHORD_ITERATIONS: usize = 12;

/// The chord steps give way to Newton steps once one reduces the largest
/// residual by less than this factor.
const CHORD_RATE: f64 = 0.5;

/// The correction stops when every equation holds to this (metres or
/// radians): rounding on coordinates of 100 m.
const CHART_DONE: f64 = 1e-13;

/// An instance whose equations hold only to this after the iterations is
/// outside the chart (a tenth of the verification tolerance).
const CHART_TOL: f64 = 5e-11;

/// Central-difference step of the Jacobians (metres, radians).
const DIFF_STEP: f64 = 1e-7;

/// Relative size below which a singular value of the Jacobian counts as
/// zero: far below the conditioning of the near-degenerate configurations
/// users build (1e-5), far above the differencing error (1e-9).
pub const RANK_REL: f64 = 1e-7;

/// `x` moved by the twist `d` (translation, then rotation vector, in the
/// world frame).
pub fn moved(x: &Isometry3<f64>, d: &Vector6<f64>) -> Isometry3<f64> {
    let dr = UnitQuaternion::from_scaled_axis(Vector3::new(d[3], d[4], d[5]));
    Isometry3::from_parts(
        Translation3::from(x.translation.vector + Vector3::new(d[0], d[1], d[2])),
        dr * x.rotation,
    )
}

/// The twist `d` with `moved(a, d) = b`.
pub fn twist_between(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Vector6<f64> {
    let t = b.translation.vector - a.translation.vector;
    let w = rotation_vector(&(b.rotation * a.rotation.inverse()));
    Vector6::new(t.x, t.y, t.z, w.x, w.y, w.z)
}

/// Below this sine of half the angle, [`rotation_vector`] takes the series
/// `2 v / w (1 − s² / 3w²)` of `2 atan2(s, w) v / s` (its next term is
/// `s⁴ / 5w⁴`: below rounding here).
const SMALL_HALF_SINE: f64 = 1e-4;

/// The rotation vector (axis × angle, angle in [0, π]) of `q`: as
/// `scaled_axis`, without the arctangent for the small rotations the
/// finite differences of the guidance path produce.
fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (mut v, mut w) = (q.imag(), q.scalar());
    if w < 0.0 {
        (v, w) = (-v, -w);
    }
    let s = v.norm();
    if s < SMALL_HALF_SINE && w > 0.0 {
        v * (2.0 / w * (1.0 - s * s / (3.0 * w * w)))
    } else if s > 0.0 {
        v * (2.0 * s.atan2(w) / s)
    } else {
        Vector3::zeros()
    }
}

/// The equations of a branch's fundamental constraints at the pose
/// `(r, t)`, smooth ones (vector differences for parallelisms, signed
/// offsets for loci): written into `out`, their number returned.
pub fn equations(
    b: &Branch,
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
    out: &mut [f64; MAX_EQUATIONS],
) -> usize {
    let mut n = 0;
    let mut push = |v: f64| {
        if n < MAX_EQUATIONS {
            out[n] = v;
            n += 1;
        }
    };
    for c in &b.rot {
        let w = r * c.c.um.into_inner();
        if c.c.is_parallel() {
            let d = w - c.c.uf.into_inner();
            (0..3).for_each(|k| push(d[k]));
        } else {
            push(angle_between(&w, &c.c.uf) - c.c.alpha);
        }
    }
    // Lengths in the task's unit, so that they weigh like the angles.
    let k = 1.0 / b.unit();
    for c in &b.trans {
        match c.c.locus(r) {
            Locus::Plane { n: nn, c } => push(k * (nn.dot(t) - c)),
            Locus::Line { p, d } => {
                let off = (t - p) - d * d.dot(&(t - p));
                (0..3).for_each(|i| push(k * off[i]));
            }
            Locus::Point { p } => (0..3).for_each(|i| push(k * (t[i] - p[i]))),
            Locus::Sphere { c, r } => push(k * ((t - c).norm() - r)),
            Locus::Cylinder { a, d, r } => push(k * ((t - a).cross(&d).norm() - r)),
        }
    }
    n
}

/// How many rows [`equations`] writes for `b`'s rotational constraints
/// (its first rows): three for a parallelism, one for an angle.
fn rotational_rows(b: &Branch) -> usize {
    b.rot
        .iter()
        .map(|c| if c.c.is_parallel() { 3 } else { 1 })
        .sum()
}

/// [`equations`] at the pose `x`.
pub fn equations_at(b: &Branch, x: &Isometry3<f64>, out: &mut [f64; MAX_EQUATIONS]) -> usize {
    equations(
        b,
        &x.rotation.to_rotation_matrix(),
        &x.translation.vector,
        out,
    )
}

/// The largest absolute value in `v`.
fn largest(v: &[f64]) -> f64 {
    v.iter().map(|x| x.abs()).fold(0.0, f64::max)
}

/// The subspace of poses where a branch's equations hold, near a base pose
/// on it, in a local chart.
#[derive(Debug, Clone)]
pub struct Manifold {
    /// The branch's equations (as decomposed, before any rewriting).
    eqs: Branch,
    /// The chart's origin, a pose on the subspace.
    base: Isometry3<f64>,
    /// Orthonormal columns: the `dof` tangent directions first, then the
    /// row space of the Jacobian at `base`.
    basis: Matrix6<f64>,
    /// Degrees of freedom.
    dof: usize,
    /// The least-squares inverse of the Jacobian along the row-space
    /// coordinates at `base` (`chord[i][a]`: equation `i`, coordinate
    /// `dof + a`), for the chord steps of the correction.
    chord: Vec<[f64; 6]>,
    /// The unit of the translational coordinates (metres): a twist is
    /// `(length · t, ω)` in the chart's coordinates.
    length: f64,
    /// How many of the equations are rotational (they come first).
    rotational_rows: usize,
}

impl Manifold {
    /// The subspace of `eqs` through `base` (where they hold), or `None`
    /// when the equations leave no freedom there (an isolated pose). Its
    /// coordinates measure translations in the branch's unit
    /// ([`Branch::unit`], the task's extent), or in metres for a task
    /// smaller than a metre: the chart, and its rank test, are then the same
    /// at every larger scale of the task, and a small task's chart is not
    /// narrowed (its reach is set by its turns, ±1 rad, not by its size).
    pub fn at(eqs: Branch, base: Isometry3<f64>) -> Option<Self> {
        let length = eqs.unit().max(1.0);
        let (m, j) = jacobian(&eqs, &base, length);
        let (dof, basis) = tangent_basis(&j);
        if dof == 0 {
            return None;
        }
        // J M (m × c) and its least-squares inverse (M Jᵀ J M)⁻¹ (J M)ᵀ.
        let jm = j.rows(0, m) * basis.columns(dof, 6 - dof);
        let pinv = (jm.transpose() * &jm).try_inverse()? * jm.transpose();
        let chord = (0..m)
            .map(|i| {
                let mut row = [0.0; 6];
                for (a, v) in row.iter_mut().enumerate().take(6 - dof) {
                    *v = pinv[(a, i)];
                }
                row
            })
            .collect();
        Some(Manifold {
            base,
            basis,
            dof,
            rotational_rows: rotational_rows(&eqs),
            eqs,
            chord,
            length,
        })
    }

    /// The unit of the translational coordinates (metres).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The twist of chart coordinates `u`.
    fn twist(&self, u: &Vector6<f64>) -> Vector6<f64> {
        let mut d = self.basis * u;
        for k in 0..3 {
            d[k] *= self.length;
        }
        d
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The chart's origin.
    pub fn base(&self) -> &Isometry3<f64> {
        &self.base
    }

    /// The pose at chart parameters `p` (`p.len()` = [`Self::dof`],
    /// `|pᵢ| ≤` [`CHART_RADIUS`]); `None` outside the chart.
    pub fn instance(&self, p: &[f64]) -> Option<Isometry3<f64>> {
        if p.len() != self.dof || p.iter().any(|x| !x.is_finite() || x.abs() > CHART_RADIUS) {
            return None;
        }
        self.corrected(p, &Vector6::zeros())
    }

    /// The pose of the subspace nearest `target` in the chart's
    /// coordinates: its tangent coordinates kept (clamped to the chart),
    /// corrected onto the subspace along the row space from the target's
    /// own offset (exact to first order; a target on the subspace is its
    /// own projection). `hint` is not needed: the target is the warm start.
    pub fn project(&self, target: &Isometry3<f64>) -> Option<(Params, Isometry3<f64>)> {
        let mut w = twist_between(&self.base, target);
        for k in 0..3 {
            w[k] /= self.length;
        }
        let d = self.basis.transpose() * w;
        let mut p = Params::new();
        for i in 0..self.dof {
            p.push(d[i].clamp(-CHART_RADIUS, CHART_RADIUS));
        }
        let mut lambda = Vector6::zeros();
        for i in self.dof..6 {
            lambda[i] = d[i];
        }
        self.corrected(&p, &lambda).map(|x| (p, x))
    }

    /// `base ⊕ (T p + M λ)` with `λ` (from `lambda0`, entries `dof..6`)
    /// corrected by Gauss–Newton until the equations hold.
    fn corrected(&self, p: &[f64], lambda0: &Vector6<f64>) -> Option<Isometry3<f64>> {
        let c = 6 - self.dof;
        let mut coords = *lambda0;
        coords.as_mut_slice()[..self.dof].copy_from_slice(p);
        let at = |coords: &Vector6<f64>| moved(&self.base, &self.twist(coords));
        let (mut f, mut fp, mut fm) = (
            [0.0; MAX_EQUATIONS],
            [0.0; MAX_EQUATIONS],
            [0.0; MAX_EQUATIONS],
        );
        // Chord steps first (the Jacobian at the base, one evaluation a
        // step), while they converge; then Newton steps.
        let (mut last, mut before) = (f64::INFINITY, coords);
        for _ in 0..CHORD_ITERATIONS {
            let m = equations_at(&self.eqs, &at(&coords), &mut f);
            let now = self.misfit(&f[..m]);
            if now > last {
                // The step made it worse: back to where it started.
                coords = before;
                break;
            }
            if now < CHART_DONE || now > CHORD_RATE * last {
                break;
            }
            (last, before) = (now, coords);
            for a in 0..c {
                let step: f64 = (0..m).map(|i| self.chord[i][a] * f[i]).sum();
                coords[self.dof + a] -= step;
            }
        }
        for _ in 0..CHART_ITERATIONS {
            let m = equations_at(&self.eqs, &at(&coords), &mut f);
            if self.misfit(&f[..m]) < CHART_DONE {
                break;
            }
            // Normal equations on the row-space coordinates (c × c, padded
            // to 6 × 6 with the identity).
            let mut jtj = Matrix6::<f64>::identity();
            let mut jtf = Vector6::<f64>::zeros();
            let mut jac = [[0.0f64; 6]; MAX_EQUATIONS];
            for a in 0..c {
                let k = self.dof + a;
                let mut e = coords;
                e[k] += DIFF_STEP;
                equations_at(&self.eqs, &at(&e), &mut fp);
                e[k] -= 2.0 * DIFF_STEP;
                equations_at(&self.eqs, &at(&e), &mut fm);
                for (row, (p, q)) in jac.iter_mut().zip(fp.iter().zip(fm.iter())).take(m) {
                    row[a] = (p - q) / (2.0 * DIFF_STEP);
                }
            }
            for a in 0..c {
                for b in 0..c {
                    jtj[(a, b)] = (0..m).map(|i| jac[i][a] * jac[i][b]).sum::<f64>();
                }
                jtf[a] = (0..m).map(|i| jac[i][a] * f[i]).sum::<f64>();
            }
            let step = jtj.cholesky()?.solve(&jtf);
            for a in 0..c {
                coords[self.dof + a] -= step[a];
            }
        }
        let x = at(&coords);
        let m = equations_at(&self.eqs, &x, &mut f);
        let finite = x.translation.vector.iter().all(|v| v.is_finite());
        // A correction that went further than the chart is wide reached
        // another sheet of the subspace (past a fold, or a whole turn
        // round): not this chart's point at `p`.
        let strayed = (self.dof..6)
            .map(|k| (coords[k] - lambda0[k]).powi(2))
            .sum::<f64>()
            .sqrt()
            > CHART_RADIUS;
        (finite && !strayed && self.misfit(&f[..m]) < CHART_TOL).then_some(x)
    }

    /// The largest of the equations `f` in metres and radians (their
    /// lengths are in the task's unit: the rotational rows come first).
    fn misfit(&self, f: &[f64]) -> f64 {
        let rows = self.rotational_rows.min(f.len());
        largest(&f[..rows]).max(self.eqs.unit() * largest(&f[rows..]))
    }
}

/// The number `m` of `eqs` and their Jacobian at `x` on twists whose
/// translations are in units of `length` (central differences), with at
/// least six rows (zero rows added below the `m`), so that its SVD gives
/// the whole of V.
fn jacobian(eqs: &Branch, x: &Isometry3<f64>, length: f64) -> (usize, DMatrix<f64>) {
    let (mut f, mut fp, mut fm) = (
        [0.0; MAX_EQUATIONS],
        [0.0; MAX_EQUATIONS],
        [0.0; MAX_EQUATIONS],
    );
    let m = equations_at(eqs, x, &mut f);
    let mut j = DMatrix::<f64>::zeros(m.max(6), 6);
    for a in 0..6 {
        let unit = if a < 3 { length } else { 1.0 };
        let mut d = Vector6::zeros();
        d[a] = DIFF_STEP * unit;
        equations_at(eqs, &moved(x, &d), &mut fp);
        d[a] = -DIFF_STEP * unit;
        equations_at(eqs, &moved(x, &d), &mut fm);
        for i in 0..m {
            j[(i, a)] = (fp[i] - fm[i]) / (2.0 * DIFF_STEP);
        }
    }
    (m, j)
}

/// The degrees of freedom the equations with Jacobian `j` (at least six
/// rows) leave (6 minus its rank) and an orthonormal basis: the null space
/// first, then the row space.
fn tangent_basis(j: &DMatrix<f64>) -> (usize, Matrix6<f64>) {
    let svd = j.clone().svd(false, true);
    let Some(vt) = svd.v_t else {
        return (6, Matrix6::identity());
    };
    let top = svd.singular_values.max().max(1.0);
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    let rank = svd
        .singular_values
        .iter()
        .filter(|&&v| v > RANK_REL * top)
        .count();
    let dof = 6 - rank;
    let mut basis = Matrix6::zeros();
    for (col, &k) in order.iter().enumerate() {
        for r in 0..6 {
            basis[(r, col)] = vt[(k, r)];
        }
    }
    (dof, basis)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fundamental::{Tagged, Translational};
    use nalgebra::{Point3, Unit};

    /// A point of the mobile object on a fixed sphere and another on a
    /// fixed plane: 4 DOF, no closed form in the rules' sense needed here.
    fn point_on_sphere_and_plane() -> (Branch, Isometry3<f64>) {
        let x = Isometry3::from_parts(
            Translation3::new(0.3, -0.2, 0.5),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.2, -0.4, 0.7)),
        );
        let pm = Point3::new(0.1, 0.2, 0.3);
        let qm = Point3::new(-0.4, 0.1, 0.2);
        let centre = x * pm + Vector3::new(0.0, 0.0, 0.8);
        let n = Unit::new_normalize(Vector3::new(1.0, 1.0, 0.2));
        let plane = crate::geometry::Plane::new(x * qm, n.into_inner()).unwrap();
        let mut b = Branch::default();
        b.trans.push(Tagged {
            c: Translational::PointPoint {
                pm,
                pf: centre,
                r: 0.8,
            },
            src: Sources::one(0),
        });
        b.trans.push(Tagged {
            c: Translational::PointPlane { pm: qm, pf: plane },
            src: Sources::one(1),
        });
        (b, x)
    }

    #[test]
    fn rotation_vector_is_the_scaled_axis_small_and_large() {
        for angle in [
            0.0,
            1e-12,
            3e-9,
            1e-6,
            1.9e-4,
            2.1e-4,
            0.3,
            2.0,
            3.1,
            std::f64::consts::PI,
        ] {
            for axis in [Vector3::x(), Vector3::new(0.3, -0.5, 0.8).normalize()] {
                let q = UnitQuaternion::from_scaled_axis(axis * angle);
                let (got, want) = (rotation_vector(&q), q.scaled_axis());
                assert!(
                    (got - want).norm() <= 1e-15 * (1.0 + angle),
                    "{angle}: {got:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn a_point_on_a_sphere_and_one_on_a_plane_leave_four_dof() {
        let (b, x) = point_on_sphere_and_plane();
        let m = Manifold::at(b.clone(), x).unwrap();
        assert_eq!(m.dof(), 4);
        let mut out = [0.0; MAX_EQUATIONS];
        for p in [[0.3, -0.2, 0.5, 0.1], [-0.9, 0.9, -0.9, 0.9], [0.0; 4]] {
            let y = m.instance(&p).unwrap();
            let n = equations_at(&b, &y, &mut out);
            assert!(largest(&out[..n]) < 1e-11, "{p:?}");
            // The chart's coordinates of the instance are its parameters.
            let (q, z) = m.project(&y).unwrap();
            assert!(
                (Vector6::from_iterator(q.iter().copied().chain([0.0, 0.0]))
                    - Vector6::from_iterator(p.iter().copied().chain([0.0, 0.0])))
                .norm()
                    < 1e-9
            );
            assert!(twist_between(&y, &z).norm() < 1e-9);
        }
        assert!(m.instance(&[1.5, 0.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn projection_lands_on_the_subspace_and_keeps_what_is_on_it() {
        let (b, x) = point_on_sphere_and_plane();
        let m = Manifold::at(b.clone(), x).unwrap();
        let target = moved(&x, &Vector6::new(0.05, -0.1, 0.2, 0.1, 0.0, -0.1));
        let (_, y) = m.project(&target).unwrap();
        let mut out = [0.0; MAX_EQUATIONS];
        let n = equations_at(&b, &y, &mut out);
        assert!(largest(&out[..n]) < 1e-11);
        let (_, z) = m.project(&y).unwrap();
        assert!(twist_between(&y, &z).norm() < 1e-9);
        let (_, at_base) = m.project(&x).unwrap();
        assert!(twist_between(&x, &at_base).norm() < 1e-12);
    }

    #[test]
    fn an_isolated_pose_has_no_chart() {
        let (mut b, x) = point_on_sphere_and_plane();
        // Three points pinned: the pose is fixed.
        for (i, pm) in [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ]
        .into_iter()
        .enumerate()
        {
            b.trans.push(Tagged {
                c: Translational::PointPoint {
                    pm,
                    pf: x * pm,
                    r: 0.0,
                },
                src: Sources::one(2 + i),
            });
        }
        assert!(Manifold::at(b, x).is_none());
    }
}
