//! The first-order test of the certified search (DESIGN.md 3.10): a proof
//! that a root it found is the only one in a region around it, so that the
//! cells inside go at once instead of being halved down to
//! [`super::certified::NEIGHBOURHOOD`] (the zero-order exclusion cannot
//! exclude a cell that holds a root, nor easily its neighbours).
//!
//! The unknowns are the family's parameters `p` and the translation in
//! units of the task's extent, `s = t/L`; the equations are a square
//! choice among the translational constraints' scalar equations (and the
//! family's extra rotational condition). For `g(x) = x − Y·F(x)`, `Y` the
//! inverse of the Jacobian at the root, and the box `X` of half-width `r`
//! (max norm) about it, `‖I − Y·J(x)‖ ≤ ‖I − Y·J(x₀)‖ + ‖Y‖·sup‖J(x) −
//! J(x₀)‖ = κ`: with κ < 1, `g` contracts `X`, so two roots in `X` are one
//! (the Krawczyk test in its norm form), and `‖Y·F(x₀)‖ ≤ (1 − κ)·r`
//! proves that one exists. The change of the Jacobian over `X` is bounded
//! from exact geometry: a rotation by at most `w` moves a vector `v` by at
//! most `w·|v|`, and each parameter's angular velocity turns by at most
//! `w` (a constant axis, or `R·u` for a cone's second angle).

use arrayvec::ArrayVec;
use nalgebra::{Rotation3, SMatrix, SVector, Vector3};

use super::certified::{translation_guess, Cell, Family, Polish};
use crate::fundamental::Translational;
use crate::geometry::plane_basis;

/// The contraction the proof asks for: κ at most this, leaving the rest
/// to the rounding of its evaluation.
const CONTRACTION: f64 = 0.9;

/// A row this small against the largest, once the rows chosen before are
/// taken out, leaves an unknown unfixed.
const CHOICE_EPS: f64 = 1e-6;

/// Weights of the translations against the parameters tried: 4⁻ᵏ of the
/// task's extent a radian, k below this.
const WEIGHTS: usize = 8;

/// Relative margin on the exclusion's comparison (the rounding of its
/// evaluation), and an absolute one (radians, units of the extent).
const MARGIN: f64 = 1e-9;
const TINY: f64 = 1e-13;

/// The smallest half-width (in parameters, radians) tried.
const FIRST_RADIUS: f64 = 1e-7;

/// The largest half-width tried.
const LAST_RADIUS: f64 = 0.5;

/// Scalar equations a system holds at most (beyond, no test).
const MAX_EQUATIONS: usize = 40;

/// Newton steps from the polished root before the proof.
const REFINE: usize = 4;

/// A region holding exactly one root: parameters within `r` of `p` (each,
/// modulo a turn) and translations within `reach` of `t` (each
/// coordinate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unique {
    /// The root's parameters.
    pub p: [f64; 2],
    /// Its translation.
    pub t: Vector3<f64>,
    /// The region's half-width over the parameters (radians).
    pub r: f64,
    /// Its half-width over each coordinate of the translation (metres).
    pub reach: f64,
}

impl Unique {
    /// Whether a cell (centre `c`, half-widths `h`) whose translations are
    /// all within `rho` of `t` lies inside.
    pub fn holds(&self, c: &[f64; 2], h: &[f64; 2], t: &Vector3<f64>, rho: f64) -> bool {
        let inside =
            (0..2).all(|i| h[i] == 0.0 || wrapped(c[i] - self.p[i]).abs() + h[i] <= self.r);
        inside && (0..3).all(|k| (t[k] - self.t[k]).abs() + rho <= self.reach)
    }
}

/// `a` reduced to (−π, π].
pub fn wrapped(a: f64) -> f64 {
    use std::f64::consts::PI;
    PI - (PI - a).rem_euclid(2.0 * PI)
}

/// How the gradient of one equation can change over a box where the
/// rotation turns by at most `w` and the translation moves by at most `ρ`
/// (metres): each parameter's entry by `pw·w + pr·ρ + pwr·w·ρ`, the
/// translation's part (its norm) by `tw·w + tr·ρ`.
#[derive(Debug, Clone, Copy, Default)]
struct Change {
    pw: f64,
    pr: f64,
    pwr: f64,
    tw: f64,
    tr: f64,
}

/// One scalar equation at a point: its value, its gradient over the
/// parameters and the translation, how that can change, and whether it is
/// a length (else a cosine).
#[derive(Debug, Clone, Copy)]
struct Equation {
    f: f64,
    dp: [f64; 2],
    dt: Vector3<f64>,
    change: Change,
    metric: bool,
}

/// The equations of `trans` and of the family's extra conditions at
/// parameters `p` and translation `t`, or `None` when one has no bound
/// here (a line at a positive distance from a point).
fn equations(
    fam: &Family,
    trans: &[Translational],
    p: &[f64; 2],
    t: &Vector3<f64>,
) -> Option<ArrayVec<Equation, MAX_EQUATIONS>> {
    // Every constraint gives at most three equations; one more for a dummy.
    if 3 * trans.len() + fam.also.len() >= MAX_EQUATIONS {
        return None;
    }
    let r = (fam.rot)(p);
    let omega = (fam.omega)(p);
    let turn = |v: &Vector3<f64>| [omega[0].cross(v), omega[1].cross(v)];
    let mut eqs: ArrayVec<Equation, MAX_EQUATIONS> = ArrayVec::new();
    // n·(R v) + n·t − b, n fixed: its parameter entries change by 2w|v|.
    let mut fixed_normal = |n: Vector3<f64>, v: &Vector3<f64>, b: f64| {
        let rv = r * v;
        let d = turn(&rv);
        eqs.push(Equation {
            f: n.dot(&(rv + t)) - b,
            dp: [n.dot(&d[0]), n.dot(&d[1])],
            dt: n,
            change: Change {
                pw: 2.0 * v.norm(),
                ..Change::default()
            },
            metric: true,
        });
    };
    for c in trans {
        match *c {
            Translational::PointPlane { pm, pf } => {
                let n = pf.normal.into_inner();
                fixed_normal(n, &pm.coords, n.dot(&pf.point.coords));
            }
            Translational::PointPoint { pm, pf, r: d } if d < crate::tol::LINEAR_EPS => {
                for e in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    fixed_normal(e, &pm.coords, e.dot(&pf.coords));
                }
            }
            Translational::PointLine { pm, lf, r: d } if d < crate::tol::LINEAR_EPS => {
                let (e1, e2) = plane_basis(&lf.dir);
                for e in [e1, e2] {
                    fixed_normal(e, &pm.coords, e.dot(&lf.point.coords));
                }
            }
            _ => {}
        }
    }
    for c in trans {
        match *c {
            Translational::PlanePoint { pm, pf } => {
                let n = pm.normal.into_inner();
                eqs.push(turning_normal(
                    &r,
                    &turn,
                    &n,
                    &pf.coords,
                    n.dot(&pm.point.coords),
                    t,
                ));
            }
            Translational::LinePoint { lm, pf, r: d } if d < crate::tol::LINEAR_EPS => {
                let (e1, e2) = plane_basis(&lm.dir);
                for e in [e1, e2] {
                    eqs.push(turning_normal(
                        &r,
                        &turn,
                        &e,
                        &pf.coords,
                        e.dot(&lm.point.coords),
                        t,
                    ));
                }
            }
            Translational::LinePoint { .. } => return None,
            Translational::PointPoint { pm, pf, r: d } if d >= crate::tol::LINEAR_EPS => {
                let u = r * pm.coords + t - pf.coords;
                eqs.push(shell(&turn(&(r * pm.coords)), &u, pm.coords.norm(), d));
            }
            Translational::PointLine { pm, lf, r: d } if d >= crate::tol::LINEAR_EPS => {
                let along = lf.dir.into_inner();
                let perp = |x: Vector3<f64>| x - along * along.dot(&x);
                let u = perp(r * pm.coords + t - lf.point.coords);
                eqs.push(shell(&turn(&(r * pm.coords)), &u, pm.coords.norm(), d));
            }
            _ => {}
        }
    }
    for a in fam.also {
        let d = turn(&(r * a.um.into_inner()));
        let uf = a.uf.into_inner();
        eqs.push(Equation {
            f: (r * a.um.into_inner()).dot(&uf) - a.alpha.cos(),
            dp: [d[0].dot(&uf), d[1].dot(&uf)],
            dt: Vector3::zeros(),
            change: Change {
                pw: 2.0,
                ..Change::default()
            },
            metric: false,
        });
    }
    Some(eqs)
}

/// `(R n)·(t − q) + b`, `n` turning with the rotation: its parameter
/// entries `(ω × R n)·(t − q)` change by `2w(|t − q| + ρ) + ρ`, its
/// translation part `R n` by `w`.
fn turning_normal(
    r: &Rotation3<f64>,
    turn: &dyn Fn(&Vector3<f64>) -> [Vector3<f64>; 2],
    n: &Vector3<f64>,
    q: &Vector3<f64>,
    b: f64,
    t: &Vector3<f64>,
) -> Equation {
    let rn = r * n;
    let d = turn(&rn);
    let off = t - q;
    Equation {
        f: rn.dot(&off) + b,
        dp: [d[0].dot(&off), d[1].dot(&off)],
        dt: rn,
        change: Change {
            pw: 2.0 * off.norm(),
            pr: 1.0,
            pwr: 2.0,
            tw: 1.0,
            tr: 0.0,
        },
        metric: true,
    }
}

/// `(|u|² − d²)/(2d)` for `u` the point's offset from the sphere's centre
/// or the cylinder's axis (`du`: its derivatives over the parameters,
/// `v`: the point's distance from the mobile origin). `u` moves by at most
/// `w·v + ρ`, so the parameter entries `u·du/d` change by `((w·v + ρ)·v +
/// 2w·|u|·v)/d` and the translation part `u/d` by `(w·v + ρ)/d`.
fn shell(du: &[Vector3<f64>; 2], u: &Vector3<f64>, v: f64, d: f64) -> Equation {
    Equation {
        f: (u.norm_squared() - d * d) / (2.0 * d),
        dp: [u.dot(&du[0]) / d, u.dot(&du[1]) / d],
        dt: u / d,
        change: Change {
            pw: (v * v + 2.0 * u.norm() * v) / d,
            pr: v / d,
            pwr: 0.0,
            tw: v / d,
            tr: 1.0 / d,
        },
        metric: true,
    }
}

/// Unknowns of every system: the translation in units of the extent,
/// then the parameters (a single one leaves the last unknown a dummy,
/// `x₄ = 0`, on its own row).
const N: usize = 5;

type Vector5 = SVector<f64, N>;
type Matrix5 = SMatrix<f64, N, N>;

/// The index of parameter `i` among the unknowns.
const P: usize = 3;

/// The row of the scaled system and its value.
fn row(e: &Equation, length: f64) -> (Vector5, f64) {
    let unit = if e.metric { length } else { 1.0 };
    let mut v = Vector5::zeros();
    for k in 0..3 {
        v[k] = e.dt[k];
    }
    for i in 0..2 {
        v[P + i] = e.dp[i] / unit;
    }
    (v, e.f / unit)
}

/// The dummy unknown's row over one parameter.
fn dummy() -> Equation {
    Equation {
        f: 0.0,
        dp: [0.0, 1.0],
        dt: Vector3::zeros(),
        change: Change::default(),
        metric: false,
    }
}

/// A square choice among `eqs` (each the scaled row furthest from the
/// span of those chosen before), or `None` when they do not fix every
/// unknown.
fn choose(eqs: &[Equation], length: f64) -> Option<ArrayVec<usize, N>> {
    let rows: ArrayVec<Vector5, MAX_EQUATIONS> = eqs.iter().map(|e| row(e, length).0).collect();
    let top = rows.iter().map(|r| r.norm()).fold(0.0, f64::max);
    let mut basis: ArrayVec<Vector5, N> = ArrayVec::new();
    let mut chosen: ArrayVec<usize, N> = ArrayVec::new();
    for _ in 0..N {
        let rest = |r: &Vector5| {
            let mut x = *r;
            for b in &basis {
                x -= b * b.dot(&x);
            }
            x
        };
        let (k, x) = rows
            .iter()
            .enumerate()
            .filter(|(k, _)| !chosen.contains(k))
            .map(|(k, r)| (k, rest(r)))
            .max_by(|a, b| a.1.norm_squared().total_cmp(&b.1.norm_squared()))?;
        if x.norm() <= CHOICE_EPS * top {
            return None;
        }
        basis.push(x.normalize());
        chosen.push(k);
    }
    Some(chosen)
}

/// A square system at a point of the scaled unknowns: its Jacobian's
/// inverse `y`, `I − y·J`, the Newton step `y·F`, and the equations (for
/// the bounds on their change).
struct System {
    y: Matrix5,
    residual: Matrix5,
    step: Vector5,
    eqs: [Equation; N],
    length: f64,
    dims: usize,
}

impl System {
    /// The system at parameters `p`, translation `t`, of the equations
    /// `pick` (chosen here when `None`).
    fn at(
        fam: &Family,
        trans: &[Translational],
        p: &[f64; 2],
        t: &Vector3<f64>,
        pick: &mut Option<ArrayVec<usize, N>>,
    ) -> Option<System> {
        let length = fam.length;
        let mut all = equations(fam, trans, p, t)?;
        if fam.dims == 1 {
            all.try_push(dummy()).ok()?;
        }
        if pick.is_none() {
            *pick = Some(choose(&all, length)?);
        }
        let chosen = pick.as_ref()?;
        let eqs: [Equation; N] = std::array::from_fn(|i| all[chosen[i]]);
        let mut j = Matrix5::zeros();
        let mut f = Vector5::zeros();
        for (i, e) in eqs.iter().enumerate() {
            let (v, fk) = row(e, length);
            j.set_row(i, &v.transpose());
            f[i] = fk;
        }
        let y = j.try_inverse()?;
        Some(System {
            residual: Matrix5::identity() - y * j,
            step: y * f,
            y,
            eqs,
            length,
            dims: fam.dims,
        })
    }

    /// Over the box of half-widths `rad` (scaled unknowns) about this
    /// point, `(|I − y·J₀| + |y|·B)·rad`, `B` bounding the change of the
    /// Jacobian where the rotation turns by at most `w`: every root `x` of
    /// the box has `|x − x₀ + y·F|` at most this, componentwise (the
    /// Krawczyk operator).
    fn spread(&self, rad: &Vector5, w: f64) -> Vector5 {
        // The translation's radius in metres (the box's diagonal).
        let rho = self.length * rad.fixed_rows::<3>(0).norm();
        let mut b = Matrix5::zeros();
        for (i, e) in self.eqs.iter().enumerate() {
            let c = &e.change;
            let unit = if e.metric { self.length } else { 1.0 };
            let dp = (c.pw * w + c.pr * rho + c.pwr * w * rho) / unit;
            let dt = c.tw * w + c.tr * rho;
            for j in 0..P + self.dims {
                b[(i, j)] = if j < P { dt } else { dp };
            }
        }
        (self.residual.abs() + self.y.abs() * b) * rad
    }
}

/// The half-widths of a box: `t` over the translation (scaled), `h` over
/// the parameters (the dummy's 1).
fn half_widths(fam: &Family, t: f64, h: &[f64; 2]) -> Vector5 {
    Vector5::from_fn(|i, _| match i {
        0..P => t,
        _ if i - P < fam.dims => h[i - P],
        _ => 1.0,
    })
}

/// What the first-order test says of a box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// No root in it.
    Empty,
    /// At most one root in it.
    Alone,
    /// Nothing proven.
    Open,
}

/// The first-order test of the cell with centre `c` and half-widths `h`
/// whose translations are all within `rho` (metres) of `t`: by the
/// Krawczyk operator at `(c, t)`, the box holds no root when a Newton step
/// leaves it further than the operator can bring it back, and at most one
/// when the operator contracts it.
pub fn test(
    fam: &Family,
    trans: &[Translational],
    c: &[f64; 2],
    h: &[f64; 2],
    t: &Vector3<f64>,
    rho: f64,
) -> Verdict {
    let Some(sys) = System::at(fam, trans, c, t, &mut None) else {
        return Verdict::Open;
    };
    let rad = half_widths(fam, rho / fam.length, h);
    let spread = sys.spread(&rad, (fam.radius)(h));
    if (0..N).any(|i| sys.step[i].abs() > (rad[i] + spread[i]) * (1.0 + MARGIN) + TINY) {
        return Verdict::Empty;
    }
    if (0..N).all(|i| spread[i] < CONTRACTION * rad[i]) {
        return Verdict::Alone;
    }
    Verdict::Open
}

/// [`prove`] about the root `x` (its translation near `t`).
pub fn around(
    fam: &Family,
    trans: &[Translational],
    x: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> Vec<Unique> {
    (fam.params)(x).map_or_else(Vec::new, |p| prove(fam, trans, p, *t))
}

/// The largest regions about the root near parameters `p` (and
/// translation `t`) that hold no other root of `trans` on `fam`, one for
/// each weight of the translations against the parameters where one is
/// proven: none when there is no square system, the Jacobian is
/// singular, or nothing contracts.
pub fn prove(fam: &Family, trans: &[Translational], p: [f64; 2], t: Vector3<f64>) -> Vec<Unique> {
    let length = fam.length;
    let (mut p, mut t) = (p, t);
    let mut pick = None;
    let Some(mut sys) = System::at(fam, trans, &p, &t, &mut pick) else {
        return Vec::new();
    };
    for _ in 0..REFINE {
        for (i, q) in p.iter_mut().take(fam.dims).enumerate() {
            *q -= sys.step[P + i];
        }
        t -= sys.step.fixed_rows::<3>(0) * length;
        match System::at(fam, trans, &p, &t, &mut pick) {
            Some(next) => sys = next,
            None => return Vec::new(),
        }
    }
    let mut proven = Vec::new();
    for k in 0..WEIGHTS {
        // The translations' half-width: μ·L a radian of the parameters'.
        let mu = 4f64.powi(-(k as i32));
        let mut best = None;
        let mut r = FIRST_RADIUS;
        while r <= LAST_RADIUS {
            let rad = half_widths(fam, mu * r, &[r, r]);
            let w = (fam.radius)(&[r, if fam.dims == 2 { r } else { 0.0 }]);
            let spread = sys.spread(&rad, w);
            // A contraction that maps the box into itself: one root in it.
            let into = (0..N).all(|i| sys.step[i].abs() + spread[i] <= rad[i]);
            if !(into && (0..N).all(|i| spread[i] < CONTRACTION * rad[i])) {
                break;
            }
            best = Some(Unique {
                p,
                t,
                r,
                reach: mu * length * r,
            });
            r *= 2.0;
        }
        proven.extend(best);
    }
    proven
}

/// A cell, its centre's rotation, and the ball (centre, radius) that holds
/// every translation its conditions admit.
pub type Bounded<'a> = (&'a Cell, &'a Rotation3<f64>, &'a Vector3<f64>, f64);

/// A new root `x`, and the regions proven to hold it alone.
pub fn keep(
    fam: &Family,
    trans: &[Translational],
    x: Rotation3<f64>,
    roots: &mut Vec<Rotation3<f64>>,
    proven: &mut Vec<Unique>,
) {
    proven.extend(around(fam, trans, &x, &translation_guess(&x, trans)));
    roots.push(x);
}

/// Whether the first-order test settles a cell (`Some`, with a root
/// found in it): it lies in a region proven to hold one root alone, or
/// holds no root ([`unique::test`]), or at most one, known or found from
/// its centre by `polish`.
pub fn settled(
    fam: &Family,
    trans: &[Translational],
    (c, r, t, rho): Bounded,
    roots: &[Rotation3<f64>],
    proven: &[Unique],
    polish: &mut Polish,
) -> Option<Option<Rotation3<f64>>> {
    if proven.iter().any(|u| u.holds(&c.centre, &c.half, t, rho)) {
        return Some(None);
    }
    match test(fam, trans, &c.centre, &c.half, t, rho) {
        Verdict::Empty => Some(None),
        Verdict::Alone => {
            let inside = |x: &Rotation3<f64>| {
                (fam.params)(x).is_some_and(|p| {
                    (0..fam.dims).all(|i| wrapped(p[i] - c.centre[i]).abs() <= c.half[i])
                })
            };
            if roots.iter().any(inside) {
                return Some(None);
            }
            polish(r, false).filter(inside).map(Some)
        }
        Verdict::Open => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Plane;
    use nalgebra::Point3;

    /// A point at (1, 0, 0) turning about z onto the plane x = cos δ, the
    /// translation pinned to zero: roots at θ = ±δ.
    fn turning(delta: f64) -> Vec<Translational> {
        let plane =
            |p: [f64; 3], n: [f64; 3]| Plane::new(Point3::from(p), Vector3::from(n)).unwrap();
        let mut trans: Vec<Translational> = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            .into_iter()
            .map(|n| Translational::PointPlane {
                pm: Point3::origin(),
                pf: plane([0.0; 3], n),
            })
            .collect();
        trans.push(Translational::PointPlane {
            pm: Point3::new(1.0, 0.0, 0.0),
            pf: plane([delta.cos(), 0.0, 0.0], [1.0, 0.0, 0.0]),
        });
        trans
    }

    fn about_z() -> Family<'static> {
        Family {
            dims: 1,
            rot: &|p| Rotation3::from_axis_angle(&Vector3::z_axis(), p[0]),
            omega: &|_| [Vector3::z(), Vector3::zeros()],
            radius: &|h| h[0],
            also: &[],
            params: &|r| Some([r.scaled_axis().z, 0.0]),
            length: 1.0,
        }
    }

    #[test]
    fn a_region_proven_about_one_root_never_holds_the_other() {
        for delta in [0.5, 1e-2, 1e-4] {
            let found = prove(
                &about_z(),
                &turning(delta),
                [delta * 1.01, 0.0],
                Vector3::zeros(),
            );
            assert!(!found.is_empty(), "δ = {delta}: no region proven");
            for u in found {
                assert!((u.p[0] - delta).abs() < 1e-12, "{u:?}");
                // The other root, −δ, is outside; the region is not empty.
                assert!(
                    u.r < 2.0 * delta && u.r >= FIRST_RADIUS,
                    "δ = {delta}: {u:?}"
                );
                assert!(u.holds(&[delta, 0.0], &[u.r / 2.0, 0.0], &Vector3::zeros(), 0.0));
                assert!(!u.holds(&[-delta, 0.0], &[1e-9, 0.0], &Vector3::zeros(), 0.0));
            }
        }
    }

    #[test]
    fn a_double_root_proves_nothing() {
        // The plane tangent to the point's circle: θ = 0 is a double root.
        assert_eq!(
            prove(&about_z(), &turning(0.0), [0.0, 0.0], Vector3::zeros()),
            Vec::new()
        );
    }

    #[test]
    fn regions_wrap_around_the_turn() {
        use std::f64::consts::PI;
        let u = Unique {
            p: [PI - 0.01, 0.0],
            t: Vector3::zeros(),
            r: 0.1,
            reach: 0.1,
        };
        assert!(u.holds(&[-PI + 0.02, 0.0], &[0.05, 0.0], &Vector3::zeros(), 0.0));
        assert!(!u.holds(&[-PI + 0.2, 0.0], &[0.05, 0.0], &Vector3::zeros(), 0.0));
        assert!(!u.holds(
            &[PI - 0.01, 0.0],
            &[0.05, 0.0],
            &Vector3::new(0.0, 0.0, 0.2),
            0.0
        ));
    }
}
