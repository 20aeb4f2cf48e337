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
/// (metres): each parameter's entry by `pw·w + pr·ρ + pwr·w·ρ + prr·ρ² +
/// pwrr·w·ρ²`, the translation's part (its norm) by `tw·w + tr·ρ +
/// twr·w·ρ + tww·w² + twwr·w²·ρ`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Change {
    pw: f64,
    pr: f64,
    pwr: f64,
    prr: f64,
    pwrr: f64,
    tw: f64,
    tr: f64,
    twr: f64,
    tww: f64,
    twwr: f64,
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
/// family's rotation `r` and translation `t`, or `None` when there are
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
            Translational::LinePoint { lm, pf, r: d } => {
                eqs.push(line_at_distance(r, &turn, &lm, &pf, d, t));
            }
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
            ..Change::default()
        },
        metric: true,
    }
}

/// `(|g|² − d²)/(2d)` for a fixed point `pf` at distance `d` from a mobile
/// line `(p, dir)`: `g = Eᵀ(t − pf) + Eᵀ(R p)` with `E = R·[e₁ e₂]` across
/// the line, so `|g|` is the point's distance from it.
///
/// Over the box `E` turns by at most `w` (a 2-norm), `x = t − pf` moves by
/// `ρ` (|x| ≤ o + ρ, o = |x₀|), so `g` moves by `δg ≤ w(o + ρ) + ρ`. The
/// translation part `E g/d` then changes by `(w(G + δg) + δg)/d` (G =
/// |g₀|), and each parameter's entry `gᵀhᵢ/d`, with `hᵢ = −Eᵀ(ωᵢ × x)`
/// (|hᵢ| ≤ o + ρ; it moves by `2w(o + ρ) + ρ`, ωᵢ turning by `w` too), by
/// `(δg·(o + ρ) + G·(2w(o + ρ) + ρ))/d`: expanded into [`Change`]'s terms.
fn line_at_distance(
    r: &Rotation3<f64>,
    turn: &dyn Fn(&Vector3<f64>) -> [Vector3<f64>; 2],
    lm: &crate::geometry::Line,
    pf: &nalgebra::Point3<f64>,
    d: f64,
    t: &Vector3<f64>,
) -> Equation {
    let (e1, e2) = plane_basis(&lm.dir);
    let x = t - pf.coords;
    let across = [r * e1, r * e2];
    // (R eₖ)·(t − pf + R p) = (R eₖ)·(t − pf) + eₖ·p.
    let from_line = x + r * lm.point.coords;
    let g = across.map(|e| e.dot(&from_line));
    let (o, big_g) = (x.norm(), g[0].hypot(g[1]));
    let h = |i: usize| across.map(|e| turn(&e)[i].dot(&x));
    let (h0, h1) = (h(0), h(1));
    Equation {
        f: (g[0] * g[0] + g[1] * g[1] - d * d) / (2.0 * d),
        dp: [
            (g[0] * h0[0] + g[1] * h0[1]) / d,
            (g[0] * h1[0] + g[1] * h1[1]) / d,
        ],
        dt: (across[0] * g[0] + across[1] * g[1]) / d,
        change: Change {
            pw: (o * o + 2.0 * big_g * o) / d,
            pr: (o + big_g) / d,
            pwr: 2.0 * (o + big_g) / d,
            prr: 1.0 / d,
            pwrr: 1.0 / d,
            tw: (big_g + o) / d,
            tr: 1.0 / d,
            twr: 2.0 / d,
            tww: o / d,
            twwr: 1.0 / d,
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
            tw: v / d,
            tr: 1.0 / d,
            ..Change::default()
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
    let dp = (c.pw * w + c.pr * rho + c.pwr * w * rho + (c.prr + c.pwrr * w) * rho * rho) / unit;
    let dt = c.tw * w + c.tr * rho + c.twr * w * rho + (c.tww + c.twwr * rho) * w * w;
    Vector5::from_fn(|j, _| match j {
        0..P => dt,
        _ if j - P < dims => dp,
        _ => 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Line;
    use crate::solver::numeric::draws::{rng, unit, Rng8};
    use nalgebra::Point3;
    use rand::Rng;

    /// A fixed point at a distance from a mobile line turning over a cone
    /// (`R = Rot(v, φ)·Rot(u, ψ)`): at points of random boxes (turns only,
    /// moves only, both; corners and inside), its gradient stays within
    /// [`change_row`]'s bound of the centre's, and somewhere comes near it
    /// (a bound far looser than the geometry would prove little).
    #[test]
    fn a_line_s_distance_from_a_point_changes_within_its_bound() {
        let mut g = rng(3);
        let mut worst: f64 = 0.0;
        for case in 0..300 {
            let (u, v) = (unit(&mut g), unit(&mut g));
            let rot = |p: &[f64; 2]| {
                Rotation3::from_axis_angle(&v, p[0]) * Rotation3::from_axis_angle(&u, p[1])
            };
            let point = |g: &mut Rng8, s: f64| Point3::from(unit(g).into_inner() * s);
            let lm = Line::new(point(&mut g, 0.7), unit(&mut g).into_inner()).unwrap();
            let pf = point(&mut g, 1.3);
            let d = g.gen_range(0.1..1.5);
            let p0 = [g.gen_range(-3.0..3.0), g.gen_range(-3.0..3.0)];
            let t0 = unit(&mut g).into_inner();
            let mut h = [g.gen_range(0.0..0.3), g.gen_range(0.0..0.3)];
            let mut rho = g.gen_range(0.0..0.5);
            match case % 3 {
                0 => rho = 0.0,
                1 => h = [0.0, 0.0],
                _ => {}
            }
            let at = |p: &[f64; 2], t: &Vector3<f64>| {
                let r = rot(p);
                let om = [v.into_inner(), r * u.into_inner()];
                let turn = |x: &Vector3<f64>| [om[0].cross(x), om[1].cross(x)];
                line_at_distance(&r, &turn, &lm, &pf, d, t)
            };
            let e0 = at(&p0, &t0);
            let side = rho / 3f64.sqrt();
            let rad = Vector5::new(side, side, side, h[0], h[1]);
            let bound = change_row(&e0, 1.0, 2, h[0] + h[1], &rad);
            for k in 0..40 {
                let mut s = || match k % 2 {
                    0 => g.gen_range(-1.0..1.0),
                    _ if g.gen_bool(0.5) => 1.0,
                    _ => -1.0,
                };
                let p = [p0[0] + h[0] * s(), p0[1] + h[1] * s()];
                let t = t0
                    + unit(&mut g).into_inner()
                        * rho
                        * if k % 2 == 0 {
                            g.gen_range(0.0..1.0)
                        } else {
                            1.0
                        };
                let e = at(&p, &t);
                let moved = [
                    (e.dt - e0.dt).norm(),
                    (e.dp[0] - e0.dp[0]).abs(),
                    (e.dp[1] - e0.dp[1]).abs(),
                ];
                for (m, b) in moved.into_iter().zip([bound[0], bound[P], bound[P + 1]]) {
                    assert!(m <= b + 1e-12, "case {case}: moved {m:e} past {b:e}");
                    worst = worst.max(m / (b + 1e-12));
                }
            }
            // The value is the distance's: (|g|² − d²)/(2d), zero on it.
            let r0 = rot(&p0);
            let on_line = r0 * lm.point.coords + t0;
            let dist = (pf.coords - on_line)
                .cross(&(r0 * lm.dir.into_inner()))
                .norm();
            assert!((e0.f - (dist * dist - d * d) / (2.0 * d)).abs() < 1e-12);
        }
        assert!(worst > 0.2, "the bound is never approached: {worst}");
        println!("largest share of the bound taken: {worst:.2}");
    }
}
