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
//! least δ/2.
//!
//! A rotation also keeps the determinant of three mobile vectors. If each
//! `R uₖ` is within αₖ + r of `vₖ` (a chord of at most αₖ + r), the
//! determinant of the `R uₖ` differs from that of the `vₖ` by at most the
//! sum of the chords (multilinear, unit columns), so a difference Δ of the
//! two determinants proves a miss of (Δ − Σαₖ)/3: three faces of a box on
//! three faces of a corner with their senses open, the mirrored branches
//! (each pair of normals allowed, the handedness not: Δ = 2). No tolerance
//! is involved.
//!
//! A constraint whose angle α is small (an axis on an axis, the segment of
//! two pinned points) nearly fixes `R u` at `v`: the rotations that fix it
//! exactly are one circle, R(t) = Rot(v, t) R₀. Along it, the largest
//! residual of the others, g(t), changes at most as fast as t (each moved
//! vector turns at most that fast), so samples of g with their spacing
//! bound its minimum δ from below. A rotation within `r` of every
//! constraint is at most α + r from the circle, where every other residual
//! is at most 2r + α: so r ≥ (δ − α)/2. Three point contacts whose third
//! contact falls on the wrong side of the first two are proven dead this
//! way, where pairs and triples see nothing.
//!
//! Where a rotation takes one mobile vector `u` decides the constraints on
//! `u`, and bounds those on any other vector from below (it lies on a
//! circle about `R u`, whatever the turn about `u`): along the cone of one
//! constraint on `u` (the circle `R u` is on when that one holds exactly)
//! the largest of those bounds g has its minimum δ bounded by samples as
//! above, and r ≥ δ/2. Three cones on one vector that meet in pairs but
//! not all three are proven dead this way, a one-parameter search, and so
//! are two that meet where a third vector cannot reach its cone.
//!
//! Any constraint, whatever its angle, is held exactly by the rotations
//! R(s, t) = Rot(v, s) R_w Rot(u, t) (R_w takes u onto one vector w of its
//! cone): a torus of them. Along it the others' largest residual changes
//! at most by |ds| + |dt|, so cells of the torus bound its minimum δ, and
//! a rotation within `r` of every constraint is within `r` of the torus:
//! r ≥ δ/2. Three cones whose pairs each meet but not all three are
//! proven dead this way.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Rotation3, Vector3};

use crate::fundamental::{Rotational, Tagged};
use crate::geometry::angle_between;

/// A constraint is a pivot of [`circle_bound`] when its angle (or its
/// supplement) is below this: a wider cone leaves the bound (δ − α)/2 with
/// little to prove.
const PIVOT_ANGLE: f64 = 0.1;

/// What rounding leaves in an angle of [`circle_bound`] (radians): taken
/// off the bound, so a set that holds exactly proves nothing.
const ROUNDING: f64 = 1e-14;

/// Intervals of the circle's parameter sampled first.
const CIRCLE_START: usize = 32;

/// Most evaluations of the residual along one circle (a root, where δ = 0,
/// would refine without end).
const CIRCLE_BUDGET: usize = 512;

/// Cells of the torus of [`cone_bound`] along each parameter at first.
const TORUS_START: usize = 8;

/// Most evaluations of the zero-order search over one torus, before the
/// first-order one.
const ZERO_ORDER_BUDGET: usize = 1024;

/// Most evaluations of the first-order search over one torus, after the
/// zero-order one.
const FIRST_ORDER_BUDGET: usize = 1024;

/// A lower bound (radians) on the largest residual of `rot` at any
/// rotation: 0 when no pair, triple or circle of constraints proves more.
#[cfg(test)]
pub(crate) fn miss_bound(rot: &[Tagged<Rotational>]) -> f64 {
    bound_towards(rot, f64::INFINITY, || false)
}

/// Whether every rotation misses a constraint of `rot` by at least `goal`
/// radians: a pair, triple, circle or torus proves it, found with no more
/// work than that needs.
#[cfg(test)]
pub(crate) fn proves_miss(rot: &[Tagged<Rotational>], goal: f64) -> bool {
    proves_miss_unless(rot, goal, || false)
}

/// [`proves_miss`], asking `held` before the tori whether some rotation
/// holds every constraint within `goal`: no bound passes such a witness,
/// so the answer is then no, without the tori's searches (which would
/// spend their budgets refining cells around it: milliseconds).
pub(crate) fn proves_miss_unless(
    rot: &[Tagged<Rotational>],
    goal: f64,
    held: impl FnOnce() -> bool,
) -> bool {
    bound_towards(rot, goal, held) >= goal
}

/// A lower bound (radians) on the largest residual of `rot` at any
/// rotation, which may stop early once it is at least `goal` or cannot
/// reach it (the torus only with a finite goal, and not once `held` finds
/// a rotation within `goal` of every constraint). The cheap bounds come
/// first: pairs and triples, every circle and one cone on each mobile
/// vector (a one-parameter search each), then `held`, then the tori. (A
/// twin of the 3-2-1 contacts whose dead branches a circle decides paid a
/// 40 µs descent for `held` and a torus before it.)
fn bound_towards(rot: &[Tagged<Rotational>], goal: f64, held: impl FnOnce() -> bool) -> f64 {
    let mut bound = 0.0f64;
    for (k, a) in rot.iter().enumerate() {
        for (l, b) in rot.iter().enumerate().skip(k + 1) {
            bound = bound.max(pair_bound(&a.c, &b.c));
            for c in &rot[l + 1..] {
                bound = bound.max(triple_bound(&a.c, &b.c, &c.c));
            }
        }
    }
    if rot.len() < 3 {
        return bound;
    }
    let others = |k: usize| {
        rot.iter()
            .enumerate()
            .filter(move |&(l, _)| l != k)
            .map(|(_, c)| &c.c)
    };
    // Every circle (a pivot's; a one-parameter search, microseconds), then
    // the cones (along the first of the constraints on each vector), then,
    // asked once, `held`, then the tori.
    for (k, a) in rot.iter().enumerate() {
        if bound >= goal {
            return bound;
        }
        bound = bound.max(circle_bound(&a.c, others(k), goal));
    }
    for (k, a) in rot.iter().enumerate() {
        if bound >= goal {
            return bound;
        }
        if !rot[..k].iter().any(|b| shares(&a.c, &b.c)) {
            bound = bound.max(shared_bound(&a.c, others(k), goal));
        }
    }
    if bound >= goal || !goal.is_finite() || held() {
        return bound;
    }
    for (k, a) in rot.iter().enumerate() {
        if bound >= goal {
            break;
        }
        bound = bound.max(cone_bound(&a.c, others(k), goal));
    }
    bound
}

/// A rotation taking unit `a` onto unit `b` (half a turn about a
/// perpendicular axis when they are opposite).
fn turning(a: &Vector3<f64>, b: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::rotation_between(a, b).unwrap_or_else(|| {
        let axis = a.cross(&Vector3::x()).try_normalize(1e-6);
        let axis = axis.unwrap_or_else(|| a.cross(&Vector3::y()).normalize());
        Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), PI)
    })
}

/// `w` turned by `t` about unit `axis` (Rodrigues).
fn about(axis: &Vector3<f64>, w: &Vector3<f64>, t: f64) -> Vector3<f64> {
    turned_by(axis, w, t.sin_cos())
}

/// `w` turned about unit `axis` by the angle of sine and cosine `(s, c)`.
fn turned_by(axis: &Vector3<f64>, w: &Vector3<f64>, (s, c): (f64, f64)) -> Vector3<f64> {
    let along = axis * axis.dot(w);
    along + (w - along) * c + axis.cross(w) * s
}

/// The bound of the others over the torus of rotations that hold `a`
/// exactly: δ/2, δ the proven minimum of their largest residual on it,
/// refined no further than `goal` needs (0 without a goal: the search is
/// for deciding a dead branch, not for measuring).
fn cone_bound<'a>(a: &Rotational, others: impl Iterator<Item = &'a Rotational>, goal: f64) -> f64 {
    let (u, v) = (a.um.into_inner(), a.uf.into_inner());
    let w = about(&crate::geometry::any_perpendicular(&a.uf), &v, a.alpha);
    let rw = turning(&u, &w);
    // Each other mobile vector turned by t about u, then by R_w: the parts
    // along u, across it, and u × it, each turned by R_w.
    let turned: arrayvec::ArrayVec<_, 16> = others
        .take(16)
        .map(|c| {
            let along = u * u.dot(&c.um);
            let parts = [along, c.um.into_inner() - along, u.cross(&c.um)];
            let half = (0.5 * c.alpha).sin_cos();
            (parts.map(|x| rw * x), c.uf.into_inner(), c.alpha, half)
        })
        .collect();
    let target = 2.0 * goal + ROUNDING;
    // The largest residual at (s, t), and a lower bound on it over the
    // cell of half-width h there: the zero-order one, or the first-order
    // one of the residuals' smooth forms ([`first_order`]).
    let g = |[s, t]: [f64; 2], h: f64, first: bool| {
        let (about_v, (st, ct)) = (s.sin_cos(), t.sin_cos());
        let turn = |x: Vector3<f64>| turned_by(&v, &x, about_v);
        let moved: arrayvec::ArrayVec<Vector3<f64>, 16> = turned
            .iter()
            .map(|([along, perp, side], ..)| turn(along + perp * ct + side * st))
            .collect();
        // Each residual by its chord, at most the angle and as
        // Lipschitz, without an arctangent.
        let value = moved
            .iter()
            .zip(&turned)
            .map(|(m, (_, uf, _, half))| residual_chord(m, uf, *half))
            .fold(0.0f64, f64::max);
        let zero = value - 2.0 * h;
        // Wide cells keep the zero-order bound (the remainder 2h² would
        // swamp the first-order one), as do cells it already decides.
        if !first || h > FIRST_ORDER_WIDTH || zero >= target || value < target {
            return (value, zero);
        }
        let mut pieces: arrayvec::ArrayVec<Piece, 96> = arrayvec::ArrayVec::new();
        for (m, ([_, perp, side], uf, alpha, _)) in moved.iter().zip(&turned) {
            let dt = turn(side * ct - perp * st);
            smooth_forms(m, &[v.cross(m), dt], uf, *alpha, &mut pieces);
        }
        (value, zero.max(first_order(&pieces, h, target)))
    };
    // The zero-order search first (cheap: it settles most tori, a root
    // seen or a wide miss), then the first-order one.
    let zero = |x: [f64; 2], h: f64| g(x, h, false);
    let (mut delta, seen) = proven_minimum(zero, TORUS_START, ZERO_ORDER_BUDGET, target, false);
    if delta < target && seen >= target {
        let first = |x: [f64; 2], h: f64| g(x, h, true);
        delta = proven_minimum(first, TORUS_START, FIRST_ORDER_BUDGET, target, false).0;
    }
    (delta - ROUNDING).max(0.0) / 2.0
}

/// `2 sin(|θ − α|/2)` for unit `m` at the angle θ from unit `v`, with
/// `half` the sine and cosine of α/2: the chord from `m` to the cone of
/// angle α about `v` in their plane, at most `|θ − α|` and 1-Lipschitz in
/// it (so in `m`'s turns), from `|m ∓ v| = 2 sin(θ/2), 2 cos(θ/2)`: exact
/// to rounding near 0 and π, where `acos` or `1 − cos` are not.
fn residual_chord(m: &Vector3<f64>, v: &Vector3<f64>, (sh, ch): (f64, f64)) -> f64 {
    ((m - v).norm() * ch - (m + v).norm() * sh).abs()
}

/// Below this angle (or its supplement) a constraint's smooth form is its
/// chord alone (`cos` is too flat there); above, `cos` too
/// ([`smooth_forms`]).
const PARALLEL: f64 = 1e-3;

/// Pieces [`first_order`] combines at most (the highest over the cell).
const LIVE_PIECES: usize = 12;

/// Cells of [`cone_bound`] wider than this (half-width, radians) keep the
/// zero-order bound.
const FIRST_ORDER_WIDTH: f64 = 0.1;

/// A linear lower bound `a + g·d` on a residual near a cell's centre.
type Piece = (f64, [f64; 2]);

/// The smooth forms of the residual `|∠(m, v) − α|` of a moved vector `m`
/// (its derivatives `dm` over the two parameters), each at most the
/// residual and each a linear function of `m` (so within `2h²` of its
/// linearisation over a cell of half-width `h`, every second derivative
/// of `m` being at most 1): `±(m·v − cos α)` (cos is 1-Lipschitz; not at
/// a parallelism, where it is flat), and for a narrow cone (α' = min(α,
/// π − α) below [`PIVOT_ANGLE`]) `±(mₖ − wₖ) − α'` (the chord to `w = ±v`
/// is at most the angle).
fn smooth_forms(
    m: &Vector3<f64>,
    dm: &[Vector3<f64>; 2],
    v: &Vector3<f64>,
    alpha: f64,
    pieces: &mut arrayvec::ArrayVec<Piece, 96>,
) {
    let mut push = |a: f64, g: [f64; 2], off: f64| {
        if pieces.remaining_capacity() >= 2 {
            pieces.push((a - off, g));
            pieces.push((-a - off, [-g[0], -g[1]]));
        }
    };
    let near = alpha.min(PI - alpha);
    if near < PIVOT_ANGLE {
        // Outside a narrow cone the chord's components tell the miss.
        let w = if alpha <= FRAC_PI_2 { *v } else { -v };
        for k in 0..3 {
            push(m[k] - w[k], [dm[0][k], dm[1][k]], near);
        }
    }
    if near >= PARALLEL {
        push(m.dot(v) - alpha.cos(), [dm[0].dot(v), dm[1].dot(v)], 0.0);
    }
}

/// A lower bound over the box `|dᵢ| ≤ h` of the largest of the linear
/// `pieces`, less the `2h²` each is off its residual. Any weights λ ≥ 0
/// summing to 1 bound it by `Σ λᵢ aᵢ − h·|Σ λᵢ gᵢ|₁` (LP duality), and the
/// best weights rest on one piece, two (then the bound is concave and
/// piecewise linear in λ: largest at an end or where a component of the
/// combined slope vanishes), or three whose slopes surround 0: so the best
/// of those is the least of the largest piece over the box. It stops once
/// the bound reaches `target`, or when it cannot.
fn first_order(pieces: &[Piece], h: f64, target: f64) -> f64 {
    let low = |(a, g): &Piece| a - h * (g[0].abs() + g[1].abs());
    let high = |(a, g): &Piece| a + h * (g[0].abs() + g[1].abs());
    let remainder = 2.0 * h * h;
    // Enough to prove the target, and the most the pieces can give (the
    // largest of them at the centre).
    let enough = target + remainder;
    let top = pieces.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let mut best = pieces.iter().map(low).fold(f64::NEG_INFINITY, f64::max);
    if best >= enough || top < enough {
        return best - remainder;
    }
    // Only a piece that can exceed the best somewhere in the box matters;
    // of those, the highest (any subset bounds the largest from below).
    let mut live: arrayvec::ArrayVec<Piece, 96> =
        pieces.iter().filter(|p| high(p) > best).copied().collect();
    if live.len() > LIVE_PIECES {
        live.select_nth_unstable_by(LIVE_PIECES, |p, q| high(q).total_cmp(&high(p)));
        live.truncate(LIVE_PIECES);
    }
    for (k, (ai, gi)) in live.iter().enumerate() {
        for (aj, gj) in &live[k + 1..] {
            let at = |l: f64| {
                let g = [l * gi[0] + (1.0 - l) * gj[0], l * gi[1] + (1.0 - l) * gj[1]];
                l * ai + (1.0 - l) * aj - h * (g[0].abs() + g[1].abs())
            };
            best = best.max(at(0.0)).max(at(1.0));
            for c in 0..2 {
                let den = gj[c] - gi[c];
                let l = if den != 0.0 { gj[c] / den } else { -1.0 };
                if (0.0..=1.0).contains(&l) {
                    best = best.max(at(l));
                }
            }
        }
    }
    if best >= enough {
        return best - remainder;
    }
    // Three pieces whose slopes surround 0: λ, their barycentric weights
    // of the origin, combine them to a constant.
    let cross = |a: &[f64; 2], b: &[f64; 2]| a[0] * b[1] - a[1] * b[0];
    for (k, (ai, gi)) in live.iter().enumerate() {
        for (l, (aj, gj)) in live.iter().enumerate().skip(k + 1) {
            for (ak, gk) in &live[l + 1..] {
                let w = [cross(gj, gk), cross(gk, gi), cross(gi, gj)];
                let sum = w[0] + w[1] + w[2];
                if sum != 0.0 && w.iter().all(|x| x * sum >= 0.0) {
                    // The slope they leave, to rounding (nearly parallel
                    // slopes make it large): taken off as for any weights.
                    let l = w.map(|x| x / sum);
                    let slope = [0, 1].map(|c| l[0] * gi[c] + l[1] * gj[c] + l[2] * gk[c]);
                    let value = l[0] * ai + l[1] * aj + l[2] * ak;
                    best = best.max(value - h * (slope[0].abs() + slope[1].abs()));
                }
            }
        }
        if best >= enough {
            break;
        }
    }
    best - remainder
}

/// Mobile vectors this near (radians) count as one for [`bound_towards`]:
/// the cone of one of them is searched by [`shared_bound`], not each.
const SHARED_ANGLE: f64 = 1e-6;

/// Whether `c`'s mobile vector is within [`SHARED_ANGLE`] of `a`'s or of
/// its opposite.
fn shares(a: &Rotational, c: &Rotational) -> bool {
    let sign = if a.um.dot(&c.um) >= 0.0 { 1.0 } else { -1.0 };
    angle_between(&(a.um.into_inner() * sign), &c.um) <= SHARED_ANGLE
}

/// The bound of the others along `a`'s cone: the rotations that hold `a`
/// exactly take its mobile vector `u` onto that circle. Where one takes
/// `u` to `x`, another constraint's mobile vector, at the angle β from
/// `u`, is on the circle of angle β about `x`, whose angles to its fixed
/// vector `f` span `[|θ − β|, min(θ + β, 2π − θ − β)]` (θ = ∠(x, f)): the
/// constraint misses by at least its angle's distance from that span,
/// whatever the turn about `u` (exactly its residual when β is 0 or π: a
/// constraint on `±u`). A rotation within `r` of every constraint takes
/// `u` within `r` of the circle, and the turn that puts it there moves
/// each residual by at most `r`: the largest of those distances g there
/// is at most `2r`, so `r ≥ δ/2`, δ the proven minimum of g along the
/// circle (g changes at most as fast as the point turns about the cone's
/// axis). Three cones on one vector without a common point are proven dead
/// this way in a one-parameter search, where the torus of one of them
/// spends hundreds of microseconds, and so are two cones on one vector
/// whose meeting points leave a third vector off its cone at every turn
/// (a tetrahedron's redundant twin, 350 µs in a torus).
fn shared_bound<'a>(
    a: &Rotational,
    others: impl Iterator<Item = &'a Rotational>,
    goal: f64,
) -> f64 {
    let (u, v) = (a.um.into_inner(), a.uf.into_inner());
    let rest: arrayvec::ArrayVec<(f64, Vector3<f64>, f64), 16> = others
        .take(16)
        .map(|c| (angle_between(&u, &c.um), c.uf.into_inner(), c.alpha))
        .collect();
    let w = about(&crate::geometry::any_perpendicular(&a.uf), &v, a.alpha);
    let g = |t: f64| {
        let x = about(&v, &w, t);
        rest.iter()
            .map(|(beta, f, alpha)| {
                let (lo, hi) = span(&x, f, *beta);
                (lo - alpha).max(alpha - hi).max(0.0)
            })
            .fold(0.0, f64::max)
    };
    along_circle(g, goal, 0.0)
}

/// The angles to unit `f` of the unit vectors at the angle β from unit
/// `x`: `[|θ − β|, min(θ + β, 2π − θ − β)]`, θ = ∠(x, f).
fn span(x: &Vector3<f64>, f: &Vector3<f64>, beta: f64) -> (f64, f64) {
    let theta = angle_between(x, f);
    ((theta - beta).abs(), (theta + beta).min(TAU - theta - beta))
}

/// `(δ − slack)/2`, δ the proven minimum over the turn of `g` (which
/// changes at most as fast as its argument), refined no further than
/// proving `goal` for that bound needs: the bound of [`circle_bound`] and
/// [`shared_bound`] along their circles.
fn along_circle(g: impl Fn(f64) -> f64, goal: f64, slack: f64) -> f64 {
    let target = 2.0 * goal + slack + ROUNDING;
    let g = |[t]: [f64; 1], h: f64| {
        let m = g(t);
        (m, m - h)
    };
    let (delta, _) = proven_minimum(g, CIRCLE_START, CIRCLE_BUDGET, target, !goal.is_finite());
    (delta - slack - ROUNDING).max(0.0) / 2.0
}

/// The bound of the others along the circle of rotations that fix pivot
/// `a` exactly (0 when `a` is no pivot): (δ − α)/2, δ the proven minimum of
/// their largest residual along it, refined no further than `goal` needs.
fn circle_bound<'a>(
    a: &Rotational,
    others: impl Iterator<Item = &'a Rotational>,
    goal: f64,
) -> f64 {
    // The pivot's target: v, or −v for an angle near π.
    let (v, alpha) = if a.alpha <= FRAC_PI_2 {
        (a.uf.into_inner(), a.alpha)
    } else {
        (-a.uf.into_inner(), PI - a.alpha)
    };
    if alpha >= PIVOT_ANGLE {
        return 0.0;
    }
    let r0 = turning(&a.um, &v);
    // Each other constraint along the circle: R(t) R₀ u = w∥ + w⊥ cos t + (v × w) sin t.
    let moved: arrayvec::ArrayVec<_, 16> = others
        .take(16)
        .map(|c| {
            let w = r0 * c.um.into_inner();
            let along = v * v.dot(&w);
            (along, w - along, v.cross(&w), c.uf.into_inner(), c.alpha)
        })
        .collect();
    let g = |t: f64| {
        let (s, c) = t.sin_cos();
        moved
            .iter()
            .map(|(along, perp, side, uf, alpha)| {
                (angle_between(&(along + perp * c + side * s), uf) - alpha).abs()
            })
            .fold(0.0, f64::max)
    };
    along_circle(g, goal, alpha)
}

/// A lower bound on the minimum of a function over the `D`-torus
/// [−π, π)^D, `g` giving its value at a cell's centre and a lower bound
/// over the cell of half-width `h` (`g − D·h` where it changes at most by
/// the sum of its arguments' changes): the smallest bound over cells, from
/// `start`^D cells, each time splitting the cell where that is smallest
/// into 2^D, until it proves `target` or a value below `target` is seen,
/// or `budget` evaluations are spent; when `precise`, also once it is
/// within half the smallest value seen (or that value is 0). With the
/// smallest value seen.
fn proven_minimum<const D: usize>(
    g: impl Fn([f64; D], f64) -> (f64, f64),
    start: usize,
    budget: usize,
    target: f64,
    precise: bool,
) -> (f64, f64) {
    let h = PI / start as f64;
    // Cells by their lower bound, the smallest first.
    let mut cells: BinaryHeap<Lowest<D>> = BinaryHeap::with_capacity(budget);
    // Evaluates a cell and keeps it: its value at the centre.
    let visit = |centre: [f64; D], h: f64, cells: &mut BinaryHeap<Lowest<D>>| {
        let (m, lower) = g(centre, h);
        cells.push(Lowest { lower, centre, h });
        m
    };
    let mut seen = f64::INFINITY;
    for index in 0..start.pow(D as u32) {
        // Dimension 0 is the most significant digit of `index`.
        let centre: [f64; D] = std::array::from_fn(|i| {
            let digit = index / start.pow((D - 1 - i) as u32) % start;
            -PI + h * (2 * digit + 1) as f64
        });
        seen = seen.min(visit(centre, h, &mut cells));
    }
    let mut evaluations = cells.len();
    let children = 1usize << D;
    loop {
        let Some(cell) = cells.pop() else {
            return (0.0, seen);
        };
        let lower = cell.lower;
        let decided = lower >= target || seen < target;
        let close = precise && (lower >= 0.5 * seen || seen <= 0.0);
        if decided || close || evaluations + children > budget {
            return (lower.max(0.0), seen);
        }
        let q = cell.h / 2.0;
        for signs in 0..children {
            // Child `signs`: bit D − 1 − i set moves dimension i up.
            let child: [f64; D] = std::array::from_fn(|i| {
                let up = signs >> (D - 1 - i) & 1 == 1;
                cell.centre[i] + if up { q } else { -q }
            });
            seen = seen.min(visit(child, q, &mut cells));
        }
        evaluations += children;
    }
}

/// A cell of [`proven_minimum`], ordered so that the heap's top is the
/// cell of the smallest lower bound (NaN last).
struct Lowest<const D: usize> {
    lower: f64,
    centre: [f64; D],
    h: f64,
}

impl<const D: usize> PartialEq for Lowest<D> {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl<const D: usize> Eq for Lowest<D> {}

impl<const D: usize> PartialOrd for Lowest<D> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl<const D: usize> Ord for Lowest<D> {
    fn cmp(&self, other: &Self) -> Ordering {
        other.lower.total_cmp(&self.lower)
    }
}

/// The bound of three constraints from the determinant a rotation keeps.
fn triple_bound(a: &Rotational, b: &Rotational, c: &Rotational) -> f64 {
    let mobile = a.um.dot(&b.um.cross(&c.um));
    let fixed = a.uf.dot(&b.uf.cross(&c.uf));
    ((mobile - fixed).abs() - (a.alpha + b.alpha + c.alpha)).max(0.0) / 3.0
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

    /// Random unit vectors from a seeded generator (each from three draws
    /// in [−1, 1), x first).
    pub(crate) fn units(seed: u64) -> impl FnMut() -> Vector3<f64> {
        use rand::{Rng, SeedableRng};
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        move || {
            let x: [f64; 3] = std::array::from_fn(|_| g.gen_range(-1.0..1.0));
            Vector3::from(x).normalize()
        }
    }

    /// The largest residual of `rot` at `r`.
    fn worst(rot: &[Tagged<Rotational>], r: &Rotation3<f64>) -> f64 {
        rot.iter()
            .map(|t| (angle_between(&(r * t.c.um.into_inner()), &t.c.uf) - t.c.alpha).abs())
            .fold(0.0, f64::max)
    }

    /// The least [`worst`] of `rot` over 20 000 rotations about axes from
    /// `unit` by up to 3 rad.
    fn least_sampled(rot: &[Tagged<Rotational>], unit: &mut impl FnMut() -> Vector3<f64>) -> f64 {
        (0..20_000)
            .map(|_| worst(rot, &Rotation3::from_scaled_axis(unit() * 3.0)))
            .fold(f64::INFINITY, f64::min)
    }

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

    /// Three parallelisms and a perpendicularity that one rotation holds
    /// to rounding (a random set at ×1e4 the first-order torus once called
    /// dead): no miss is proven.
    #[test]
    fn a_set_held_to_rounding_proves_no_miss() {
        let v = |x: [f64; 3]| Vector3::from(x);
        let rot = [
            tagged(
                v([
                    0.22130625526213896,
                    -0.20091855763959188,
                    0.9542825968118013,
                ]),
                v([-0.5739497216695488, 0.09889392355096001, 0.8128971084215667]),
                0.0,
            ),
            tagged(
                v([-0.761886567654677, 0.6390848271796501, 0.1053538879023078]),
                v([-0.04212153953517194, 0.922509699738318, -0.3836686458337524]),
                0.0,
            ),
            tagged(
                v([
                    -0.43019990110027123,
                    0.09297039139620597,
                    0.8979334894172024,
                ]),
                v([-0.6843098824583581, 0.6379172620965242, 0.3532443226565752]),
                0.0,
            ),
            tagged(
                v([
                    0.22130625526213896,
                    -0.20091855763959188,
                    0.9542825968118013,
                ]),
                v([
                    -0.7923824731566055,
                    0.18345895228281592,
                    -0.5817841773901323,
                ]),
                std::f64::consts::FRAC_PI_2,
            ),
        ];
        assert!(!proves_miss(&rot, 1e-6));
        assert!(!proves_miss(&rot, 1e-2));
        // The same shape at random: three parallelisms and a cone, all held
        // by one rotation (the fixed vectors computed from it, so rounded).
        let mut unit = units(11);
        for case in 0..150 {
            let r = Rotation3::from_scaled_axis(unit() * 2.5);
            let (a, b, c, d, e) = (unit(), unit(), unit(), unit(), unit());
            let mut held = vec![tagged(a, r * a, 0.0), tagged(b, r * b, 0.0)];
            held.push(tagged(c, -(r * c), PI));
            held.push(tagged(d, e, angle_between(&(r * d), &e)));
            for goal in [1e-6, 1e-2] {
                assert!(!proves_miss(&held, goal), "case {case}, goal {goal}");
            }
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
    fn a_box_mirrored_into_a_corner_misses_by_two_thirds() {
        // Each pair of normals can be turned onto its pair of faces; all
        // three only with the handedness kept.
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let kept = [tagged(x, y, 0.0), tagged(y, z, 0.0), tagged(z, x, 0.0)];
        assert_eq!(miss_bound(&kept), 0.0);
        let mirrored = [tagged(x, y, 0.0), tagged(y, z, 0.0), tagged(z, -x, 0.0)];
        let [a, b, c] = [0, 1, 2].map(|i| mirrored[i].c);
        assert!((triple_bound(&a, &b, &c) - 2.0 / 3.0).abs() < 1e-15);
        // The circle of any pivot proves more: along it the two others
        // miss by π/2 at best (the bound is half that, less its steps).
        let m = miss_bound(&mirrored);
        assert!(
            (2.0 / 3.0..=std::f64::consts::FRAC_PI_4).contains(&m),
            "{m}"
        );
    }

    #[test]
    fn two_cones_met_at_different_turns_of_an_axis_are_proven_on_its_circle() {
        // R z = z exactly: R turns about z. x must make a fixed angle with
        // a, which it does at the turn 0.3; y one with b, at −0.5. Each
        // pair (and the triple) has common rotations; the circle has none.
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let turn = |t: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), t);
        let (a, b) = (Vector3::new(0.3, 0.5, 0.8), Vector3::new(-0.6, 0.2, 0.7));
        let (a, b) = (a.normalize(), b.normalize());
        let (aa, ab) = (
            angle_between(&(turn(0.3) * x), &a),
            angle_between(&(turn(-0.5) * y), &b),
        );
        let rot = [tagged(z, z, 0.0), tagged(x, a, aa), tagged(y, b, ab)];
        let c: Vec<_> = rot.iter().map(|t| t.c).collect();
        let pairs = [(0, 1), (0, 2), (1, 2)].map(|(i, j)| pair_bound(&c[i], &c[j]));
        let seen = pairs
            .into_iter()
            .fold(triple_bound(&c[0], &c[1], &c[2]), f64::max);
        assert_eq!(seen, 0.0);
        // The largest residual along the circle, densely sampled: the bound
        // is at most half its minimum, and proves a good share of it.
        let g = |t: f64| {
            let r = turn(t);
            (angle_between(&(r * x), &a) - aa)
                .abs()
                .max((angle_between(&(r * y), &b) - ab).abs())
        };
        let delta = (0..100_000)
            .map(|i| g(-PI + TAU * i as f64 / 100_000.0))
            .fold(f64::INFINITY, f64::min);
        let bound = miss_bound(&rot);
        assert!(delta > 0.05, "{delta}");
        assert!(
            bound <= delta / 2.0 && bound >= 0.2 * delta,
            "{bound} against {delta}"
        );
    }

    /// Three cones on one mobile vector that meet in pairs but not all
    /// three (cones 1 and 2 meet at x and its mirror image in their axes'
    /// plane, cone 3 passes 0.3 rad from x): proven dead along a cone, a
    /// bound at most half the dense minimum of the others along it and at
    /// most every sampled rotation's largest residual; the same with the
    /// third on the opposite vector (its cone about −v); and no miss
    /// where cone 3 passes through x.
    #[test]
    fn three_cones_on_one_vector_without_a_common_point_are_proven_dead_along_one() {
        let mut unit = units(17);
        let u = unit();
        let (v, x) = ([unit(), unit(), unit()], unit());
        let alpha = v.map(|v| angle_between(&x, &v));
        let missed = alpha[2] + 0.3;
        let dead = [
            tagged(u, v[0], alpha[0]),
            tagged(u, v[1], alpha[1]),
            tagged(u, v[2], missed),
        ];
        // Along cone 1 (the points x(t) at its angle about v[0]), densely.
        let w = about(
            &crate::geometry::any_perpendicular(&dead[0].c.uf),
            &v[0],
            alpha[0],
        );
        let others = |y: &Vector3<f64>| {
            (angle_between(y, &v[1]) - alpha[1])
                .abs()
                .max((angle_between(y, &v[2]) - missed).abs())
        };
        let delta = (0..100_000)
            .map(|i| others(&about(&v[0], &w, -PI + TAU * i as f64 / 100_000.0)))
            .fold(f64::INFINITY, f64::min);
        assert!(delta > 0.05, "{delta}");
        let c: Vec<_> = dead.iter().map(|t| t.c).collect();
        let pairs = [(0, 1), (0, 2), (1, 2)].map(|(i, j)| pair_bound(&c[i], &c[j]));
        assert_eq!(pairs, [0.0; 3], "the pairs meet");
        let bound = miss_bound(&dead);
        assert!(
            bound <= delta / 2.0 && bound >= 0.2 * delta,
            "{bound} against {delta}"
        );
        assert!(proves_miss(&dead, 0.2 * delta));
        // Every rotation misses a constraint by at least the bound.
        let sampled = least_sampled(&dead, &mut unit);
        assert!(
            bound <= sampled,
            "{bound} above a sampled rotation's {sampled}"
        );
        let opposite = [dead[0].clone(), dead[1].clone(), tagged(-u, -v[2], missed)];
        assert!((miss_bound(&opposite) - bound).abs() < 1e-12);
        let met = [dead[0].clone(), dead[1].clone(), tagged(u, v[2], alpha[2])];
        assert!(miss_bound(&met) < 1e-12, "{}", miss_bound(&met));
        assert!(!proves_miss(&met, 1e-9));
    }

    /// Two cones on one vector meet at two points; at both, a third
    /// vector's cone is out of reach at every turn about the first, though
    /// each pair meets (a tetrahedron's redundant twin on its wrong side):
    /// the cones' one-parameter search proves the miss without a torus.
    #[test]
    fn two_cones_meeting_where_a_third_vector_cannot_reach_its_cone_are_proven_dead() {
        let dir = nalgebra::Unit::new_normalize;
        let mut proven = 0;
        for seed in 0..40 {
            let mut unit = units(seed);
            let (u, v) = (unit(), unit());
            let (f, x0) = ([unit(), unit(), unit()], unit());
            let alpha = [angle_between(&x0, &f[0]), angle_between(&x0, &f[1])];
            let beta = angle_between(&u, &v);
            // The cones' second meeting point: x·f₀ = cos α₀, x·f₁ = cos α₁,
            // |x| = 1, on the line x = base + s·along (s = x·(f₀ × f₁)).
            let m = nalgebra::Matrix3::from_rows(&[
                f[0].transpose(),
                f[1].transpose(),
                f[0].cross(&f[1]).transpose(),
            ]);
            let inv = m.try_inverse().unwrap();
            let base = inv * Vector3::new(alpha[0].cos(), alpha[1].cos(), 0.0);
            let along = inv * Vector3::z();
            let s0 = (x0 - base).dot(&along) / along.norm_squared();
            let x1 = base + along * (-2.0 * base.dot(&along) / along.norm_squared() - s0);
            assert!((x1.norm() - 1.0).abs() < 1e-9, "{}", x1.norm());
            // Point i of 10 000 along cone k.
            let w = [0, 1].map(|k| {
                about(
                    &crate::geometry::any_perpendicular(&dir(f[k])),
                    &f[k],
                    alpha[k],
                )
            });
            let on_cone = |k: usize, i: usize| about(&f[k], &w[k], TAU * i as f64 / 10_000.0);
            // Each cone's reach along it, densely; the meeting points' spans.
            let reach = |k: usize| {
                (0..10_000)
                    .map(|i| span(&on_cone(k, i), &f[2], beta))
                    .fold((PI, 0.0f64), |(l, h), s| (l.min(s.0), h.max(s.1)))
            };
            let (r0, r1) = (reach(0), reach(1));
            let (lo, hi) = (r0.0.max(r1.0) + 0.05, r0.1.min(r1.1) - 0.05);
            let met = [span(&x0, &f[2], beta), span(&x1, &f[2], beta)];
            let out = |a: f64| met.iter().all(|s| a < s.0 - 0.05 || a > s.1 + 0.05);
            // At point i of cone 0, the larger of cone 1's residual and the
            // distance of angle `a` from the span there.
            let along = |a: f64, i: usize| {
                let x = on_cone(0, i);
                let (l, h) = span(&x, &f[2], beta);
                let off = (l - a).max(a - h).max(0.0);
                (angle_between(&x, &f[1]) - alpha[1]).abs().max(off)
            };
            // Above 0.05 all along cone 0 (cones that meet nearly
            // tangentially leave no such angle).
            let clear = |a: f64| (0..10_000).all(|i| along(a, i) > 0.05);
            let Some(missed) = (0..200)
                .map(|i| lo + (hi - lo) * i as f64 / 200.0)
                .find(|&a| hi > lo && out(a) && clear(a))
            else {
                continue;
            };
            let dead = [
                tagged(u, f[0], alpha[0]),
                tagged(u, f[1], alpha[1]),
                tagged(v, f[2], missed),
            ];
            let c: Vec<_> = dead.iter().map(|t| t.c).collect();
            let pairs = [(0, 1), (0, 2), (1, 2)].map(|(i, j)| pair_bound(&c[i], &c[j]));
            assert_eq!(pairs, [0.0; 3], "seed {seed}: the pairs meet");
            // The dense minimum along cone 0 of what the search bounds: the
            // proof of 0.4 of it needs no torus.
            let delta = (0..10_000)
                .map(|i| along(missed, i))
                .fold(f64::INFINITY, f64::min);
            let goal = 0.4 * delta;
            assert!(
                proves_miss_unless(&dead, goal, || true),
                "seed {seed}: {delta}"
            );
            // Every rotation misses a constraint by at least that.
            let sampled = least_sampled(&dead, &mut unit);
            assert!(
                goal <= sampled,
                "seed {seed}: {goal} above a sampled {sampled}"
            );
            // The rotations that take u to either meeting point, at every
            // turn about it: their best is at least δ.
            let turned =
                |x: &Vector3<f64>, t: f64| Rotation3::from_axis_angle(&dir(*x), t) * turning(&u, x);
            let best = [x0, x1.normalize()]
                .iter()
                .flat_map(|x| (0..10_000).map(move |i| turned(x, TAU * i as f64 / 10_000.0)))
                .map(|r| worst(&dead, &r))
                .fold(f64::INFINITY, f64::min);
            assert!(delta <= best + 1e-9, "seed {seed}: {delta} against {best}");
            // Where v reaches its cone from a meeting point, nothing is proven.
            let at = angle_between(&(turned(&x0, 1.0) * v), &f[2]);
            let held = [dead[0].clone(), dead[1].clone(), tagged(v, f[2], at)];
            assert!(!proves_miss_unless(&held, 1e-9, || true), "seed {seed}");
            proven += 1;
        }
        assert!(proven >= 5, "{proven} sets built");
    }

    #[test]
    fn two_angles_between_the_same_vectors_miss_by_half_their_difference() {
        let (u, v) = (Vector3::x(), Vector3::y());
        let rot = [tagged(u, v, 0.4), tagged(u, v, 0.7)];
        assert!((miss_bound(&rot) - 0.15).abs() < 1e-15);
    }

    /// A residual's chord is `2 sin(|θ − α|/2)` (at most the angle, to
    /// rounding near 0 and π as well), on random and on nearly parallel
    /// and opposite vectors.
    #[test]
    fn a_residual_s_chord_is_twice_the_sine_of_its_half_angle() {
        use rand::{Rng, SeedableRng};
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let unit = |g: &mut rand_chacha::ChaCha8Rng| {
            Vector3::new(
                g.gen_range(-1.0..1.0),
                g.gen_range(-1.0..1.0),
                g.gen_range(-1.0..1.0),
            )
            .normalize()
        };
        for k in 0..4000 {
            let v = unit(&mut g);
            let m = match k % 3 {
                0 => unit(&mut g),
                // Within 1e-9 … 1e-3 rad of ±v.
                _ => {
                    let off = unit(&mut g) * 10f64.powf(g.gen_range(-9.0..-3.0));
                    let sign = if k % 3 == 1 { 1.0 } else { -1.0 };
                    (v * sign + off).normalize()
                }
            };
            let alpha = match k % 4 {
                0 => 0.0,
                1 => PI,
                _ => g.gen_range(0.0..PI),
            };
            let theta = angle_between(&m, &v);
            let chord = residual_chord(&m, &v, (0.5 * alpha).sin_cos());
            let expected = 2.0 * (0.5 * (theta - alpha).abs()).sin();
            assert!((chord - expected).abs() < 1e-15, "{chord:e} {expected:e}");
            assert!(chord <= (theta - alpha).abs() + 1e-15);
        }
    }
}
