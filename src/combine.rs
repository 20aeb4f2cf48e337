//! Constraint combination (paper §2.2): pairwise rewriting rules on the
//! fundamental constraints of one branch.
//!
//! Translational pairs are tested first, to make implicit rotational
//! constraints explicit; then rotational pairs. Each rule yields one of: no
//! change, a redundancy (one constraint removed), an incompatibility (the
//! branch dies, naming the input constraints involved), a substitution by
//! more specific constraints (which go through combination again), or
//! several alternatives (the branch splits).
//!
//! Every substitution removes at least one translational constraint, so the
//! translational round terminates; it is also bounded by
//! [`MAX_COMBINATION_ROUNDS`].

use arrayvec::ArrayVec;
use nalgebra::{Point3, Unit, Vector3};
use smallvec::SmallVec;
use std::f64::consts::{FRAC_PI_2, PI};

use crate::fundamental::{Rotational, Sources, Tagged, Translational};
use crate::geometry::{Dir, Line, Plane};
use crate::tol::{ANGULAR_EPS, LINEAR_EPS};

/// Upper bound on rewriting steps in one branch (a safety net: every step
/// removes a translational constraint, so a branch with n of them needs at
/// most n steps).
pub const MAX_COMBINATION_ROUNDS: usize = 10_000;

/// How a solution was found: the rewriting rules applied in its branch
/// (their names) and the stage notes, for the report.
pub type Notes = SmallVec<[&'static str; 4]>;

/// The fundamental constraints of one branch (stored inline while small:
/// a branch is built and rewritten without heap allocation).
#[derive(Debug, Clone, Default)]
pub struct Branch {
    /// Translational constraints.
    pub trans: SmallVec<[Tagged<Translational>; 4]>,
    /// Rotational constraints.
    pub rot: SmallVec<[Tagged<Rotational>; 4]>,
    /// Input constraints found redundant (removed) in this branch.
    pub redundant: SmallVec<[usize; 4]>,
    /// How the rewriting went, for the report.
    pub log: Notes,
}

impl Branch {
    /// Empties the branch, keeping its storage.
    pub fn clear(&mut self) {
        self.trans.clear();
        self.rot.clear();
        self.redundant.clear();
        self.log.clear();
    }
}

/// The outcome of one pairwise rule.
#[allow(clippy::large_enum_variant)] // returned by value, without allocation, on the hot path
enum Rule {
    /// Nothing to rewrite.
    None,
    /// Drop the constraint at this position (0: first, 1: second).
    Redundant(usize, &'static str),
    /// No solution.
    Incompatible(String),
    /// Replace both (or one) by new constraints; each alternative is a
    /// branch.
    Substitute {
        /// Which of the pair to remove (true = remove).
        remove: [bool; 2],
        /// Alternatives: translational and rotational additions.
        alts: Additions,
        /// The rule's name.
        why: &'static str,
    },
}

/// One alternative of a substitution: every rule adds one translational or
/// one rotational constraint.
#[derive(Debug, Clone, Copy)]
enum Addition {
    Trans(Translational),
    Rot(Rotational),
}

/// The alternatives of a substitution (at most two: a sense or an angle
/// and its supplement).
type Additions = ArrayVec<Addition, 2>;

/// Up to two rotational constraints.
type Rots = ArrayVec<Rotational, 2>;

/// Both constraints of the pair replaced by one translational constraint.
fn replace_both(t: Translational, why: &'static str) -> Rule {
    Rule::Substitute {
        remove: [true, true],
        alts: Additions::from_iter([Addition::Trans(t)]),
        why,
    }
}

/// The second constraint of the pair replaced by rotational alternatives.
fn implied(rots: impl IntoIterator<Item = Rotational>, why: &'static str) -> Rule {
    Rule::Substitute {
        remove: [false, true],
        alts: rots.into_iter().map(Addition::Rot).collect(),
        why,
    }
}

fn same_point(a: &Point3<f64>, b: &Point3<f64>) -> bool {
    (a - b).norm() < LINEAR_EPS
}

fn parallel(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
    a.cross(b).norm() < ANGULAR_EPS
}

fn dir(v: Vector3<f64>) -> Dir {
    Unit::new_normalize(v)
}

/// `a(u, v, acos(c))` for a cosine that may fall slightly outside [−1, 1].
fn angle_from_cos(u: Dir, v: Dir, c: f64) -> Option<Rotational> {
    if c.abs() > 1.0 + ANGULAR_EPS {
        None
    } else {
        Some(Rotational::new(u, v, c.clamp(-1.0, 1.0).acos()))
    }
}

/// `a(u, v, θ)` where `sin θ = s` (θ and π − θ: two alternatives unless θ = π/2).
fn angles_from_sin(u: Dir, v: Dir, s: f64) -> Option<Rots> {
    if s > 1.0 + ANGULAR_EPS {
        return None;
    }
    let th = s.clamp(0.0, 1.0).asin();
    if (th - FRAC_PI_2).abs() < ANGULAR_EPS {
        Some(Rots::from_iter([Rotational::new(u, v, FRAC_PI_2)]))
    } else {
        Some(Rots::from_iter([
            Rotational::new(u, v, th),
            Rotational::new(u, v, PI - th),
        ]))
    }
}

fn mobile_point(t: &Translational) -> Option<Point3<f64>> {
    match t {
        Translational::PointPoint { pm, .. }
        | Translational::PointLine { pm, .. }
        | Translational::PointPlane { pm, .. } => Some(*pm),
        _ => None,
    }
}

/// Residual of `t` when its mobile point `p` is pinned at world point `a`
/// (only for constraints that have a mobile point).
fn pinned_residual(t: &Translational, a: &Point3<f64>) -> f64 {
    match t {
        Translational::PointPoint { pf, r, .. } => ((a - pf).norm() - r).abs(),
        Translational::PointLine { lf, r, .. } => (lf.distance_to(a) - r).abs(),
        Translational::PointPlane { pf, .. } => pf.signed_distance(a).abs(),
        _ => f64::INFINITY,
    }
}

fn line_line_intersection(a: &Line, b: &Line) -> Option<Point3<f64>> {
    let n = a.dir.cross(&b.dir);
    let w = b.point - a.point;
    if n.norm() < ANGULAR_EPS {
        return None;
    }
    // Closest points; intersect when their distance is zero.
    let s = w.cross(&b.dir).dot(&n) / n.norm_squared();
    let u = w.cross(&a.dir).dot(&n) / n.norm_squared();
    let pa = a.point + a.dir.into_inner() * s;
    let pb = b.point + b.dir.into_inner() * u;
    same_point(&pa, &pb).then_some(pa)
}

fn plane_plane_line(a: &Plane, b: &Plane) -> Option<Line> {
    let d = a.normal.cross(&b.normal);
    if d.norm() < ANGULAR_EPS {
        return None;
    }
    let da = a.normal.dot(&a.point.coords);
    let db = b.normal.dot(&b.point.coords);
    // Point on both planes: solve in the span of the two normals.
    let (n1, n2) = (a.normal.into_inner(), b.normal.into_inner());
    let c = n1.dot(&n2);
    let det = 1.0 - c * c;
    let k1 = (da - db * c) / det;
    let k2 = (db - da * c) / det;
    Some(Line {
        point: Point3::from(n1 * k1 + n2 * k2),
        dir: dir(d),
    })
}

fn line_plane_point(l: &Line, p: &Plane) -> Option<Point3<f64>> {
    let dn = l.dir.dot(&p.normal);
    if dn.abs() < ANGULAR_EPS {
        return None;
    }
    let s = -p.signed_distance(&l.point) / dn;
    Some(l.point + l.dir.into_inner() * s)
}

/// Rules for two constraints on the same mobile point.
fn same_point_rule(a: &Translational, b: &Translational) -> Rule {
    use Translational::*;
    match (a, b) {
        (PointPoint { pf, r, .. }, other) if *r < LINEAR_EPS => {
            if pinned_residual(other, pf) < LINEAR_EPS {
                Rule::Redundant(1, "mobile point pinned: the other constraint holds there")
            } else {
                Rule::Incompatible(
                    "a mobile point is pinned where another constraint on it fails".into(),
                )
            }
        }
        (PointPlane { pm, pf: s }, PointPlane { pf: p, .. }) => match plane_plane_line(s, p) {
            Some(l) => replace_both(
                PointLine {
                    pm: *pm,
                    lf: l,
                    r: 0.0,
                },
                "one point on two planes: on their line",
            ),
            None if s.signed_distance(&p.point).abs() < LINEAR_EPS => {
                Rule::Redundant(1, "one point on the same plane twice")
            }
            None => Rule::Incompatible("one mobile point on two parallel planes".into()),
        },
        (PointLine { pm, lf, r }, PointPlane { pf, .. }) if *r < LINEAR_EPS => {
            match line_plane_point(lf, pf) {
                Some(x) => replace_both(
                    PointPoint {
                        pm: *pm,
                        pf: x,
                        r: 0.0,
                    },
                    "one point on a line and a plane: at their intersection",
                ),
                None if pf.signed_distance(&lf.point).abs() < LINEAR_EPS => {
                    Rule::Redundant(1, "point on a line that lies in the plane")
                }
                None => Rule::Incompatible(
                    "one mobile point on a line parallel to a plane it is not in".into(),
                ),
            }
        }
        (PointLine { pm, lf: l1, r: r1 }, PointLine { lf: l2, r: r2, .. })
            if *r1 < LINEAR_EPS && *r2 < LINEAR_EPS =>
        {
            if parallel(&l1.dir, &l2.dir) {
                if l1.distance_to(&l2.point) < LINEAR_EPS {
                    Rule::Redundant(1, "one point on the same line twice")
                } else {
                    Rule::Incompatible("one mobile point on two parallel lines".into())
                }
            } else {
                match line_line_intersection(l1, l2) {
                    Some(x) => replace_both(
                        PointPoint {
                            pm: *pm,
                            pf: x,
                            r: 0.0,
                        },
                        "one point on two lines: at their intersection",
                    ),
                    None => Rule::Incompatible("one mobile point on two skew lines".into()),
                }
            }
        }
        _ => Rule::None,
    }
}

/// Rules for a mobile point `p` pinned at a fixed point `a` against a
/// constraint `b` on another mobile element: `b` becomes a constraint on
/// the rotated vector from `p`.
fn pinned_rule(p: &Point3<f64>, a: &Point3<f64>, b: &Translational) -> Rule {
    use Translational::*;
    let sub = |alts, why| implied(alts, why);
    let incompatible = |why: &str| Rule::Incompatible(why.to_string());
    match b {
        PointPoint { pm: q, pf: bf, r } => {
            let (v, w) = (q - p, bf - a);
            let (dm, df) = (v.norm(), w.norm());
            if df < LINEAR_EPS {
                return if (dm - r).abs() < LINEAR_EPS {
                    Rule::Redundant(1, "distance already fixed by the pinned point")
                } else {
                    incompatible("pinned point: distance to the other fixed point cannot match")
                };
            }
            if *r < LINEAR_EPS {
                return if (dm - df).abs() < LINEAR_EPS {
                    sub(
                        Rots::from_iter([Rotational::new(dir(v), dir(w), 0.0)]),
                        "two pinned points: the segments coincide",
                    )
                } else {
                    incompatible("two point coincidences between segments of different lengths")
                };
            }
            let c = (dm * dm + df * df - r * r) / (2.0 * dm * df);
            match angle_from_cos(dir(v), dir(w), c) {
                Some(rc) => sub(
                    Rots::from_iter([rc]),
                    "pinned point + point distance: implicit angle",
                ),
                None => incompatible("pinned point: segment lengths cannot match"),
            }
        }
        PointPlane { pm: q, pf } => {
            let v = q - p;
            let h = -pf.signed_distance(a);
            match angle_from_cos(dir(v), pf.normal, h / v.norm()) {
                Some(rc) => sub(
                    Rots::from_iter([rc]),
                    "pinned point + point on plane: implicit angle",
                ),
                None => incompatible("pinned point too far from the plane"),
            }
        }
        PointLine { pm: q, lf, r } if lf.distance_to(a) < LINEAR_EPS => {
            let v = q - p;
            match angles_from_sin(dir(v), lf.dir, r / v.norm()) {
                Some(alts) => sub(alts, "pinned point on a line + point–line distance"),
                None => incompatible("pinned point: distance to its line cannot be reached"),
            }
        }
        LinePoint { lm, pf, r } if lm.distance_to(p) < LINEAR_EPS => {
            let w = pf - a;
            if w.norm() < LINEAR_EPS {
                return if *r < LINEAR_EPS {
                    Rule::Redundant(1, "line through the pinned point contains it")
                } else {
                    incompatible("line through the pinned point cannot keep a distance to it")
                };
            }
            match angles_from_sin(lm.dir, dir(w), r / w.norm()) {
                Some(alts) => sub(alts, "line through pinned point + line–point distance"),
                None => incompatible("line through the pinned point cannot reach the distance"),
            }
        }
        PlanePoint { pm, pf } => {
            let w = pf - a;
            let h = (pm.point - p).dot(&pm.normal);
            if w.norm() < LINEAR_EPS {
                return if h.abs() < LINEAR_EPS {
                    Rule::Redundant(1, "mobile plane through the pinned point")
                } else {
                    incompatible("mobile plane misses the pinned point")
                };
            }
            match angle_from_cos(pm.normal, dir(w), h / w.norm()) {
                Some(rc) => sub(
                    Rots::from_iter([rc]),
                    "pinned point + plane through point: implicit angle",
                ),
                None => incompatible("mobile plane cannot reach the fixed point"),
            }
        }
        _ => Rule::None,
    }
}

/// Rules between constraints on different mobile elements.
fn pair_rule(a: &Translational, b: &Translational) -> Rule {
    use Translational::*;
    match (a, b) {
        // The paper's worked case: two points on parallel planes.
        (PointPlane { pm: p, pf: s }, PointPlane { pm: q, pf: pl }) => {
            if !parallel(&s.normal, &pl.normal) {
                return Rule::None;
            }
            let n = s.normal;
            let df = s.signed_distance(&pl.point);
            let v = q - p;
            let dm = v.norm();
            match angle_from_cos(dir(v), n, df / dm) {
                Some(rc) => implied(
                    [rc],
                    "two points on parallel planes: implicit angle acos(df/dm)",
                ),
                None => Rule::Incompatible(format!(
                    "points {dm} m apart cannot lie on parallel planes {} m apart",
                    df.abs()
                )),
            }
        }
        // Dual: two fixed points on parallel mobile planes.
        (PlanePoint { pm: s, pf: a }, PlanePoint { pm: pl, pf: b })
            if parallel(&s.normal, &pl.normal) =>
        {
            let n = s.normal;
            let dm = s.signed_distance(&pl.point);
            let w = b - a;
            let df = w.norm();
            if df < LINEAR_EPS {
                return if dm.abs() < LINEAR_EPS {
                    Rule::Redundant(1, "the same fixed point on the same mobile plane twice")
                } else {
                    Rule::Incompatible("one fixed point on two parallel mobile planes".into())
                };
            }
            match angle_from_cos(n, dir(w), dm / df) {
                Some(rc) => implied(
                    [rc],
                    "two fixed points on parallel mobile planes: implicit angle",
                ),
                None => Rule::Incompatible(format!(
                    "fixed points {df} m apart cannot lie on mobile planes {} m apart",
                    dm.abs()
                )),
            }
        }
        // Two fixed points on one mobile line.
        (
            LinePoint {
                lm: l1,
                pf: a,
                r: r1,
            },
            LinePoint {
                lm: l2,
                pf: b,
                r: r2,
            },
        ) if *r1 < LINEAR_EPS
            && *r2 < LINEAR_EPS
            && parallel(&l1.dir, &l2.dir)
            && l1.distance_to(&l2.point) < LINEAR_EPS =>
        {
            let w = b - a;
            if w.norm() < LINEAR_EPS {
                return Rule::Redundant(1, "the same fixed point on the same mobile line twice");
            }
            let u = dir(w);
            implied(
                [
                    Rotational::new(l1.dir, u, 0.0),
                    Rotational::new(l1.dir, -u, 0.0),
                ],
                "two fixed points on one mobile line: the line is along them",
            )
        }
        // Two mobile points on one fixed line.
        (
            PointLine {
                pm: p,
                lf: l1,
                r: r1,
            },
            PointLine {
                pm: q,
                lf: l2,
                r: r2,
            },
        ) if *r1 < LINEAR_EPS
            && *r2 < LINEAR_EPS
            && parallel(&l1.dir, &l2.dir)
            && l1.distance_to(&l2.point) < LINEAR_EPS =>
        {
            let u = dir(q - p);
            implied(
                [
                    Rotational::new(u, l1.dir, 0.0),
                    Rotational::new(u, -l1.dir, 0.0),
                ],
                "two mobile points on one fixed line: their segment is along it",
            )
        }
        // A point on a line parallel to a plane, another point on the plane.
        (PointLine { pm: p, lf, r }, PointPlane { pm: q, pf })
            if *r < LINEAR_EPS && lf.dir.dot(&pf.normal).abs() < ANGULAR_EPS =>
        {
            let h = pf.signed_distance(&lf.point);
            let v = q - p;
            match angle_from_cos(dir(v), pf.normal, -h / v.norm()) {
                Some(rc) => implied(
                    [rc],
                    "point on a line parallel to a plane + point on the plane",
                ),
                None => Rule::Incompatible("points too close for line and plane apart".into()),
            }
        }
        _ => Rule::None,
    }
}

fn rule(a: &Translational, b: &Translational) -> Rule {
    match (mobile_point(a), mobile_point(b)) {
        (Some(p), Some(q)) if same_point(&p, &q) => {
            let r = same_point_rule(a, b);
            if !matches!(r, Rule::None) {
                return r;
            }
            return flip(same_point_rule(b, a));
        }
        _ => {}
    }
    if let (Translational::PointPoint { pm, pf, r }, _) = (a, b) {
        if *r < LINEAR_EPS {
            let x = pinned_rule(pm, pf, b);
            if !matches!(x, Rule::None) {
                return x;
            }
        }
    }
    if let (_, Translational::PointPoint { pm, pf, r }) = (a, b) {
        if *r < LINEAR_EPS {
            let x = flip(pinned_rule(pm, pf, a));
            if !matches!(x, Rule::None) {
                return x;
            }
        }
    }
    let x = pair_rule(a, b);
    if !matches!(x, Rule::None) {
        return x;
    }
    flip(pair_rule(b, a))
}

fn flip(r: Rule) -> Rule {
    match r {
        Rule::Redundant(i, w) => Rule::Redundant(1 - i, w),
        Rule::Substitute { remove, alts, why } => Rule::Substitute {
            remove: [remove[1], remove[0]],
            alts,
            why,
        },
        other => other,
    }
}

/// What combination concluded about a branch it rewrote in place.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// The branch survived, reduced.
    Alive,
    /// The rewriting did not finish within [`MAX_COMBINATION_ROUNDS`].
    Undecided {
        /// Input constraints of the branch.
        constraints: Sources,
    },
    /// The branch has no solution.
    Incompatible {
        /// Input constraints in conflict.
        conflict: Sources,
        /// Why.
        reason: String,
    },
}

/// Combines the translational constraints of `b` in place (and then checks
/// rotational pairs). A substitution with several alternatives continues
/// with the first in `b` and pushes a copy for each other onto `split`,
/// for the caller to combine in turn.
pub fn combine_in_place(b: &mut Branch, split: &mut Vec<Branch>) -> Outcome {
    let mut steps = 0usize;
    loop {
        steps += 1;
        if steps > MAX_COMBINATION_ROUNDS {
            return Outcome::Undecided {
                constraints: all_sources(b),
            };
        }
        let mut applied = false;
        'pairs: for i in 0..b.trans.len() {
            for j in i + 1..b.trans.len() {
                let r = rule(&b.trans[i].c, &b.trans[j].c);
                let src = b.trans[i].src.union(&b.trans[j].src);
                match r {
                    Rule::None => continue,
                    Rule::Redundant(k, why) => {
                        let idx = if k == 0 { i } else { j };
                        let removed = b.trans.remove(idx);
                        b.redundant.extend(removed.src.iter());
                        b.log.push(why);
                    }
                    Rule::Incompatible(reason) => {
                        return Outcome::Incompatible {
                            conflict: src,
                            reason,
                        };
                    }
                    Rule::Substitute { remove, alts, why } => {
                        if remove[1] {
                            b.trans.remove(j);
                        }
                        if remove[0] {
                            b.trans.remove(i);
                        }
                        b.log.push(why);
                        // The first alternative continues in `b`; the others
                        // are copies of it before the addition.
                        for add in alts.iter().skip(1) {
                            let mut nb = b.clone();
                            push_addition(&mut nb, add, &src);
                            split.push(nb);
                        }
                        if let Some(add) = alts.first() {
                            push_addition(b, add, &src);
                        }
                    }
                }
                applied = true;
                break 'pairs;
            }
        }
        if !applied {
            break;
        }
    }
    match combine_rotational(b) {
        Ok(()) => Outcome::Alive,
        Err((conflict, reason)) => Outcome::Incompatible { conflict, reason },
    }
}

/// Combines `start` in place, then every branch split off from it, and
/// hands each to `conclude` with what combination concluded about it.
pub fn combine(
    start: &mut Branch,
    split: &mut Vec<Branch>,
    mut conclude: impl FnMut(Outcome, &Branch),
) {
    let outcome = combine_in_place(start, split);
    conclude(outcome, start);
    while let Some(mut b) = split.pop() {
        let outcome = combine_in_place(&mut b, split);
        conclude(outcome, &b);
    }
}

fn push_addition(b: &mut Branch, add: &Addition, src: &Sources) {
    match *add {
        Addition::Trans(c) => b.trans.push(Tagged { c, src: *src }),
        Addition::Rot(c) => b.rot.push(Tagged { c, src: *src }),
    }
}

fn all_sources(b: &Branch) -> Sources {
    let mut s = Sources::default();
    for t in &b.trans {
        s = s.union(&t.src);
    }
    for r in &b.rot {
        s = s.union(&r.src);
    }
    s
}

/// Rotational pairs on the same (or opposite) pair of vectors: equal angles
/// are redundant, different ones incompatible.
fn combine_rotational(b: &mut Branch) -> Result<(), (Sources, String)> {
    let mut i = 0;
    while i < b.rot.len() {
        let mut j = i + 1;
        while j < b.rot.len() {
            let (x, y) = (b.rot[i].c, b.rot[j].c);
            let same_pair = parallel(&x.um, &y.um) && parallel(&x.uf, &y.uf);
            if same_pair {
                // y's angle expressed on x's vectors.
                let flips = (x.um.dot(&y.um) < 0.0) != (x.uf.dot(&y.uf) < 0.0);
                let ay = if flips { PI - y.alpha } else { y.alpha };
                if (ay - x.alpha).abs() < ANGULAR_EPS {
                    let r = b.rot.remove(j);
                    b.redundant.extend(r.src.iter());
                    b.log
                        .push("redundant: the same angle between the same vectors");
                    continue;
                }
                return Err((
                    b.rot[i].src.union(&b.rot[j].src),
                    "two different angles between the same pair of vectors".into(),
                ));
            }
            j += 1;
        }
        i += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    //! The paper's rules (§2.2) with their expected outcomes.
    use super::*;

    fn pp(p: [f64; 3], n: [f64; 3]) -> Plane {
        Plane::new(Point3::from(p), Vector3::from(n)).unwrap()
    }

    fn point_plane(pm: [f64; 3], pf: Plane, src: usize) -> Tagged<Translational> {
        Tagged {
            c: Translational::PointPlane {
                pm: Point3::from(pm),
                pf,
            },
            src: Sources::one(src),
        }
    }

    fn run(trans: Vec<Tagged<Translational>>) -> Vec<(Outcome, Branch)> {
        let mut out = Vec::new();
        let mut start = Branch {
            trans: trans.into(),
            ..Branch::default()
        };
        combine(&mut start, &mut Vec::new(), |o, b| out.push((o, b.clone())));
        out
    }

    fn alive(v: &[(Outcome, Branch)]) -> &Branch {
        match v {
            [(Outcome::Alive, b)] => b,
            other => panic!("expected one live branch, got {other:?}"),
        }
    }

    const SIGMA: [f64; 3] = [0.0, 0.0, 1.0];

    #[test]
    fn parallel_planes_closer_points_than_planes_are_incompatible() {
        // dm = 0.1 < df = 0.3.
        let out = run(vec![
            point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
            point_plane([0.1, 0.0, 0.0], pp([0.0, 0.0, 0.3], SIGMA), 1),
        ]);
        match &out[..] {
            [(Outcome::Incompatible { conflict, .. }, _)] => {
                assert_eq!(conflict.indices(), vec![0, 1])
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn parallel_planes_give_implicit_angle_acos_df_over_dm() {
        // dm = 0.5 ≥ df = 0.3 > 0: a(u_PQ, n_Σ→Π, acos(0.6)).
        let out = run(vec![
            point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
            point_plane([0.5, 0.0, 0.0], pp([0.0, 0.0, 0.3], [0.0, 0.0, -1.0]), 1),
        ]);
        let b = alive(&out);
        assert_eq!(b.trans.len(), 1);
        assert_eq!(b.rot.len(), 1);
        let r = b.rot[0].c;
        assert!((r.um.into_inner() - Vector3::x()).norm() < 1e-12);
        assert!((r.uf.into_inner() - Vector3::z()).norm() < 1e-12);
        assert!((r.alpha - 0.6f64.acos()).abs() < 1e-12);
    }

    #[test]
    fn same_plane_distinct_points_give_a_right_angle() {
        // dm > df = 0: a(u_PQ, nΣ, π/2).
        let out = run(vec![
            point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
            point_plane([0.0, 0.2, 0.0], pp([1.0, 1.0, 0.0], SIGMA), 1),
        ]);
        let b = alive(&out);
        assert!((b.rot[0].c.alpha - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn same_point_same_plane_is_redundant() {
        // dm = df = 0.
        let out = run(vec![
            point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
            point_plane([0.0; 3], pp([2.0, 0.0, 0.0], SIGMA), 1),
        ]);
        let b = alive(&out);
        assert_eq!(b.trans.len(), 1);
        assert!(b.rot.is_empty());
        assert_eq!(&b.redundant[..], &[1]);
    }

    #[test]
    fn one_point_on_two_crossing_planes_is_on_their_line() {
        // Σ ∦ Π, dm = 0: substitution by d(Pm, Lf, 0).
        let out = run(vec![
            point_plane([0.1, 0.0, 0.0], pp([0.0; 3], SIGMA), 0),
            point_plane([0.1, 0.0, 0.0], pp([0.0, 0.5, 0.0], [0.0, 1.0, 0.0]), 1),
        ]);
        let b = alive(&out);
        match b.trans[..] {
            [Tagged {
                c: Translational::PointLine { lf, r, .. },
                ref src,
            }] => {
                assert_eq!(r, 0.0);
                assert!(lf.dir.cross(&Vector3::x()).norm() < 1e-12);
                assert!(lf.distance_to(&Point3::new(7.0, 0.5, 0.0)) < 1e-12);
                assert_eq!(src.indices(), vec![0, 1]);
            }
            ref other => panic!("{other:?}"),
        }
    }

    #[test]
    fn distinct_points_on_crossing_planes_give_nothing_new() {
        // Σ ∦ Π, dm ≠ 0.
        let out = run(vec![
            point_plane([0.0; 3], pp([0.0; 3], SIGMA), 0),
            point_plane([0.3, 0.0, 0.0], pp([0.0; 3], [0.0, 1.0, 0.0]), 1),
        ]);
        let b = alive(&out);
        assert_eq!(b.trans.len(), 2);
        assert!(b.rot.is_empty());
    }

    fn point_point(pm: [f64; 3], pf: [f64; 3], r: f64, src: usize) -> Tagged<Translational> {
        Tagged {
            c: Translational::PointPoint {
                pm: Point3::from(pm),
                pf: Point3::from(pf),
                r,
            },
            src: Sources::one(src),
        }
    }

    #[test]
    fn two_point_coincidences_with_mismatched_lengths_are_incompatible() {
        let out = run(vec![
            point_point([0.0; 3], [0.0; 3], 0.0, 0),
            point_point([0.1, 0.0, 0.0], [0.2, 0.0, 0.0], 0.0, 1),
        ]);
        match &out[..] {
            [(Outcome::Incompatible { conflict, .. }, _)] => {
                assert_eq!(conflict.indices(), vec![0, 1])
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn two_point_coincidences_with_equal_lengths_align_the_segments() {
        let out = run(vec![
            point_point([0.0; 3], [1.0, 1.0, 1.0], 0.0, 0),
            point_point([0.1, 0.0, 0.0], [1.0, 1.1, 1.0], 0.0, 1),
        ]);
        let b = alive(&out);
        assert!(b.rot[0].c.is_parallel());
        assert!((b.rot[0].c.uf.into_inner() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn pinned_point_and_point_distance_give_the_law_of_cosines_angle() {
        // |PQ| = 0.3, |AB| = 0.4, d(Q, B) = 0.5: right angle.
        let out = run(vec![
            point_point([0.0; 3], [0.0; 3], 0.0, 0),
            point_point([0.3, 0.0, 0.0], [0.0, 0.4, 0.0], 0.5, 1),
        ]);
        let b = alive(&out);
        assert!((b.rot[0].c.alpha - FRAC_PI_2).abs() < 1e-12);
    }
}
