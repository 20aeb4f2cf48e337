//! A certified search along a one-parameter family of rotations (DESIGN.md
//! 3.10): which rotations of `R(θ) = Rot(axis, θ)·R0` admit a translation
//! satisfying every translational constraint of a branch. Branch and
//! prune over θ: an interval is excluded when the translational loci,
//! each widened by how far it can move while the rotation stays within
//! the interval, cannot meet ([`excluded`]); the rest is halved down to
//! [`RESOLUTION`]. What is left is a set of clusters of tiny intervals,
//! every one of which must hold a root the caller polishes, or the search
//! proves nothing.
//!
//! The guarantee: every θ of the family where the loci meet lies in a
//! returned cluster. The widening is exact geometry (a rotation by at most
//! `w` moves a vector `v` by at most `w·|v|`), evaluated in floating point
//! with a margin of [`SLACK`] of the problem's scale (not with outward
//! rounding).

use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};

use crate::fundamental::Translational;
use crate::geometry::plane_basis;

/// Intervals are halved down to this width (radians); the roots inside a
/// cluster of such intervals are one root to the search.
pub const RESOLUTION: f64 = 1e-7;

/// Most interval tests a search makes before it gives up (its budget).
pub const BUDGET: usize = 40_000;

/// The first split of the whole turn.
const FIRST_SPLIT: usize = 64;

/// Relative margin added to every widening: rounding of the evaluation.
const SLACK: f64 = 1e-12;

/// Eigenvalues of the weighted normal matrix below this fraction of the
/// largest are directions the linear rows do not fix.
const RANK_EPS: f64 = 1e-10;

/// Linear rows one test holds (every constraint gives at most three, each
/// pair of spheres one more).
const MAX_ROWS: usize = 64;

/// What the search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Clusters {
    /// Disjoint parameter ranges `(lo, hi)`, each a run of intervals that
    /// could not be excluded: every root of the family lies in one.
    pub ranges: Vec<(f64, f64)>,
    /// Intervals tested.
    pub tests: usize,
}

/// The branch-and-prune search over `θ ∈ [−π, π)` of the rotations
/// `rot(θ)` (a family turning at unit speed: `rot(θ)` and `rot(θ')` differ
/// by a rotation of angle `|θ − θ'|`) for translational constraints
/// `trans`: `None` when the budget ran out.
pub fn search(rot: impl Fn(f64) -> Rotation3<f64>, trans: &[Translational]) -> Option<Clusters> {
    use std::f64::consts::PI;
    let step = 2.0 * PI / FIRST_SPLIT as f64;
    let mut stack: Vec<(f64, f64)> = (0..FIRST_SPLIT)
        .rev()
        .map(|i| (-PI + step * i as f64, -PI + step * (i + 1) as f64))
        .collect();
    let mut left: Vec<(f64, f64)> = Vec::new();
    let mut tests = 0;
    while let Some((lo, hi)) = stack.pop() {
        tests += 1;
        if tests > BUDGET {
            return None;
        }
        let (mid, w) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        if excluded(&rot(mid), w, trans) {
            continue;
        }
        if hi - lo <= RESOLUTION {
            left.push((lo, hi));
            continue;
        }
        // The lower half is tested first: `left` stays sorted.
        stack.push((mid, hi));
        stack.push((lo, mid));
    }
    let mut ranges: Vec<(f64, f64)> = Vec::new();
    for (lo, hi) in left {
        match ranges.last_mut() {
            Some(last) if lo <= last.1 => last.1 = hi,
            _ => ranges.push((lo, hi)),
        }
    }
    Some(Clusters { ranges, tests })
}

/// A linear condition `a(R)·t = b(R)` at the box's centre, and how far
/// `a(R)·t − b(R)` can move over the box (`delta`).
#[derive(Debug, Clone, Copy)]
struct Row {
    a: Vector3<f64>,
    b: f64,
    delta: f64,
}

/// A quadric condition `dist(t, centre or axis) = r` at the box's centre,
/// and how far the distance can move over the box.
#[derive(Debug, Clone, Copy)]
struct Shell {
    c: Vector3<f64>,
    /// The axis direction (`None`: a sphere about `c`).
    axis: Option<Vector3<f64>>,
    r: f64,
    delta: f64,
}

/// Rows and shells of one test, before the translation bound is known:
/// each row's widening is `delta + turn·T` for translations `|t| ≤ T`.
#[derive(Default)]
struct Conditions {
    rows: ArrayVec<(Row, f64), MAX_ROWS>,
    shells: ArrayVec<(Shell, f64), 16>,
    /// `|a(R)·t| ≤ B` (a, B, how far a turns) from the shells, for the
    /// bound on `|t|` only.
    limits: ArrayVec<(Vector3<f64>, f64, f64), 32>,
    /// Bounds `|t| ≤ T` that hold whatever the other conditions.
    bound: f64,
}

impl Conditions {
    fn limit(&mut self, a: Vector3<f64>, b: f64, turn: f64) {
        if !self.limits.is_full() {
            self.limits.push((a, b, turn));
        }
    }

    fn row(&mut self, a: Vector3<f64>, b: f64, delta: f64, turn: f64) {
        if !self.rows.is_full() {
            self.rows.push((Row { a, b, delta }, turn));
        }
    }
}

/// Whether no rotation within angle `w` of `r0` admits a translation
/// satisfying every constraint of `trans` (true only when proven).
pub fn excluded(r0: &Rotation3<f64>, w: f64, trans: &[Translational]) -> bool {
    conditions(r0, w, trans).excluded()
}

/// The translation that best satisfies the linear conditions of `trans`
/// at rotation `r0` (a start for a polish; zero when they fix nothing).
pub fn translation_guess(r0: &Rotation3<f64>, trans: &[Translational]) -> Vector3<f64> {
    let k = conditions(r0, RESOLUTION, trans);
    let rows: ArrayVec<Row, MAX_ROWS> = k.rows.iter().map(|(r, _)| *r).collect();
    least_squares(&rows, &Matrix3::identity(), 0.0).map_or(Vector3::zeros(), |f| f.t)
}

/// The rows and shells of `trans` for the rotations within angle `w` of
/// `r0`, widened.
fn conditions(r0: &Rotation3<f64>, w: f64, trans: &[Translational]) -> Conditions {
    let mut k = Conditions {
        bound: f64::INFINITY,
        ..Conditions::default()
    };
    for c in trans {
        match *c {
            Translational::PointPlane { pm, pf } => {
                let n = pf.normal.into_inner();
                k.row(
                    n,
                    n.dot(&(pf.point.coords - r0 * pm.coords)),
                    w * pm.coords.norm(),
                    0.0,
                );
            }
            Translational::PlanePoint { pm, pf } => {
                // (R n)·t = (R n)·pf − n·p: the normal turns with R.
                let n = r0 * pm.normal.into_inner();
                let b = n.dot(&pf.coords) - pm.normal.dot(&pm.point.coords);
                k.row(n, b, w * pf.coords.norm(), w);
            }
            Translational::PointPoint { pm, pf, r } => {
                let c = pf.coords - r0 * pm.coords;
                let delta = w * pm.coords.norm();
                if r < crate::tol::LINEAR_EPS {
                    for e in [Vector3::x(), Vector3::y(), Vector3::z()] {
                        k.row(e, e.dot(&c), delta, 0.0);
                    }
                    k.bound = k.bound.min(c.norm() + r + 3f64.sqrt() * delta);
                } else {
                    k.bound = k.bound.min(c.norm() + r + delta);
                    if !k.shells.is_full() {
                        k.shells.push((
                            Shell {
                                c,
                                axis: None,
                                r,
                                delta,
                            },
                            0.0,
                        ));
                    }
                }
            }
            Translational::PointLine { pm, lf, r } => {
                let a = lf.point.coords - r0 * pm.coords;
                let delta = w * pm.coords.norm();
                if r < crate::tol::LINEAR_EPS {
                    let (e1, e2) = plane_basis(&lf.dir);
                    k.row(e1, e1.dot(&a), delta, 0.0);
                    k.row(e2, e2.dot(&a), delta, 0.0);
                } else if !k.shells.is_full() {
                    let axis = Some(lf.dir.into_inner());
                    k.shells.push((
                        Shell {
                            c: a,
                            axis,
                            r,
                            delta,
                        },
                        0.0,
                    ));
                    let (e1, e2) = plane_basis(&lf.dir);
                    for e in [e1, e2] {
                        k.limit(e, e.dot(&a).abs() + delta + r, 0.0);
                    }
                }
            }
            Translational::LinePoint { lm, pf, r } => {
                // The line through pf − R p along R d.
                let a = pf.coords - r0 * lm.point.coords;
                let (e1, e2) = plane_basis(&lm.dir);
                let p = lm.point.coords.norm();
                if r < crate::tol::LINEAR_EPS {
                    for e in [e1, e2] {
                        let n = r0 * e;
                        k.row(
                            n,
                            n.dot(&pf.coords) - e.dot(&lm.point.coords),
                            w * pf.coords.norm(),
                            w,
                        );
                    }
                } else if !k.shells.is_full() {
                    // |(t − a)×d| moves by |Δa| + |t − a|·|Δd|, |t − a| ≤ T + |a|.
                    let axis = Some(r0 * lm.dir.into_inner());
                    let delta = w * (p + a.norm());
                    k.shells.push((
                        Shell {
                            c: a,
                            axis,
                            r,
                            delta,
                        },
                        w,
                    ));
                    // |(R e)·t| ≤ |(R e)·pf| + |e·p| + r.
                    for e in [e1, e2] {
                        let n = r0 * e;
                        let b = n.dot(&pf.coords).abs() + w * pf.coords.norm();
                        k.limit(n, b + e.dot(&lm.point.coords).abs() + r, w);
                    }
                }
            }
        }
    }
    k.spheres_to_rows();
    k.bound_rows();
    k
}

impl Conditions {
    /// The plane of each pair of spheres (the first with each other one):
    /// `2(c₁ − c₀)·t = |c₁|² − |c₀|² + r₀² − r₁²`.
    fn spheres_to_rows(&mut self) {
        let spheres: ArrayVec<Shell, 16> = self
            .shells
            .iter()
            .filter(|(s, _)| s.axis.is_none())
            .map(|(s, _)| *s)
            .collect();
        let Some((s0, rest)) = spheres.split_first() else {
            return;
        };
        for s1 in rest {
            let a = 2.0 * (s1.c - s0.c);
            let b = s1.c.norm_squared() - s0.c.norm_squared() + s0.r * s0.r - s1.r * s1.r;
            // |Δa| ≤ 2(δ₀ + δ₁); |Δ|c|²| ≤ δ(2|c| + δ).
            let db = s1.delta * (2.0 * s1.c.norm() + s1.delta)
                + s0.delta * (2.0 * s0.c.norm() + s0.delta);
            self.row(a, b, db, 2.0 * (s0.delta + s1.delta));
        }
    }

    /// A bound on `|t|` from the rows (when they fix every direction of
    /// the translation), then every row's and shell's widening at it.
    fn bound_rows(&mut self) {
        // |a(R)·t| ≤ |b| + δ for every row; a(R) = a₀ + e with
        // |e| ≤ turn, so |A₀t| ≤ |B| + |t|·√(Σ turn²).
        let (mut ata, mut bb, mut turn2) = (Matrix3::zeros(), 0.0, 0.0);
        let rows = self
            .rows
            .iter()
            .map(|(r, turn)| (r.a, r.b.abs() + r.delta, *turn));
        for (a, b, turn) in rows.chain(self.limits.iter().copied()) {
            ata += a * a.transpose();
            bb += b * b;
            turn2 += turn * turn;
        }
        let smallest = SymmetricEigen::new(ata).eigenvalues.min().max(0.0).sqrt();
        let margin = smallest - turn2.sqrt();
        if margin > 0.0 {
            self.bound = self.bound.min(bb.sqrt() / margin);
        }
        let t = self.bound;
        let scale = 1.0 + if t.is_finite() { t } else { 0.0 };
        for (r, turn) in self.rows.iter_mut() {
            r.delta += if *turn > 0.0 { *turn * t } else { 0.0 };
            r.delta += SLACK * (scale + r.b.abs());
        }
        for (s, turn) in self.shells.iter_mut() {
            s.delta += if *turn > 0.0 { *turn * t } else { 0.0 };
            s.delta += SLACK * (scale + s.c.norm() + s.r);
        }
    }

    /// Whether the widened rows and shells cannot meet: the weighted least
    /// squares of the rows exceeds what widened rows allow, or a shell
    /// misses the region the rows leave.
    fn excluded(&self) -> bool {
        let rows: ArrayVec<Row, MAX_ROWS> = self.rows.iter().map(|(r, _)| *r).collect();
        if rows.is_empty() {
            return false;
        }
        // A solution t within the box makes each |a·t − b|/δ ≤ 1, so
        // Σ (a·t − b)²/δ² ≤ m.
        let allowed = rows.len() as f64 * (1.0 + 1e-9);
        let Some(fit) = least_squares(&rows, &Matrix3::identity(), 0.0) else {
            return false;
        };
        // (With no rows fixing a direction there is no region to test.)
        let fit = if fit.fixed.len() == 3 {
            fit
        } else if self.bound.is_finite() {
            // Directions the rows barely fix: a row's component along them
            // times |t| ≤ T widens it; fit again within the fixed ones.
            let mut p = Matrix3::zeros();
            for v in &fit.fixed {
                p += v * v.transpose();
            }
            match least_squares(&rows, &p, self.bound) {
                Some(f) => f,
                None => return false,
            }
        } else {
            // No bound along them: the minimum is not known to rounding.
            return false;
        };
        if fit.value > allowed {
            return true;
        }
        // The rows leave t within ρ of t̂ along the directions they fix;
        // with one direction v unfixed, anywhere on t̂ + s v (|s| ≤ T).
        let rho = ((allowed - fit.value).max(0.0) / fit.lowest).sqrt();
        let free = match fit.fixed.len() {
            3 => None,
            2 => Some(fit.fixed[0].cross(&fit.fixed[1]).normalize()),
            _ => {
                // A slab: only a sphere can miss it (|t − c| is at least its
                // part along the fixed direction).
                return self.shells.iter().any(|(s, _)| {
                    let off = fit.t - s.c;
                    let seen = fit
                        .fixed
                        .iter()
                        .map(|v| v.dot(&off).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    s.axis.is_none() && seen - rho > s.r + s.delta
                });
            }
        };
        let Some(v) = free else {
            // A ball about t̂: each shell on its own.
            return self.shells.iter().any(|(s, _)| {
                let q = s.perp(fit.t - s.c).norm();
                q - rho > s.r + s.delta || q + rho < s.r - s.delta
            });
        };
        // A tube about the line: the values of s each shell allows
        // (the distance is 1-Lipschitz in t), intersected.
        let mut allowed_s: ArrayVec<(f64, f64), 8> = ArrayVec::new();
        allowed_s.push((-self.bound, self.bound));
        for (s, _) in &self.shells {
            let (q, qv) = (s.perp(fit.t - s.c), s.perp(v));
            let within = |radius: f64| within_on_line(&q, &qv, radius);
            let outer = within(s.r + s.delta + rho);
            let inner = within(s.r - s.delta - rho);
            let mut next: ArrayVec<(f64, f64), 8> = ArrayVec::new();
            for &(lo, hi) in &allowed_s {
                let Some((a, b)) = outer else { continue };
                let (lo, hi) = (lo.max(a), hi.min(b));
                if lo > hi {
                    continue;
                }
                match inner {
                    // Outside the open hole (c, d) only.
                    Some((c, d)) => {
                        for (x, y) in [(lo, hi.min(c)), (lo.max(d), hi)] {
                            if x <= y && !next.is_full() {
                                next.push((x, y));
                            }
                        }
                    }
                    None => {
                        if !next.is_full() {
                            next.push((lo, hi));
                        }
                    }
                }
            }
            if next.is_empty() {
                return true;
            }
            allowed_s = next;
        }
        false
    }
}

impl Shell {
    /// `x` without its component along the axis (a sphere: `x`).
    fn perp(&self, x: Vector3<f64>) -> Vector3<f64> {
        match self.axis {
            Some(d) => x - d * d.dot(&x),
            None => x,
        }
    }
}

/// The `s` where `|q + s·qv| ≤ radius`: an interval, or `None` when there
/// is none (`qv = 0`: every `s` or none).
fn within_on_line(q: &Vector3<f64>, qv: &Vector3<f64>, radius: f64) -> Option<(f64, f64)> {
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

/// The weighted least-squares fit of rows within the directions `p`
/// projects on.
struct Fit {
    /// Σ ((p a)·t̂ − b)²/δ'² at the minimiser t̂.
    value: f64,
    t: Vector3<f64>,
    /// The directions the weighted rows fix (eigenvalue above
    /// [`RANK_EPS`] of the largest).
    fixed: ArrayVec<Vector3<f64>, 3>,
    /// The smallest eigenvalue along them.
    lowest: f64,
}

/// Least squares of `rows` with each row's `a` projected by `p` and its
/// widening grown by `|a − p a|·bound` (the part of `a·t` left out, for
/// `|t| ≤ bound`).
fn least_squares(rows: &[Row], p: &Matrix3<f64>, bound: f64) -> Option<Fit> {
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
    let eig = SymmetricEigen::new(n);
    let top = eig.eigenvalues.max();
    if !(top > 0.0 && top.is_finite()) {
        return None;
    }
    let mut fit = Fit {
        value: 0.0,
        t: Vector3::zeros(),
        fixed: ArrayVec::new(),
        lowest: f64::INFINITY,
    };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Plane;
    use nalgebra::Point3;

    fn rot_z(th: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), th)
    }

    /// A mobile point at (1, 0, 0) turning about z, on the fixed plane
    /// x = 0.5 and on the plane y = 0 − translation pinned by a third
    /// plane z = 0 and the point itself on the origin's sphere of radius 0.
    #[test]
    fn the_roots_of_a_turning_point_are_kept_and_the_rest_excluded() {
        // Point (1,0,0) on x = cos θ·1 + t_x; t fixed to 0 by three planes
        // through another mobile point at the origin; the first point on
        // x = 0.5: cos θ = 0.5 → θ = ±π/3.
        let plane =
            |p: [f64; 3], n: [f64; 3]| Plane::new(Point3::from(p), Vector3::from(n)).unwrap();
        let origin = Point3::origin();
        let trans = [
            Translational::PointPlane {
                pm: origin,
                pf: plane([0.0; 3], [1.0, 0.0, 0.0]),
            },
            Translational::PointPlane {
                pm: origin,
                pf: plane([0.0; 3], [0.0, 1.0, 0.0]),
            },
            Translational::PointPlane {
                pm: origin,
                pf: plane([0.0; 3], [0.0, 0.0, 1.0]),
            },
            Translational::PointPlane {
                pm: Point3::new(1.0, 0.0, 0.0),
                pf: plane([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]),
            },
        ];
        let found = search(rot_z, &trans).unwrap();
        assert_eq!(found.ranges.len(), 2, "{found:?}");
        let third = std::f64::consts::FRAC_PI_3;
        for ((lo, hi), root) in found.ranges.iter().zip([-third, third]) {
            assert!(*lo <= root && root <= *hi, "{lo} {hi} {root}");
            assert!(hi - lo < 1e-4, "{lo} {hi}");
        }
        // The fourth plane moved to x = 2: no root.
        let mut far = trans;
        far[3] = Translational::PointPlane {
            pm: Point3::new(1.0, 0.0, 0.0),
            pf: plane([2.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        };
        assert_eq!(search(rot_z, &far).unwrap().ranges, vec![]);
    }

    #[test]
    fn two_spheres_too_far_apart_are_excluded_everywhere() {
        let trans = [
            Translational::PointPoint {
                pm: Point3::new(0.3, 0.0, 0.0),
                pf: Point3::origin(),
                r: 1.0,
            },
            Translational::PointPoint {
                pm: Point3::new(-0.3, 0.0, 0.0),
                pf: Point3::new(4.0, 0.0, 0.0),
                r: 1.0,
            },
        ];
        assert_eq!(search(rot_z, &trans).unwrap().ranges, vec![]);
    }
}
