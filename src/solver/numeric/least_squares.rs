//! The weighted least squares the certified search's exclusion test runs
//! on its widened linear rows, with closed-form 3×3 eigenvalues, and where
//! a line passes within a distance of a point.

use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Vector3};

/// Singular values of the weighted rows below this fraction of the
/// largest are directions they do not fix (rounding leaves them about
/// `ε` of the largest: far below this; rows weighted 10⁶ apart, as a
/// locus that does not move beside one that does, stay far above).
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
    /// A lower bound on the least Σ ((p a)·t − b)²/δ'² (its value at t̂,
    /// less what rounding can leave of the minimum: [`least_squares`]).
    pub(super) value: f64,
    /// The minimiser found, `t̂`.
    pub(super) t: Vector3<f64>,
    /// A bound on its distance to the true minimiser, along the
    /// directions fixed.
    pub(super) off: f64,
    /// The directions the weighted rows fix (singular value above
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
    // The weighted rows: a·t = c for each.
    let weighted: ArrayVec<(Vector3<f64>, f64), MAX_WEIGHTED> = rows
        .iter()
        .take(MAX_WEIGHTED)
        .map(|r| {
            let d = widened(r);
            (p * r.a / d, r.b / d)
        })
        .collect();
    let (mut n, mut g) = (Matrix3::zeros(), Vector3::zeros());
    for (a, c) in &weighted {
        n += a * a.transpose();
        g += a * *c;
    }
    let (low, top) = eigen_range(&n);
    if !(top > 0.0 && top.is_finite()) {
        return None;
    }
    // Well-conditioned (the common case): Cholesky, the eigenvalues in
    // closed form (the smallest lowered by its rounding: ρ only grows).
    // Else the normal matrix has lost what its weak directions are (its
    // eigenvectors there can be off by any angle): the singular values of
    // the rows themselves, triangulated.
    let cholesky = (low > WELL_CONDITIONED * top)
        .then(|| n.cholesky())
        .flatten();
    let (t, fixed, lowest) = match cholesky {
        Some(ch) => {
            let mut t = ch.solve(&g);
            for _ in 0..REFINEMENTS {
                t -= ch.solve(&gradient(&weighted, &t).0);
            }
            let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
            (t, axes.into(), low - EIGEN_ROUNDING * top)
        }
        None => singular(&weighted)?,
    };
    // What rounding leaves of the minimiser: with `r` the gradient at t̂
    // along the directions fixed, the true one is within `|r|/λ` of t̂ and
    // the minimum at most `|r|²/λ` below the value at t̂. Along a
    // direction not fixed the value can still fall, by at most twice the
    // gradient there times how far t moves (`|t| ≤ bound`; unbounded: no
    // bound on the minimum).
    let (r, slop) = gradient(&weighted, &t);
    let along: Vector3<f64> = fixed.iter().map(|v| v * v.dot(&r)).sum();
    let miss = along.norm() + slop;
    let across = (r - along).norm() + if fixed.len() < 3 { slop } else { 0.0 };
    let falls = match across {
        0.0 => 0.0,
        _ if bound > 0.0 => 2.0 * (bound + t.norm()) * across,
        _ => f64::INFINITY,
    };
    let value: f64 = weighted.iter().map(|(a, c)| (a.dot(&t) - c).powi(2)).sum();
    Some(Fit {
        value: value - miss * miss / lowest - falls,
        t,
        off: miss / lowest,
        fixed,
        lowest,
    })
}

/// Rows one fit weighs at most (as many as a test holds).
const MAX_WEIGHTED: usize = 48;

/// Refinements of the Cholesky solution (each one more solve).
const REFINEMENTS: usize = 1;

/// Rounding of a gradient `Σ a(a·t − c)`, relative to `Σ |a|(|a||t| + |c|)`.
const GRADIENT_ROUNDING: f64 = 1e-15;

/// The gradient `Σ a(a·t − c)` of half the weighted squares at `t`, and
/// a bound on its rounding.
fn gradient(weighted: &[(Vector3<f64>, f64)], t: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let (mut r, mut size) = (Vector3::zeros(), 0.0);
    for (a, c) in weighted {
        r += a * (a.dot(t) - c);
        size += a.norm() * (a.norm() * t.norm() + c.abs());
    }
    (r, GRADIENT_ROUNDING * size)
}

/// The least squares of ill-conditioned weighted rows: triangulated by
/// Givens rotations (`R t = z` holds their squares), then by the singular
/// value decomposition of `R` ([`one_sided_jacobi`]). The
/// minimiser over the directions fixed (singular value above
/// [`RANK_EPS`] of the largest), those directions, and the smallest
/// eigenvalue along them, lowered by its rounding.
fn singular(
    weighted: &[(Vector3<f64>, f64)],
) -> Option<(Vector3<f64>, ArrayVec<Vector3<f64>, 3>, f64)> {
    let (mut r, mut z) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
    for &(a, c) in weighted {
        let (mut x, mut y) = (a, c);
        for k in 0..3 {
            if x[k] == 0.0 {
                continue;
            }
            let h = (r[(k, k)] * r[(k, k)] + x[k] * x[k]).sqrt();
            let (cs, sn) = (r[(k, k)] / h, x[k] / h);
            for j in k..3 {
                let (u, v) = (r[(k, j)], x[j]);
                r[(k, j)] = cs * u + sn * v;
                x[j] = cs * v - sn * u;
            }
            let (u, v) = (z[k], y);
            z[k] = cs * u + sn * v;
            y = cs * v - sn * u;
        }
    }
    // R = B Vᵀ with B's columns orthogonal, of lengths the singular values.
    let (b, v) = one_sided_jacobi(&r);
    let sigma = b.map(|c| c.norm());
    let largest = sigma.iter().copied().fold(0.0, f64::max);
    let (mut t, mut fixed, mut least) = (Vector3::zeros(), ArrayVec::new(), f64::INFINITY);
    for i in 0..3 {
        let s = sigma[i];
        if s > RANK_EPS * largest {
            t += v[i] * (b[i].dot(&z) / (s * s));
            fixed.push(v[i]);
            least = least.min(s);
        }
    }
    let lowest = (least - SINGULAR_ROUNDING * largest).powi(2);
    (!fixed.is_empty()).then_some((t, fixed, lowest))
}

/// What the singular values of triangulated rows may be off by, relative
/// to the largest (rounding: a few hundred ulps).
const SINGULAR_ROUNDING: f64 = 1e-13;

/// The columns of `B` and `V` with `R = B Vᵀ`, `V` orthogonal and `B`'s
/// columns orthogonal (their lengths `R`'s singular values, `V`'s columns
/// its right singular vectors), by one-sided Jacobi rotations of `R`'s
/// columns: accurate to rounding over the gaps between singular values,
/// not their squares (as through the eigenvectors of `RᵀR`).
fn one_sided_jacobi(r: &Matrix3<f64>) -> ([Vector3<f64>; 3], [Vector3<f64>; 3]) {
    // Each rotation turns two of B's columns and the same two of V's.
    let mut b: [Vector3<f64>; 3] = [0, 1, 2].map(|i| r.column(i).into_owned());
    let mut v: [Vector3<f64>; 3] = [Vector3::x(), Vector3::y(), Vector3::z()];
    // Columns orthogonal to rounding of the largest's square are done
    // (else a column at rounding's size would turn for ever).
    let floor = f64::EPSILON * f64::EPSILON * r.norm_squared();
    for _ in 0..JACOBI_SWEEPS {
        let mut rotated = false;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let (alpha, beta) = (b[p].norm_squared(), b[q].norm_squared());
            let gamma = b[p].dot(&b[q]);
            if gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() + floor {
                continue;
            }
            rotated = true;
            let zeta = (beta - alpha) / (2.0 * gamma);
            let t = zeta.signum() / (zeta.abs() + (zeta * zeta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = c * t;
            for m in [&mut b, &mut v] {
                let (cp, cq) = (m[p], m[q]);
                m[p] = cp * c - cq * s;
                m[q] = cp * s + cq * c;
            }
        }
        if !rotated {
            break;
        }
    }
    (b, v)
}

/// Below this `1 − r²` (two eigenvalues nearly equal against their
/// spread) the trigonometric form's arccosine amplifies the rounding of
/// `r` past [`EIGEN_ROUNDING`]: its error is about `ε·p / √(1 − r²)`, so
/// √ε of the largest eigenvalue at a double root.
const TRIGONOMETRIC_LIMIT: f64 = 1e-5;

/// The smallest and largest eigenvalues of a symmetric 3×3 matrix (absolute
/// error a few ulps of the largest): in closed form (trigonometric). Near a
/// double eigenvalue that form can lose half the digits of the pair's (the
/// normal matrix of two rows, or of rows weighted 10⁴ apart, has two
/// eigenvalues near 0 beside a large one), so there the smallest is kept
/// only when no eigenvalue lies below it less [`EIGEN_ROUNDING`] (the
/// shifted matrix's pivots, [`below`]), else taken from Jacobi rotations
/// ([`jacobi`]).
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
    if 1.0 - r * r < TRIGONOMETRIC_LIMIT && below(m, lo - EIGEN_ROUNDING * hi.abs(), hi) != Some(0)
    {
        let e = jacobi(m);
        return (e[0], e[2]);
    }
    (lo, hi)
}

/// Sweeps of [`jacobi`] at most (it converges quadratically: three or
/// four on a 3×3).
const JACOBI_SWEEPS: usize = 8;

/// The eigenvalues of a symmetric 3×3 matrix, ascending, by cyclic Jacobi
/// rotations (each exact to rounding of the matrix's size; off-diagonal
/// entries are driven below rounding of the diagonal's): no eigenvectors,
/// so a few hundred flops.
fn jacobi(m: &Matrix3<f64>) -> [f64; 3] {
    let mut a = *m;
    for _ in 0..JACOBI_SWEEPS {
        let off = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
        let diag = a[(0, 0)].powi(2) + a[(1, 1)].powi(2) + a[(2, 2)].powi(2);
        if off <= f64::EPSILON * f64::EPSILON * diag {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a[(p, q)];
            if apq == 0.0 {
                continue;
            }
            // The rotation zeroing a_pq: t = tan of its angle, the smaller root.
            let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            a[(p, p)] -= t * apq;
            a[(q, q)] += t * apq;
            a[(p, q)] = 0.0;
            a[(q, p)] = 0.0;
            let k = 3 - p - q;
            let (akp, akq) = (a[(k, p)], a[(k, q)]);
            a[(k, p)] = c * akp - s * akq;
            a[(p, k)] = a[(k, p)];
            a[(k, q)] = s * akp + c * akq;
            a[(q, k)] = a[(k, q)];
        }
    }
    let mut e = [a[(0, 0)], a[(1, 1)], a[(2, 2)]];
    e.sort_by(f64::total_cmp);
    e
}

/// The middle eigenvalue of a symmetric 3×3 matrix whose smallest and
/// largest are `low` and `top` ([`eigen_range`]), as accurately: the
/// trace's rest where no more than one eigenvalue lies below it less
/// [`EIGEN_ROUNDING`] ([`below`]), else from Jacobi rotations.
pub(super) fn eigen_middle(m: &Matrix3<f64>, low: f64, top: f64) -> f64 {
    let mid = m.trace() - low - top;
    if below(m, mid - EIGEN_ROUNDING * top.abs(), top) == Some(1) {
        return mid;
    }
    jacobi(m)[1]
}

/// How many eigenvalues of the symmetric `m` lie below `s` (Sylvester's
/// inertia: the negative pivots of `m − sI = LDLᵀ`), or `None` when a
/// pivot is within rounding of zero against `scale` (the largest
/// eigenvalue's size), where the count is not sure.
fn below(m: &Matrix3<f64>, s: f64, scale: f64) -> Option<usize> {
    let tiny = PIVOT_EPS * scale.abs();
    let a = m - Matrix3::identity() * s;
    let d1 = a[(0, 0)];
    if d1.abs() <= tiny {
        return None;
    }
    let (s11, s12, s22) = (
        a[(1, 1)] - a[(1, 0)] * a[(1, 0)] / d1,
        a[(2, 1)] - a[(1, 0)] * a[(2, 0)] / d1,
        a[(2, 2)] - a[(2, 0)] * a[(2, 0)] / d1,
    );
    if s11.abs() <= tiny {
        return None;
    }
    let d3 = s22 - s12 * s12 / s11;
    if d3.abs() <= tiny {
        return None;
    }
    Some([d1, s11, d3].iter().filter(|&&d| d < 0.0).count())
}

/// A pivot within this fraction of the largest eigenvalue of zero leaves
/// the inertia unsure (rounding is a few ulps of it; the shift is
/// [`EIGEN_ROUNDING`] of it).
const PIVOT_EPS: f64 = 1e-14;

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

/// The most rows [`four_rows_miss`] takes four at a time (70 sets of
/// four).
const FOUR_ROWS_UP_TO: usize = 8;

/// Whether four of `rows` leave no translation `|t| ≤ bound` (`bound`
/// infinite: none known): the combination `y` of their `a` that cancels
/// `t` (each the cofactor of the other three) has `|y·b|` above what the
/// widenings allow, `Σ|yᵢ|δᵢ` (Farkas). In three dimensions, slabs that
/// have no common point always have four that have none (Helly), and for
/// four this test is exact; the weighted least squares allows up to `√m`
/// times as much (its `Σ (a·t − b)²/δ² ≤ m`). At most [`FOUR_ROWS_UP_TO`]
/// rows; in floating point with a relative margin of [`EIGEN_ROUNDING`].
pub(super) fn four_rows_miss(rows: &[Row], bound: f64) -> bool {
    let m = rows.len();
    if !(4..=FOUR_ROWS_UP_TO).contains(&m) {
        return false;
    }
    let det = |i: usize, j: usize, k: usize| rows[i].a.dot(&rows[j].a.cross(&rows[k].a));
    let miss = |idx: [usize; 4]| {
        let [i, j, k, l] = idx;
        let y = [det(j, k, l), -det(i, k, l), det(i, j, l), -det(i, j, k)];
        let (mut lhs, mut allowed, mut size) = (0.0, 0.0, 0.0);
        let mut cancel = Vector3::zeros();
        for (r, yr) in idx.iter().map(|&r| &rows[r]).zip(y) {
            lhs += yr * r.b;
            allowed += yr.abs() * r.delta;
            size += yr.abs() * (r.b.abs() + r.delta + r.a.norm());
            cancel += r.a * yr;
        }
        // What rounding leaves of the cancellation, over |t| ≤ bound.
        let left = if bound.is_finite() {
            cancel.norm() * bound
        } else {
            0.0
        };
        size > 0.0 && lhs.abs() > allowed + left + EIGEN_ROUNDING * size
    };
    (0..m).any(|i| (i + 1..m).any(|j| (j + 1..m).any(|k| (k + 1..m).any(|l| miss([i, j, k, l])))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::numeric::draws::{rng, unit};
    use nalgebra::SymmetricEigen;
    use rand::Rng;

    #[test]
    fn closed_form_and_jacobi_eigenvalues_agree_with_the_iterative_ones() {
        let mut g = rng(7);
        let mut next = || g.gen_range(-0.5..0.5);
        for _ in 0..200 {
            let a = Matrix3::from_fn(|_, _| next());
            let m = a * a.transpose();
            let e = SymmetricEigen::new(m).eigenvalues;
            let (lo, hi) = eigen_range(&m);
            assert!(
                (lo - e.min()).abs() < 1e-12 && (hi - e.max()).abs() < 1e-12,
                "{lo} {hi} {e}"
            );
            let mut sorted = e;
            sorted.as_mut_slice().sort_by(f64::total_cmp);
            for (j, x) in jacobi(&m).iter().zip(sorted.iter()) {
                assert!((j - x).abs() < 1e-14, "Jacobi {j} for {x}");
            }
        }
        assert_eq!(
            eigen_range(&Matrix3::from_diagonal(&Vector3::new(2.0, 0.5, 1.0))),
            (0.5, 2.0)
        );
    }

    /// Normal matrices of rows weighted far apart, or of two rows (a large
    /// eigenvalue, and one or two near 0): the smallest and the middle one
    /// are never above the true ones by [`EIGEN_ROUNDING`] of the
    /// largest, and the smallest is at most √ε of the largest below (the
    /// trigonometric form alone found 3.4e3 for an exact 0 beside 4.5e12,
    /// and so proved a region empty that held a solution).
    #[test]
    fn the_smallest_eigenvalue_beside_a_large_one_is_never_overestimated() {
        let mut g = rng(11);
        let mut worst: f64 = 0.0;
        for k in 0..3000 {
            let top = 10f64.powf(g.gen_range(-6.0..6.0));
            let small = top * 10f64.powf(g.gen_range(-16.0..0.0));
            let least = [0.0, small * 1e-3, small * 0.999][k % 3];
            // Orthonormal axes.
            let e1 = unit(&mut g).into_inner();
            let e2 = e1.cross(&unit(&mut g)).normalize();
            let e3 = e1.cross(&e2);
            let m = e1 * e1.transpose() * top
                + e2 * e2.transpose() * small
                + e3 * e3.transpose() * least;
            let (lo, hi) = eigen_range(&m);
            let mid = eigen_middle(&m, lo, hi);
            let (over, under) = ((lo - least) / top, (least - lo) / top);
            worst = worst.max(under);
            assert!(
                over < EIGEN_ROUNDING,
                "case {k}: {lo:e} for {least:e} beside {top:e} and {small:e}"
            );
            assert!(
                under < 1e-7,
                "case {k}: {lo:e} for {least:e} beside {top:e} and {small:e}"
            );
            assert!(
                (mid - small) / top < EIGEN_ROUNDING,
                "case {k}: middle {mid:e} for {small:e}"
            );
            assert!((hi - top).abs() < 1e-7 * top);
        }
        println!("farthest below the smallest, per the largest: {worst:e}");
    }

    /// `m` rows that `t_star` holds within their widenings (1e-9 … 1), some
    /// nearly parallel to the first; of lengths 0.5 … 2 when `scaled`,
    /// else unit.
    fn rows_held_by(
        g: &mut crate::solver::numeric::draws::Rng8,
        m: usize,
        t_star: &Vector3<f64>,
        scaled: bool,
    ) -> Vec<Row> {
        let base = unit(g).into_inner();
        (0..m)
            .map(|k| {
                let a = match k % 3 {
                    1 => {
                        let tilt = 10f64.powf(g.gen_range(-6.0..0.0));
                        (base + unit(g).into_inner() * tilt).normalize()
                    }
                    _ if scaled => unit(g).into_inner() * g.gen_range(0.5..2.0),
                    _ => unit(g).into_inner(),
                };
                let delta = 10f64.powf(g.gen_range(-9.0..0.0));
                let b = a.dot(t_star) + g.gen_range(-1.0..1.0) * delta;
                Row { a, b, delta }
            })
            .collect()
    }

    /// Four to eight rows that a point `t*` holds (some nearly parallel
    /// to the first, widenings 1e-9 … 1, `t*` within the bound or none
    /// known) are never called a miss; rows off by what the least squares
    /// allows and Farkas does not are.
    #[test]
    fn four_rows_miss_only_where_no_translation_meets_them() {
        let mut g = rng(17);
        for case in 0..20_000 {
            let m = 4 + case % 5;
            let bound = g.gen_range(0.5..4.5);
            let t_star = unit(&mut g).into_inner() * bound * g.gen_range(0.0..1.0);
            let rows = rows_held_by(&mut g, m, &t_star, true);
            let known = if case % 2 == 0 { bound } else { f64::INFINITY };
            assert!(!four_rows_miss(&rows, known), "case {case}: {rows:?}");
        }
        // The faces of a tetrahedron (normals summing to 0), all at 0.4
        // beyond t = 0, one widened by 1 and three by 0.1: the combination
        // (1, 1, 1, 1) leaves 1.6 against 1.3, so no t meets them; the
        // least squares allows 2·|(1, 0.1, 0.1, 0.1)| = 2.03.
        let n = [
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(1.0, -1.0, -1.0),
            Vector3::new(-1.0, 1.0, -1.0),
            Vector3::new(-1.0, -1.0, 1.0),
        ];
        let rows: Vec<Row> = n
            .iter()
            .zip([1.0, 0.1, 0.1, 0.1])
            .map(|(a, delta)| Row {
                a: a.normalize(),
                b: 0.4,
                delta,
            })
            .collect();
        assert!(four_rows_miss(&rows, f64::INFINITY));
        let fit = least_squares(&rows, &Matrix3::identity(), 0.0).unwrap();
        assert!(
            fit.value <= 4.0,
            "the least squares excludes it too: {}",
            fit.value
        );
        // At 0.3 beyond: 1.2 against 1.3, t = 0.3 n₀ + … exists.
        let near: Vec<Row> = rows.iter().map(|r| Row { b: 0.3, ..*r }).collect();
        assert!(!four_rows_miss(&near, f64::INFINITY));
    }

    /// Two rows weighted 10⁴ apart (a point on a plane that does not move
    /// beside one that does, seen from the mobile object) and fitted
    /// again within the directions they fix: the fit finds the line they
    /// meet on (value 0), where through the normal matrix's eigenvectors
    /// it found a point 0.07 m off with value 2.7e7, and so proved a
    /// cell empty that held a solution.
    #[test]
    fn rows_weighted_far_apart_are_fitted_where_they_meet() {
        let rows = [
            Row {
                a: Vector3::new(0.1371873723701692, -0.46838921690441654, 0.872806488489766),
                b: 1.1294630562537956e-1,
                delta: 1.0662040508472703e-9,
            },
            Row {
                a: Vector3::new(
                    -0.5977949651708779,
                    -0.3114111567662464,
                    -0.7386909171350742,
                ),
                b: -9.852823241298159e-3,
                delta: 1.0662040508472703e-5,
            },
        ];
        let first = least_squares(&rows, &Matrix3::identity(), 0.0).unwrap();
        assert_eq!(first.fixed.len(), 2);
        let mut p = Matrix3::zeros();
        for v in &first.fixed {
            p += v * v.transpose();
        }
        let fit = least_squares(&rows, &p, 3.57).unwrap();
        assert_eq!(fit.fixed.len(), 2);
        assert!(fit.value < 1e-6, "{}", fit.value);
        for r in &rows {
            assert!((r.a.dot(&fit.t) - r.b).abs() < 1e-3 * r.delta);
        }
        assert!(fit.off < 1e-6, "{}", fit.off);
    }

    /// The contract the exclusion test relies on, over random rows a
    /// point `t*` (`|t*| ≤ T`) satisfies within their widenings, the
    /// widenings spread up to 10⁹ apart and the normals up to nearly
    /// parallel: the fit (again within the directions it fixes, with the
    /// rest bounded by `T`, as the search does) never exceeds what the
    /// rows allow, and `t*` is within ρ of t̂ along the directions fixed.
    /// Dropping a direction of rows weighted far apart (a singular value
    /// below 10⁻⁵ of the largest, as the normal matrix's rank decision at
    /// 10⁻¹⁰ of its eigenvalues did) without bounding how far the value
    /// can fall along it breaks it (case 67: value 1.1e4 over 4).
    #[test]
    fn a_point_the_widened_rows_hold_is_never_excluded() {
        let mut g = rng(5);
        let mut projected = 0;
        for case in 0..20_000 {
            let m = 2 + case % 5;
            let bound = g.gen_range(0.5..4.5);
            let t_star = unit(&mut g).into_inner() * bound * g.gen_range(0.0..1.0);
            let rows = rows_held_by(&mut g, m, &t_star, false);
            let first = least_squares(&rows, &Matrix3::identity(), 0.0).unwrap();
            let fit = if first.fixed.len() == 3 {
                first
            } else {
                projected += 1;
                let mut p = Matrix3::zeros();
                for v in &first.fixed {
                    p += v * v.transpose();
                }
                least_squares(&rows, &p, bound).unwrap()
            };
            let allowed = m as f64 * (1.0 + 1e-9);
            assert!(
                fit.value <= allowed,
                "case {case}: value {:e} over {allowed}",
                fit.value
            );
            let rho = ((allowed - fit.value) / fit.lowest).sqrt() + fit.off;
            let x = t_star - fit.t;
            let across: f64 = fit
                .fixed
                .iter()
                .map(|v| v.dot(&x).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                across <= rho * (1.0 + 1e-9),
                "case {case}: t* {across:e} from t̂, past {rho:e}"
            );
        }
        assert!(projected > 1000, "only {projected} fits were projected");
    }
}
