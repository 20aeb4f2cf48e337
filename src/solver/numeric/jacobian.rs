//! The scalar equations of the first-order test ([`super::unique`]): a
//! branch's translational constraints (and a family's extra rotational
//! condition) at a point of a rotational family's parameters and a
//! translation, their gradients, and bounds on how far those gradients
//! move over a box, from exact geometry (a rotation by at most `w` moves
//! a vector `v` by at most `w·|v|`; each parameter's angular velocity
//! turns by at most `w`).

use arrayvec::ArrayVec;
use nalgebra::{Rotation3, SMatrix, SVector, Vector3};

use super::certified::Family;
use crate::fundamental::Translational;
use crate::geometry::plane_basis;

/// Scalar equations a system holds at most (beyond, no test).
pub(super) const MAX_EQUATIONS: usize = 40;

/// How the gradient of one equation can change over a box where the
/// rotation turns by at most `w` and the translation moves by at most `ρ`
/// (metres): each parameter's entry by `pw·w + pr·ρ + pwr·w·ρ`, the
/// translation's part (its norm) by `tw·w + tr·ρ`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Change {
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
pub(super) struct Equation {
    pub(super) f: f64,
    pub(super) dp: [f64; 2],
    pub(super) dt: Vector3<f64>,
    pub(super) change: Change,
    pub(super) metric: bool,
}

/// The equations of `trans` and of the family's extra conditions at the
/// family's rotation `r` and translation `t`, or `None` when one has no
/// bound here (a line at a positive distance from a point) or there are
/// more than a system holds.
///
/// Written into `eqs` (cleared first), so the caller's buffer is filled in
/// place: the certified search builds them once a cell, and a returned
/// array of them would be copied each time.
pub(super) fn equations_into(
    fam: &Family,
    trans: &[Translational],
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
    eqs: &mut ArrayVec<Equation, MAX_EQUATIONS>,
) -> Option<()> {
    eqs.clear();
    // Every constraint gives at most three equations; one more for a dummy.
    if 3 * trans.len() + fam.also.len() >= MAX_EQUATIONS {
        return None;
    }
    let omega = (fam.omega)(r);
    let turn = |v: &Vector3<f64>| [omega[0].cross(v), omega[1].cross(v)];
    // n·(R v) + n·t − b, n fixed: its parameter entries change by 2w|v|.
    let fixed = |n: Vector3<f64>, v: &Vector3<f64>, b: f64| {
        let rv = r * v;
        let d = turn(&rv);
        Equation {
            f: n.dot(&(rv + t)) - b,
            dp: [n.dot(&d[0]), n.dot(&d[1])],
            dt: n,
            change: Change {
                pw: 2.0 * v.norm(),
                ..Change::default()
            },
            metric: true,
        }
    };
    let turning = |n: Vector3<f64>, q: &Vector3<f64>, b: f64| turning_normal(r, &turn, &n, q, b, t);
    let zero = |d: f64| d < crate::tol::LINEAR_EPS;
    for c in trans {
        match *c {
            Translational::PointPlane { pm, pf } => {
                let n = pf.normal.into_inner();
                eqs.push(fixed(n, &pm.coords, n.dot(&pf.point.coords)));
            }
            Translational::PointPoint { pm, pf, r: d } if zero(d) => {
                for e in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    eqs.push(fixed(e, &pm.coords, e.dot(&pf.coords)));
                }
            }
            Translational::PointLine { pm, lf, r: d } if zero(d) => {
                let (e1, e2) = plane_basis(&lf.dir);
                for e in [e1, e2] {
                    eqs.push(fixed(e, &pm.coords, e.dot(&lf.point.coords)));
                }
            }
            Translational::PlanePoint { pm, pf } => {
                let n = pm.normal.into_inner();
                eqs.push(turning(n, &pf.coords, n.dot(&pm.point.coords)));
            }
            Translational::LinePoint { lm, pf, r: d } if zero(d) => {
                let (e1, e2) = plane_basis(&lm.dir);
                for e in [e1, e2] {
                    eqs.push(turning(e, &pf.coords, e.dot(&lm.point.coords)));
                }
            }
            Translational::LinePoint { .. } => return None,
            Translational::PointPoint { pm, pf, r: d } => {
                let u = r * pm.coords + t - pf.coords;
                eqs.push(shell(&turn(&(r * pm.coords)), &u, pm.coords.norm(), d));
            }
            Translational::PointLine { pm, lf, r: d } => {
                let along = lf.dir.into_inner();
                let perp = |x: Vector3<f64>| x - along * along.dot(&x);
                let u = perp(r * pm.coords + t - lf.point.coords);
                eqs.push(shell(&turn(&(r * pm.coords)), &u, pm.coords.norm(), d));
            }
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
    Some(())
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
pub(super) const N: usize = 5;

pub(super) type Vector5 = SVector<f64, N>;
pub(super) type Matrix5 = SMatrix<f64, N, N>;

/// The index of parameter `i` among the unknowns.
pub(super) const P: usize = 3;

/// The row of the scaled system and its value.
pub(super) fn row(e: &Equation, length: f64) -> (Vector5, f64) {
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
pub(super) fn dummy() -> Equation {
    Equation {
        f: 0.0,
        dp: [0.0, 1.0],
        dt: Vector3::zeros(),
        change: Change::default(),
        metric: false,
    }
}

/// How far each entry of equation `e`'s scaled row can move over the box
/// of half-widths `rad` where the rotation turns by at most `w`.
pub(super) fn change_row(e: &Equation, length: f64, dims: usize, w: f64, rad: &Vector5) -> Vector5 {
    // The translation's radius in metres (the box's diagonal).
    let rho = length * rad.fixed_rows::<3>(0).norm();
    let c = &e.change;
    let unit = if e.metric { length } else { 1.0 };
    let dp = (c.pw * w + c.pr * rho + c.pwr * w * rho) / unit;
    let dt = c.tw * w + c.tr * rho;
    Vector5::from_fn(|j, _| match j {
        0..P => dt,
        _ if j - P < dims => dp,
        _ => 0.0,
    })
}
