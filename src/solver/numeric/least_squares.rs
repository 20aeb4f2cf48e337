//! The weighted least squares the certified search's exclusion test runs
//! on its widened linear rows, with closed-form 3×3 eigenvalues, and where
//! a line passes within a distance of a point.

use arrayvec::ArrayVec;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Eigenvalues of the weighted normal matrix below this fraction of the
/// largest are directions the linear rows do not fix.
const RANK_EPS: f64 = 1e-10;

/// A weighted normal matrix whose eigenvalues are this far apart or less
/// is solved by Cholesky (else by its eigenvectors, with a rank decision).
const WELL_CONDITIONED: f64 = 1e-10;

/// What the closed-form eigenvalues may be off by, relative to the largest.
pub(super) const EIGEN_ROUNDING: f64 = 1e-12;

/// A linear condition `a(R)·t = b(R)` at the box's centre, and how far
/// `a(R)·t − b(R)` can move over the box (`delta`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Row {
    pub(super) a: Vector3<f64>,
    pub(super) b: f64,
    pub(super) delta: f64,
}

/// The weighted least-squares fit of rows within the directions `p`
/// projects on.
pub(super) struct Fit {
    /// Σ ((p a)·t̂ − b)²/δ'² at the minimiser t̂.
    pub(super) value: f64,
    pub(super) t: Vector3<f64>,
    /// The directions the weighted rows fix (eigenvalue above
    /// [`RANK_EPS`] of the largest).
    pub(super) fixed: ArrayVec<Vector3<f64>, 3>,
    /// The smallest eigenvalue along them.
    pub(super) lowest: f64,
}

/// Least squares of `rows` with each row's `a` projected by `p` and its
/// widening grown by `|a − p a|·bound` (the part of `a·t` left out, for
/// `|t| ≤ bound`).
pub(super) fn least_squares(rows: &[Row], p: &Matrix3<f64>, bound: f64) -> Option<Fit> {
    let widened = |r: &Row| {
        r.delta
            + if bound > 0.0 {
                (r.a - p * r.a).norm() * bound
            } else {
                0.0
            }
    };
    let (mut n, mut g) = (Matrix3::zeros(), Vector3::zeros());
    for r in rows {
        let d = widened(r);
        let a = p * r.a / d;
        n += a * a.transpose();
        g += a * (r.b / d);
    }
    let (low, top) = eigen_range(&n);
    if !(top > 0.0 && top.is_finite()) {
        return None;
    }
    let mut fit = Fit {
        value: 0.0,
        t: Vector3::zeros(),
        fixed: ArrayVec::new(),
        lowest: f64::INFINITY,
    };
    // Well-conditioned (the common case): Cholesky, the eigenvalues in
    // closed form (the smallest lowered by its rounding: ρ only grows).
    if low > WELL_CONDITIONED * top {
        if let Some(ch) = n.cholesky() {
            fit.t = ch.solve(&g);
            fit.lowest = low - EIGEN_ROUNDING * top;
            fit.fixed.extend([Vector3::x(), Vector3::y(), Vector3::z()]);
            fit.value = rows
                .iter()
                .map(|r| (((p * r.a).dot(&fit.t) - r.b) / widened(r)).powi(2))
                .sum();
            return Some(fit);
        }
    }
    let eig = SymmetricEigen::new(n);
    let top = eig.eigenvalues.max();
    for i in 0..3 {
        let (l, v) = (eig.eigenvalues[i], eig.eigenvectors.column(i).into_owned());
        if l > RANK_EPS * top {
            fit.t += v * (v.dot(&g) / l);
            fit.lowest = fit.lowest.min(l);
            fit.fixed.push(v);
        }
    }
    fit.value = rows
        .iter()
        .map(|r| (((p * r.a).dot(&fit.t) - r.b) / widened(r)).powi(2))
        .sum();
    Some(fit)
}

/// The smallest and largest eigenvalues of a symmetric 3×3 matrix, in
/// closed form (trigonometric; absolute error a few ulps of the largest).
pub(super) fn eigen_range(m: &Matrix3<f64>) -> (f64, f64) {
    let off = m[(0, 1)].powi(2) + m[(0, 2)].powi(2) + m[(1, 2)].powi(2);
    let d = [m[(0, 0)], m[(1, 1)], m[(2, 2)]];
    if off == 0.0 {
        let lo = d[0].min(d[1]).min(d[2]);
        let hi = d[0].max(d[1]).max(d[2]);
        return (lo, hi);
    }
    let q = (d[0] + d[1] + d[2]) / 3.0;
    let p2 = (d[0] - q).powi(2) + (d[1] - q).powi(2) + (d[2] - q).powi(2) + 2.0 * off;
    let p = (p2 / 6.0).sqrt();
    let b = (m - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let hi = q + 2.0 * p * phi.cos();
    let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    (lo, hi)
}

/// The `s` where `|q + s·qv| ≤ radius`: an interval, or `None` when there
/// is none (`qv = 0`: every `s` or none).
pub(super) fn within_on_line(
    q: &Vector3<f64>,
    qv: &Vector3<f64>,
    radius: f64,
) -> Option<(f64, f64)> {
    if radius < 0.0 {
        return None;
    }
    let (a, b, c) = (qv.norm_squared(), q.dot(qv), q.norm_squared());
    if a == 0.0 {
        return (c <= radius * radius).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let disc = b * b - a * (c - radius * radius);
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    Some(((-b - root) / a, (-b + root) / a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_eigenvalues_agree_with_the_iterative_ones() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..200 {
            let a = Matrix3::from_fn(|_, _| next());
            let m = a * a.transpose();
            let e = SymmetricEigen::new(m).eigenvalues;
            let (lo, hi) = eigen_range(&m);
            assert!(
                (lo - e.min()).abs() < 1e-12 && (hi - e.max()).abs() < 1e-12,
                "{lo} {hi} {e}"
            );
        }
        assert_eq!(
            eigen_range(&Matrix3::from_diagonal(&Vector3::new(2.0, 0.5, 1.0))),
            (0.5, 2.0)
        );
    }
}
