//! The first-order test of the certified search (DESIGN.md 3.10): a cell
//! excluded, or proven to hold at most one root, and a root found proven
//! the only one in a region around it, so that the cells inside go at once
//! instead of being halved down to [`super::certified::NEIGHBOURHOOD`] (the
//! zero-order exclusion cannot exclude a cell that holds a root, nor easily
//! its neighbours).
//!
//! The unknowns are the family's parameters `p` and the translation in
//! units of the task's extent, `s = t/L`; the equations are a square
//! choice among the translational constraints' scalar equations (and the
//! family's extra rotational condition, [`super::jacobian`]). With `Y` the
//! inverse of the Jacobian at a box's centre `x₀` and `B` a bound on how
//! far the Jacobian moves over the box of half-widths `rad`, every root `x`
//! of the box has `|x − x₀ + Y·F(x₀)| ≤ (|I − Y·J(x₀)| + |Y|·B)·rad`
//! componentwise (the Krawczyk operator): a Newton step further than that
//! excludes the box, a right side below `rad` makes `x − Y·F(x)` contract
//! it (two roots in it are one), and with the step added still within
//! `rad` the box maps into itself (one root exists). Without a square
//! system, combinations that cancel the translation give the mean-value
//! exclusion ([`eliminated`]). `B` comes from exact geometry: a rotation by
//! at most `w` moves a vector `v` by at most `w·|v|`, and each parameter's
//! angular velocity turns by at most `w` (a constant axis, or `R·u` for a
//! cone's second angle).

use arrayvec::ArrayVec;
use nalgebra::{Rotation3, Vector3};

use super::certified::{
    angle, translation_guess, Cell, Family, Polish, MAX_BALLS, NEIGHBOURHOOD, SAME_ROOT,
};
use super::jacobian::{
    change_row, dummy, equations_into, row, Equation, Matrix5, Vector5, MAX_EQUATIONS, N, P,
};
use crate::fundamental::Translational;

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

/// The equations of a system at the family's rotation `r` and translation
/// `t`, into `all`: [`equations_into`], and over one parameter the
/// dummy's, last.
fn system_equations(
    fam: &Family,
    trans: &[Translational],
    (r, t): (&Rotation3<f64>, &Vector3<f64>),
    all: &mut Equations,
) -> Option<()> {
    equations_into(fam, trans, r, t, all)?;
    if fam.dims == 1 {
        all.try_push(dummy()).ok()?;
    }
    Some(())
}

/// A buffer of equations at one point.
type Equations = ArrayVec<Equation, MAX_EQUATIONS>;

impl System {
    /// The system of the equations `pick` (chosen here when `None`) among
    /// `all` ([`system_equations`] at a point).
    fn of(fam: &Family, all: &[Equation], pick: &mut Option<ArrayVec<usize, N>>) -> Option<System> {
        let length = fam.length;
        if pick.is_none() {
            *pick = Some(choose(all, length)?);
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
        let mut b = Matrix5::zeros();
        for (i, e) in self.eqs.iter().enumerate() {
            b.set_row(
                i,
                &change_row(e, self.length, self.dims, w, rad).transpose(),
            );
        }
        (self.residual.abs() + self.y.abs() * b) * rad
    }
}

/// The first-order exclusion when the equations do not make a square
/// system (fewer than the unknowns: a two-parameter family with one
/// condition beyond the translation's): a combination `y` of them that
/// cancels the translation's columns leaves, for any root `x` of the box,
/// `|y·F₀| ≤ Σⱼ |(y·J₀)ⱼ|·radⱼ + Σᵢ |yᵢ|·(Bᵢ·rad)` (the mean value form).
/// Whether some `y` breaks it.
fn eliminated(eqs: &[Equation], length: f64, dims: usize, w: f64, rad: &Vector5) -> bool {
    let rows: ArrayVec<(Vector5, f64), MAX_EQUATIONS> =
        eqs.iter().map(|e| row(e, length)).collect();
    let m = rows.len();
    if m <= 3 {
        return false;
    }
    // An orthonormal basis of the translation's columns (in Rᵐ: only the
    // first m entries of each are used, so nothing longer is built).
    let dot = |a: &[f64], b: &[f64]| a[..m].iter().zip(&b[..m]).map(|(x, y)| x * y).sum::<f64>();
    let mut basis = [[0.0; MAX_EQUATIONS]; 3];
    let mut found = 0;
    for k in 0..3 {
        let (done, rest) = basis.split_at_mut(found);
        let col = &mut rest[0];
        for (c, (v, _)) in col.iter_mut().zip(&rows) {
            *c = v[k];
        }
        for b in done.iter() {
            let d = dot(b, col);
            for (c, x) in col[..m].iter_mut().zip(b) {
                *c -= x * d;
            }
        }
        let norm = dot(col, col).sqrt();
        if norm > CHOICE_EPS {
            for c in &mut col[..m] {
                *c /= norm;
            }
            found += 1;
        }
    }
    let basis = &basis[..found];
    let slack: ArrayVec<f64, MAX_EQUATIONS> = eqs
        .iter()
        .map(|e| change_row(e, length, dims, w, rad).dot(rad))
        .collect();
    (0..m).any(|i| {
        // The i-th equation less its part along the translation's columns.
        let y =
            |k: usize| f64::from(u8::from(k == i)) - basis.iter().map(|b| b[k] * b[i]).sum::<f64>();
        if (0..m).map(|k| y(k).powi(2)).sum::<f64>() < 0.01 {
            return false;
        }
        let (mut value, mut grad) = (0.0, Vector5::zeros());
        let mut moved = 0.0;
        for (k, (v, f)) in rows.iter().enumerate() {
            let yk = y(k);
            value += yk * f;
            grad += v * yk;
            moved += yk.abs() * slack[k];
        }
        let reach = grad.abs().dot(rad) + moved;
        value.abs() > reach * (1.0 + MARGIN) + TINY
    })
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

/// The first-order test of the cell `c` (its centre's rotation `r`) whose
/// translations are all within `rho` (metres) of `t`: by the Krawczyk
/// operator at the centre, the box holds no root when a Newton step leaves
/// it further than the operator can bring it back, and at most one when
/// the operator contracts it; without a square system, by [`eliminated`].
fn test(fam: &Family, trans: &[Translational], (c, r, t, rho): Bounded) -> Verdict {
    let rad = half_widths(fam, rho / fam.length, &c.half);
    let w = (fam.radius)(&c.half);
    let mut all = Equations::new();
    if system_equations(fam, trans, (r, t), &mut all).is_none() {
        return Verdict::Open;
    }
    if let Some(sys) = System::of(fam, &all, &mut None) {
        let spread = sys.spread(&rad, w);
        if (0..N).any(|i| sys.step[i].abs() > (rad[i] + spread[i]) * (1.0 + MARGIN) + TINY) {
            return Verdict::Empty;
        }
        if (0..N).all(|i| spread[i] < CONTRACTION * rad[i]) {
            return Verdict::Alone;
        }
    }
    // Without the dummy's row.
    let real = &all[..all.len() - usize::from(fam.dims == 1)];
    if eliminated(real, fam.length, fam.dims, w, &rad) {
        return Verdict::Empty;
    }
    Verdict::Open
}

/// [`prove`] about the root `x` (its translation near `t`): only the
/// regions about `x` itself. From a translation `t` far from the root's,
/// Newton's steps can reach another root, and a region proven about that
/// one would let the cells about a root never found go as settled (a
/// look-at set lost one of its roots so).
pub fn around(
    fam: &Family,
    trans: &[Translational],
    x: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> Vec<Unique> {
    let mut proven = (fam.params)(x).map_or_else(Vec::new, |p| prove(fam, trans, p, *t));
    proven.retain(|u| angle(&(fam.rot)(&u.p), x) <= NEIGHBOURHOOD);
    proven
}

/// The largest regions about the root near parameters `p` (and
/// translation `t`) that hold no other root of `trans` on `fam`, one for
/// each weight of the translations against the parameters where one is
/// proven: none when there is no square system, the Jacobian is
/// singular, or nothing contracts.
pub fn prove(fam: &Family, trans: &[Translational], p: [f64; 2], t: Vector3<f64>) -> Vec<Unique> {
    let length = fam.length;
    let Some((p, t, sys, _)) = refined(fam, trans, (p, t), REFINE) else {
        return Vec::new();
    };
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

/// `steps` Newton steps on a square choice of the equations (the same
/// throughout) from parameters `p` and translation `t`: where they end,
/// the system there, and the largest residual of every equation there
/// (units of the extent for a translational one); `None` without a square
/// system.
fn refined(
    fam: &Family,
    trans: &[Translational],
    (mut p, mut t): ([f64; 2], Vector3<f64>),
    steps: usize,
) -> Option<([f64; 2], Vector3<f64>, System, f64)> {
    let mut pick = None;
    let mut all = Equations::new();
    let mut at = |p: &[f64; 2], t: &Vector3<f64>, pick: &mut Option<ArrayVec<usize, N>>| {
        system_equations(fam, trans, (&(fam.rot)(p), t), &mut all)?;
        System::of(fam, &all, pick)
    };
    let mut sys = at(&p, &t, &mut pick)?;
    for _ in 0..steps {
        for (i, q) in p.iter_mut().take(fam.dims).enumerate() {
            *q -= sys.step[P + i];
        }
        t -= sys.step.fixed_rows::<3>(0) * fam.length;
        sys = at(&p, &t, &mut pick)?;
    }
    // `all` holds the equations at the last point.
    let worst = all
        .iter()
        .map(|e| row(e, fam.length).1.abs())
        .fold(0.0, f64::max);
    Some((p, t, sys, worst))
}

/// Steps of [`newton_root`]: quadratic convergence from a cell at the
/// search's polish radius, or at its resolution.
const NEWTON_STEPS: usize = 8;

/// Where every equation holds to this (units of the extent, or radians),
/// Newton's method has reached a root: the residual the polish accepts
/// ([`super::descent::POLISHED_RESIDUAL`]).
const NEWTON_RESIDUAL: f64 = super::descent::POLISHED_RESIDUAL;

/// The root Newton's method on the family's parameters and the
/// translation reaches from parameters `p` and translation `t` (a cell's
/// centre and the centre of a ball its translations are in), when
/// every equation holds there: for a cell the polish (a descent on the
/// branch's equations over every rotation) takes to another root.
pub fn newton_root(
    fam: &Family,
    trans: &[Translational],
    p: [f64; 2],
    t: Vector3<f64>,
) -> Option<Rotation3<f64>> {
    let (p, _, _, worst) = refined(fam, trans, (p, t), NEWTON_STEPS)?;
    (worst <= NEWTON_RESIDUAL).then(|| (fam.rot)(&p))
}

/// A ball of translations: centre, radius (metres).
pub type Ball = (Vector3<f64>, f64);

/// [`settled`] over each ball of a cell's translations,
/// a root placed in a ball only when there is one: whether every ball
/// is settled, and the roots found (also those a polish reached outside
/// the cell: real roots, which let the cells about them go at once
/// instead of being polished towards them again).
pub fn settled_all(
    fam: &Family,
    trans: &[Translational],
    (c, r, balls): (&Cell, &Rotation3<f64>, &[Ball]),
    roots: &[Rotation3<f64>],
    proven: &[Unique],
    polish: &mut Polish,
) -> (bool, ArrayVec<Rotation3<f64>, MAX_BALLS>) {
    let mut new = ArrayVec::new();
    let one = balls.len() == 1;
    let all = balls.iter().all(|(t, rho)| {
        let (done, found) = settled(fam, trans, (c, r, t, *rho), roots, proven, one, polish);
        new.extend(found);
        done
    });
    (all, new)
}

/// A cell, its centre's rotation, and the ball (centre, radius) that holds
/// every translation its conditions admit.
pub type Bounded<'a> = (&'a Cell, &'a Rotation3<f64>, &'a Vector3<f64>, f64);

/// A root `x`, unless it is one of `roots` already, and the regions
/// proven to hold it alone.
pub fn keep(
    fam: &Family,
    trans: &[Translational],
    x: Rotation3<f64>,
    roots: &mut Vec<Rotation3<f64>>,
    proven: &mut Vec<Unique>,
) {
    if roots.iter().any(|y| angle(y, &x) < SAME_ROOT) {
        return;
    }
    proven.extend(around(fam, trans, &x, &translation_guess(&x, trans)));
    roots.push(x);
}

/// Whether the first-order test settles a cell, and a root a polish
/// found: the cell lies in a region proven to hold one root alone, or
/// holds no root ([`test`]), or (when `alone`: its translations are all
/// in this ball) at most one, known or found from its centre by `polish`
/// (a root the polish reaches outside the cell is returned, the cell not
/// settled).
fn settled(
    fam: &Family,
    trans: &[Translational],
    (c, r, t, rho): Bounded,
    roots: &[Rotation3<f64>],
    proven: &[Unique],
    alone: bool,
    polish: &mut Polish,
) -> (bool, Option<Rotation3<f64>>) {
    if proven.iter().any(|u| u.holds(&c.centre, &c.half, t, rho)) {
        return (true, None);
    }
    match test(fam, trans, (c, r, t, rho)) {
        Verdict::Empty => (true, None),
        Verdict::Alone if alone => {
            let inside = |x: &Rotation3<f64>| {
                (fam.params)(x).is_some_and(|p| {
                    (0..fam.dims).all(|i| wrapped(p[i] - c.centre[i]).abs() <= c.half[i])
                })
            };
            if roots.iter().any(inside) {
                return (true, None);
            }
            // Newton's method from the centre first: the operator contracts
            // the box, so it converges to the root there is, if any, at a
            // fraction of a descent's cost.
            if let Some(x) = newton_root(fam, trans, c.centre, *t) {
                return (inside(&x), Some(x));
            }
            match polish(r, false) {
                Some(x) => (inside(&x), Some(x)),
                None => (false, None),
            }
        }
        Verdict::Alone | Verdict::Open => (false, None),
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::geometry::Plane;
    use nalgebra::Point3;

    /// A point at (1, 0, 0) turning about z onto the plane x = cos δ, the
    /// translation pinned to zero: roots at θ = ±δ.
    pub(in crate::solver::numeric) fn turning(delta: f64) -> Vec<Translational> {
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
            off: &|_, _| false,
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

    /// Asked about a rotation whose Newton steps reach another root (here
    /// one that is no root, 0.05 rad from −δ), [`around`] proves no region:
    /// one about −δ would let the cells about it go as settled though
    /// that root is never kept. About a root itself, it proves one.
    #[test]
    fn a_region_is_proven_only_about_the_root_asked_about() {
        let delta = 0.5;
        let rot = |th: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), th);
        let trans = turning(delta);
        // Newton's steps from there do reach −δ, proven alone.
        assert!(!prove(&about_z(), &trans, [-0.9 * delta, 0.0], Vector3::zeros()).is_empty());
        let off = around(&about_z(), &trans, &rot(-0.9 * delta), &Vector3::zeros());
        assert!(off.is_empty(), "{off:?}");
        let on = around(&about_z(), &trans, &rot(-delta), &Vector3::zeros());
        assert!(!on.is_empty() && on.iter().all(|u| (u.p[0] + delta).abs() < 1e-12));
    }

    #[test]
    fn newton_s_method_reaches_the_root_near_its_start_and_only_a_root() {
        let delta = 0.3;
        for (start, root) in [(0.35, delta), (-0.2, -delta), (-0.45, -delta)] {
            let x = newton_root(&about_z(), &turning(delta), [start, 0.0], Vector3::zeros())
                .unwrap_or_else(|| panic!("from {start}: no root"));
            assert!(
                (x.scaled_axis().z - root).abs() < 1e-12,
                "from {start}: {x:?}"
            );
        }
        // The plane beyond the point's reach: no root, none claimed.
        let mut far = turning(delta);
        far[3] = Translational::PointPlane {
            pm: Point3::new(1.0, 0.0, 0.0),
            pf: Plane::new(Point3::new(1.2, 0.0, 0.0), Vector3::x()).unwrap(),
        };
        for start in [0.0, 0.3, 2.0] {
            assert_eq!(
                newton_root(&about_z(), &far, [start, 0.0], Vector3::zeros()),
                None
            );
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
