//! The pairwise rewriting rules on translational constraints (paper §2.2),
//! each a function named after its geometric case.
//!
//! [`rule`] tries them in a fixed precedence, each in both orders:
//! 1. two constraints on the *same mobile point* ([`same_point_rule`]):
//!    a pinned point against anything on it, one point on two planes, on a
//!    line and a plane, on two lines;
//! 2. a *pinned* mobile point against a constraint on another mobile element
//!    ([`pinned_rule`]): the other becomes a constraint on the rotated vector
//!    between them;
//! 3. constraints on *different* elements ([`pair_rule`]): the paper's two
//!    points on parallel planes, its dual, two points on one line, two
//!    points on two lines (rails) and its dual, a point on a line and one
//!    at a distance from it and its dual, …
//!
//! A rule returns no change, a redundancy, an incompatibility, or a
//! substitution. Every substitution removes a translational constraint;
//! the rails' adds a point on a plane for the point on a line it removes
//! (the termination argument of [`super`]).

use arrayvec::ArrayVec;
use nalgebra::{Point3, Unit, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

use crate::fundamental::{Locus, Rotational, Translational};
use crate::geometry::{Dir, Line, Plane};
use crate::tol::{ANGULAR_EPS, LINEAR_EPS};
use crate::translation::{intersect_into, Piece, Pieces, TransFail};

/// The outcome of one pairwise rule.
#[allow(clippy::large_enum_variant)] // returned by value, without allocation, on the hot path
pub(super) enum Rule {
    /// Nothing to rewrite.
    None,
    /// Drop the constraint at this position (0: first, 1: second).
    Redundant(usize, &'static str),
    /// No solution: why, and by how much (metres) the pair's own loci
    /// miss each other (0 when the rule does not measure it).
    Incompatible {
        /// Why.
        reason: String,
        /// How far apart the loci the pair allows are (metres).
        miss: f64,
    },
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
/// one rotational constraint, or (two points on two lines) both.
#[derive(Debug, Clone, Copy)]
pub(super) enum Addition {
    Trans(Translational),
    Rot(Rotational),
    /// Both: a constraint on a line that becomes one on a plane through
    /// it once a rotational constraint holds.
    Both(Translational, Rotational),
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

pub(super) fn same_point(a: &Point3<f64>, b: &Point3<f64>) -> bool {
    (a - b).norm() < LINEAR_EPS
}

pub(super) fn parallel(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
    a.cross(b).norm() < ANGULAR_EPS
}

fn dir(v: Vector3<f64>) -> Dir {
    Unit::new_normalize(v)
}

/// Cosines this near ±1 stand for the angle 0 or π: a cosine derived
/// from a ratio of lengths (a few dozen operations, each rounded) carries
/// up to about 1e-14 of rounding, which `acos` would turn into an angle
/// of up to 1.4e-7 rad (`acos(1 − δ) ≈ √(2δ)`), far above
/// [`ANGULAR_EPS`]: the same angle derived twice would then differ by
/// it. The lengths the cosine came from (`d·cos α`) move by `d·1e-13` at
/// most; the angle, by 4.5e-7 rad at most (inside the 1e-6 rad a pose is
/// told apart by).
const COS_ROUNDING: f64 = 1e-13;

/// `a(u, v, acos(c))` for a cosine that may fall slightly outside [−1, 1].
fn angle_from_cos(u: Dir, v: Dir, c: f64) -> Option<Rotational> {
    if c.abs() > 1.0 + ANGULAR_EPS {
        None
    } else if c.abs() > 1.0 - COS_ROUNDING {
        Some(Rotational::new(u, v, if c > 0.0 { 0.0 } else { PI }))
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

/// An incompatibility whose loci miss by `miss` metres.
fn incompatible(reason: impl Into<String>, miss: f64) -> Rule {
    Rule::Incompatible {
        reason: reason.into(),
        miss,
    }
}

/// The mobile point a translational constraint acts on, if it acts on one.
pub(super) fn mobile_point(t: &Translational) -> Option<Point3<f64>> {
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

/// The distance between two lines that are not parallel.
fn skew_distance(a: &Line, b: &Line) -> f64 {
    let n = a.dir.cross(&b.dir);
    (b.point - a.point).dot(&n).abs() / n.norm()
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
            let miss = pinned_residual(other, pf);
            if miss < LINEAR_EPS {
                Rule::Redundant(1, "mobile point pinned: the other constraint holds there")
            } else {
                incompatible(
                    "a mobile point is pinned where another constraint on it fails",
                    miss,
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
            None => incompatible(
                "one mobile point on two parallel planes",
                s.signed_distance(&p.point).abs(),
            ),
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
                None => incompatible(
                    "one mobile point on a line parallel to a plane it is not in",
                    pf.signed_distance(&lf.point).abs(),
                ),
            }
        }
        (PointLine { pm, lf: l1, r: r1 }, PointLine { lf: l2, r: r2, .. })
            if *r1 < LINEAR_EPS && *r2 < LINEAR_EPS =>
        {
            if parallel(&l1.dir, &l2.dir) {
                let apart = l1.distance_to(&l2.point);
                if apart < LINEAR_EPS {
                    Rule::Redundant(1, "one point on the same line twice")
                } else {
                    incompatible("one mobile point on two parallel lines", apart)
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
                    None => {
                        incompatible("one mobile point on two skew lines", skew_distance(l1, l2))
                    }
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
    match b {
        PointPoint { pm: q, pf: bf, r } => pinned_and_point_distance(p, a, q, bf, *r),
        PointPlane { pm: q, pf } => {
            let v = q - p;
            let h = -pf.signed_distance(a);
            match angle_from_cos(dir(v), pf.normal, h / v.norm()) {
                Some(rc) => sub(
                    Rots::from_iter([rc]),
                    "pinned point + point on plane: implicit angle",
                ),
                None => incompatible("pinned point too far from the plane", h.abs() - v.norm()),
            }
        }
        PointLine { pm: q, lf, r } if lf.distance_to(a) < LINEAR_EPS => {
            let v = q - p;
            match angles_from_sin(dir(v), lf.dir, r / v.norm()) {
                Some(alts) => sub(alts, "pinned point on a line + point–line distance"),
                None => incompatible(
                    "pinned point: distance to its line cannot be reached",
                    r - v.norm(),
                ),
            }
        }
        LinePoint { lm, pf, r } if lm.distance_to(p) < LINEAR_EPS => {
            let w = pf - a;
            if w.norm() < LINEAR_EPS {
                return if *r < LINEAR_EPS {
                    Rule::Redundant(1, "line through the pinned point contains it")
                } else {
                    incompatible(
                        "line through the pinned point cannot keep a distance to it",
                        *r,
                    )
                };
            }
            match angles_from_sin(lm.dir, dir(w), r / w.norm()) {
                Some(alts) => sub(alts, "line through pinned point + line–point distance"),
                None => incompatible(
                    "line through the pinned point cannot reach the distance",
                    r - w.norm(),
                ),
            }
        }
        LinePoint { lm, pf, r } if *r < LINEAR_EPS => {
            fixed_point_on_a_mobile_line_off_the_pin(p, a, lm, pf)
        }
        PlanePoint { pm, pf } => {
            let w = pf - a;
            let h = (pm.point - p).dot(&pm.normal);
            if w.norm() < LINEAR_EPS {
                return if h.abs() < LINEAR_EPS {
                    Rule::Redundant(1, "mobile plane through the pinned point")
                } else {
                    incompatible("mobile plane misses the pinned point", h.abs())
                };
            }
            match angle_from_cos(pm.normal, dir(w), h / w.norm()) {
                Some(rc) => sub(
                    Rots::from_iter([rc]),
                    "pinned point + plane through point: implicit angle",
                ),
                None => incompatible(
                    "mobile plane cannot reach the fixed point",
                    h.abs() - w.norm(),
                ),
            }
        }
        _ => Rule::None,
    }
}

/// A mobile point `p` pinned at `a`, a fixed point `f` on a mobile line
/// `lm` that misses `p`: the point of `lm` that sits at `f` is as far from
/// `p` as `f` is from `a`, so it is one of the (at most two) points where
/// the sphere about `p` of radius `|f − a|` meets `lm` (mobile frame), and
/// the rotation takes the vector from `p` to it onto `f − a`: one
/// parallelism per point, one branch each.
fn fixed_point_on_a_mobile_line_off_the_pin(
    p: &Point3<f64>,
    a: &Point3<f64>,
    lm: &Line,
    f: &Point3<f64>,
) -> Rule {
    let w = f - a;
    let off = lm.distance_to(p);
    let miss = || {
        incompatible("the mobile line cannot reach the fixed point: it misses the pinned point by more than the point is from the pin", off - w.norm())
    };
    if w.norm() < LINEAR_EPS {
        return miss();
    }
    let sphere = Locus::Sphere {
        c: p.coords,
        r: w.norm(),
    };
    let line = Locus::Line {
        p: lm.point.coords,
        d: lm.dir.into_inner(),
    };
    let mut at = Pieces::new();
    match intersect_into([sphere, line].into_iter(), &mut at) {
        Ok(()) => {
            let alts: Option<Rots> = at
                .iter()
                .map(|x| match x {
                    Piece::Point(x) => Some(Rotational::new(dir(x - p.coords), dir(w), 0.0)),
                    _ => None,
                })
                .collect();
            match alts {
                Some(alts) if !alts.is_empty() => implied(
                    alts,
                    "pinned point + fixed point on a mobile line off it: the line's point at the fixed point",
                ),
                _ => Rule::None,
            }
        }
        Err(TransFail::Empty | TransFail::Inconsistent { .. }) => miss(),
        Err(_) => Rule::None,
    }
}

/// A mobile point `p` pinned at `a`, another mobile point `q` at distance
/// `r` from fixed point `bf`: the law of cosines fixes the angle between
/// `pq` and `a bf` (two coincidences: the segments coincide).
fn pinned_and_point_distance(
    p: &Point3<f64>,
    a: &Point3<f64>,
    q: &Point3<f64>,
    bf: &Point3<f64>,
    r: f64,
) -> Rule {
    let (v, w) = (q - p, bf - a);
    let (dm, df) = (v.norm(), w.norm());
    if df < LINEAR_EPS {
        return if (dm - r).abs() < LINEAR_EPS {
            Rule::Redundant(1, "distance already fixed by the pinned point")
        } else {
            incompatible(
                "pinned point: distance to the other fixed point cannot match",
                (dm - r).abs(),
            )
        };
    }
    if r < LINEAR_EPS {
        return if (dm - df).abs() < LINEAR_EPS {
            implied(
                Rots::from_iter([Rotational::new(dir(v), dir(w), 0.0)]),
                "two pinned points: the segments coincide",
            )
        } else {
            incompatible(
                "two point coincidences between segments of different lengths",
                (dm - df).abs(),
            )
        };
    }
    let c = (dm * dm + df * df - r * r) / (2.0 * dm * df);
    match angle_from_cos(dir(v), dir(w), c) {
        Some(rc) => implied(
            Rots::from_iter([rc]),
            "pinned point + point distance: implicit angle",
        ),
        // The triangle inequality fails: by this much.
        None => incompatible(
            "pinned point: segment lengths cannot match",
            (r - dm - df).max((dm - df).abs() - r),
        ),
    }
}

/// A direction this near the parallelism's mobile vector (radians) is
/// the same vector, rounded, and an angle this small is a parallelism:
/// [`oriented`] then takes the world direction for exact. Over a lever of
/// 1e3 m the rewritten locus is then off by 1e-10 m at most; a direction
/// merely parallel within [`ANGULAR_EPS`] (1e-9 rad: 1e-7 m over 100 m)
/// is left to the loci that turn.
const SAME_DIRECTION: f64 = 1e-13;

/// A fixed point on a mobile plane (or at a distance from a mobile line)
/// whose normal (direction) the parallelism `rc` turns onto a known world
/// direction `N`: the same constraint as a mobile point `x` on a fixed
/// plane of normal `N` (at that distance from the fixed line through the
/// fixed point along `N`), a locus that no longer turns with the rotation.
/// Any mobile point will do for a plane (`N·R x = n·x` once `R n = N`),
/// any point of the line for a line: `x` when it is one (a point other
/// constraints already hold, so that the rules meet them on one point),
/// else the element's own point. `None` for any other pair.
pub(super) fn oriented(
    t: &Translational,
    rc: &Rotational,
    x: Option<Point3<f64>>,
) -> Option<Translational> {
    // A parallelism, not an angle below the tolerance (1.7e-10 rad
    // between two faces is 2.5e-8 m over 150 m).
    if rc.alpha.abs() >= SAME_DIRECTION {
        return None;
    }
    let world = |v: &Dir| {
        (v.cross(&rc.um).norm() < SAME_DIRECTION).then(|| {
            if v.dot(&rc.um) > 0.0 {
                rc.uf
            } else {
                -rc.uf
            }
        })
    };
    match *t {
        Translational::PlanePoint { pm, pf } => world(&pm.normal).map(|normal| {
            let x = x.unwrap_or(pm.point);
            let up = pm.normal.dot(&(x - pm.point));
            Translational::PointPlane {
                pm: x,
                pf: Plane {
                    point: pf + normal.into_inner() * up,
                    normal,
                },
            }
        }),
        Translational::LinePoint { lm, pf, r } => world(&lm.dir).map(|dir| {
            let x = x
                .filter(|x| lm.distance_to(x) < LINEAR_EPS)
                .unwrap_or(lm.point);
            Translational::PointLine {
                pm: x,
                lf: Line { point: pf, dir },
                r,
            }
        }),
        _ => None,
    }
}

/// Rules between constraints on different mobile elements.
fn pair_rule(a: &Translational, b: &Translational) -> Rule {
    use Translational::*;
    match (a, b) {
        (PointPlane { pm: p, pf: s }, PointPlane { pm: q, pf: pl })
            if parallel(&s.normal, &pl.normal) =>
        {
            two_points_on_parallel_planes(p, s, q, pl)
        }
        (PlanePoint { pm: s, pf: a }, PlanePoint { pm: pl, pf: b })
            if parallel(&s.normal, &pl.normal) =>
        {
            two_fixed_points_on_parallel_mobile_planes(s, a, pl, b)
        }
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
        ) => fixed_points_near_mobile_lines((l1, a, *r1), (l2, b, *r2)),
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
        ) => mobile_points_near_fixed_lines((p, l1, *r1), (q, l2, *r2)),
        (PointLine { pm: p, lf, r }, PointPlane { pm: q, pf })
            if *r < LINEAR_EPS && lf.dir.dot(&pf.normal).abs() < ANGULAR_EPS =>
        {
            point_on_line_parallel_to_plane_and_point_on_plane(p, lf, q, pf)
        }
        _ => Rule::None,
    }
}

/// Mobile points `p`, `q` at distances `r1`, `r2` from fixed lines `l1`,
/// `l2`, the first on its line: both on one line, the second at a
/// distance from it, or both on two lines (rails).
fn mobile_points_near_fixed_lines(
    (p, l1, r1): (&Point3<f64>, &Line, f64),
    (q, l2, r2): (&Point3<f64>, &Line, f64),
) -> Rule {
    if r1 >= LINEAR_EPS {
        return Rule::None;
    }
    match (same_line(l1, l2), r2 < LINEAR_EPS) {
        (true, true) => two_mobile_points_on_one_fixed_line(p, q, l1),
        (true, false) => mobile_point_on_a_fixed_line_and_one_at_a_distance(p, q, r2, l1),
        (false, true) => two_mobile_points_on_two_fixed_lines(p, l1, q, l2),
        (false, false) => Rule::None,
    }
}

/// The dual of [`mobile_points_near_fixed_lines`]: fixed points `a`, `b`
/// at distances `r1`, `r2` from mobile lines `l1`, `l2`, the first on its
/// line.
fn fixed_points_near_mobile_lines(
    (l1, a, r1): (&Line, &Point3<f64>, f64),
    (l2, b, r2): (&Line, &Point3<f64>, f64),
) -> Rule {
    if r1 >= LINEAR_EPS {
        return Rule::None;
    }
    match (same_line(l1, l2), r2 < LINEAR_EPS) {
        (true, true) => two_fixed_points_on_one_mobile_line(l1, a, b),
        (true, false) => fixed_point_on_a_mobile_line_and_one_at_a_distance(l1, a, b, r2),
        (false, true) => two_fixed_points_on_two_mobile_lines(l1, a, l2, b),
        (false, false) => Rule::None,
    }
}

/// Two lines that are the same line (parallel, one through a point of the
/// other).
fn same_line(l1: &Line, l2: &Line) -> bool {
    parallel(&l1.dir, &l2.dir) && l1.distance_to(&l2.point) < LINEAR_EPS
}

/// The paper's worked case: mobile points `p` on plane `s`, `q` on a
/// parallel plane `pl`. With dm = |pq| and df the planes' distance:
/// dm < df is incompatible, otherwise the implicit angle
/// `a(u_pq, n, acos(df/dm))` (a right angle on one plane).
fn two_points_on_parallel_planes(p: &Point3<f64>, s: &Plane, q: &Point3<f64>, pl: &Plane) -> Rule {
    let n = s.normal;
    let df = s.signed_distance(&pl.point);
    let v = q - p;
    let dm = v.norm();
    match angle_from_cos(dir(v), n, df / dm) {
        Some(rc) => implied(
            [rc],
            "two points on parallel planes: implicit angle acos(df/dm)",
        ),
        None => incompatible(
            format!(
                "points {dm} m apart cannot lie on parallel planes {} m apart",
                df.abs()
            ),
            df.abs() - dm,
        ),
    }
}

/// The dual of the worked case: fixed points `a` on mobile plane `s`, `b` on
/// a parallel mobile plane `pl`.
fn two_fixed_points_on_parallel_mobile_planes(
    s: &Plane,
    a: &Point3<f64>,
    pl: &Plane,
    b: &Point3<f64>,
) -> Rule {
    let n = s.normal;
    let dm = s.signed_distance(&pl.point);
    let w = b - a;
    let df = w.norm();
    if df < LINEAR_EPS {
        return if dm.abs() < LINEAR_EPS {
            Rule::Redundant(1, "the same fixed point on the same mobile plane twice")
        } else {
            incompatible("one fixed point on two parallel mobile planes", dm.abs())
        };
    }
    match angle_from_cos(n, dir(w), dm / df) {
        Some(rc) => implied(
            [rc],
            "two fixed points on parallel mobile planes: implicit angle",
        ),
        None => incompatible(
            format!(
                "fixed points {df} m apart cannot lie on mobile planes {} m apart",
                dm.abs()
            ),
            dm.abs() - df,
        ),
    }
}

/// Fixed points `a` and `b` on one mobile line `l`: the line is along `ab`,
/// in either sense.
fn two_fixed_points_on_one_mobile_line(l: &Line, a: &Point3<f64>, b: &Point3<f64>) -> Rule {
    let w = b - a;
    if w.norm() < LINEAR_EPS {
        return Rule::Redundant(1, "the same fixed point on the same mobile line twice");
    }
    let u = dir(w);
    implied(
        [
            Rotational::new(l.dir, u, 0.0),
            Rotational::new(l.dir, -u, 0.0),
        ],
        "two fixed points on one mobile line: the line is along them",
    )
}

/// Mobile points `p` and `q` on one fixed line `l`: their segment is along
/// it, in either sense.
fn two_mobile_points_on_one_fixed_line(p: &Point3<f64>, q: &Point3<f64>, l: &Line) -> Rule {
    let u = dir(q - p);
    implied(
        [
            Rotational::new(u, l.dir, 0.0),
            Rotational::new(u, -l.dir, 0.0),
        ],
        "two mobile points on one fixed line: their segment is along it",
    )
}

/// Mobile point `p` on fixed line `l`, mobile point `q` at distance `r`
/// from it: the segment `pq` is at the angle θ to the line with
/// `sin θ = r/|pq|` (θ or π − θ), and `q`'s distance follows from it.
fn mobile_point_on_a_fixed_line_and_one_at_a_distance(
    p: &Point3<f64>,
    q: &Point3<f64>,
    r: f64,
    l: &Line,
) -> Rule {
    let v = q - p;
    let dm = v.norm();
    if dm < LINEAR_EPS {
        // `q` is `p`: on the line and at a distance from it.
        return incompatible(
            "one mobile point on a fixed line and at a distance from it",
            r,
        );
    }
    match angles_from_sin(dir(v), l.dir, r / dm) {
        Some(rots) => implied(
            rots,
            "mobile point on a fixed line, another at a distance from it: the segment's angle to the line",
        ),
        None => incompatible(
            format!("points {dm} m apart cannot be {r} m apart across a line"),
            r - dm,
        ),
    }
}

/// Fixed point `a` on mobile line `l`, fixed point `b` at distance `r`
/// from it: the line is at the angle θ to `ab` with `sin θ = r/|ab|`
/// (θ or π − θ), and `b`'s distance follows from it.
fn fixed_point_on_a_mobile_line_and_one_at_a_distance(
    l: &Line,
    a: &Point3<f64>,
    b: &Point3<f64>,
    r: f64,
) -> Rule {
    let w = b - a;
    let df = w.norm();
    if df < LINEAR_EPS {
        return incompatible(
            "one fixed point on a mobile line and at a distance from it",
            r,
        );
    }
    match angles_from_sin(l.dir, dir(w), r / df) {
        Some(rots) => implied(
            rots,
            "fixed point on a mobile line, another at a distance from it: the line's angle to them",
        ),
        None => incompatible(
            format!("fixed points {df} m apart cannot be {r} m apart across a line"),
            r - df,
        ),
    }
}

/// Mobile points `p` on fixed line `l1`, `q` on another fixed line `l2`
/// (a rod's ends on two rails). Their segment `v = q − p`, turned, is a
/// difference of points of the lines. Crossing lines: those span the
/// plane across `n = l1 × l2` at `h = n·(c₂ − c₁)`, so `n·Rv = h`, the
/// angle `acos(h/|v|)` to `n`; given it, `q` on `l2` is `q` on the plane
/// through `l2` along `n` (the segment's component along `n` is then
/// right), which meets `p`'s line once. Parallel lines: `Rv` is the
/// offset `w` across them plus `±√(|v|² − |w|²)` along them, two fixed
/// directions, and `q`'s line follows from `p`'s.
fn two_mobile_points_on_two_fixed_lines(
    p: &Point3<f64>,
    l1: &Line,
    q: &Point3<f64>,
    l2: &Line,
) -> Rule {
    let v = q - p;
    let dm = v.norm();
    match rails(dm, l1, l2) {
        Rails::Crossing { n, h, across } => match angle_from_cos(dir(v), n, h / dm) {
            Some(rc) => across_rails(
                Translational::PointPlane {
                    pm: *q,
                    pf: across,
                },
                rc,
                "two mobile points on two crossing fixed lines: the segment's angle to their common normal",
            ),
            None => incompatible(
                format!("points {dm} m apart cannot lie on lines {} m apart", h.abs()),
                h.abs() - dm,
            ),
        },
        Rails::Parallel(dirs) => implied(
            dirs.iter().map(|&u| Rotational::new(dir(v), u, 0.0)),
            "two mobile points on two parallel fixed lines: the segment's direction",
        ),
        Rails::Apart(miss) => incompatible(
            format!("points {dm} m apart cannot lie on parallel lines farther apart"),
            miss,
        ),
    }
}

/// The dual of [`two_mobile_points_on_two_fixed_lines`]: fixed points `a`
/// on mobile line `l1`, `b` on mobile line `l2`, with the roles of the
/// frames exchanged (the constraint on `R⁻¹(b − a)` is one on `R`'s
/// mobile vector against `b − a`).
fn two_fixed_points_on_two_mobile_lines(
    l1: &Line,
    a: &Point3<f64>,
    l2: &Line,
    b: &Point3<f64>,
) -> Rule {
    let w = b - a;
    let df = w.norm();
    match rails(df, l1, l2) {
        Rails::Crossing { n, h, across } => match angle_from_cos(n, dir(w), h / df) {
            Some(rc) => across_rails(
                Translational::PlanePoint { pm: across, pf: *b },
                rc,
                "two fixed points on two crossing mobile lines: their common normal's angle to the points",
            ),
            None => incompatible(
                format!("fixed points {df} m apart cannot lie on mobile lines {} m apart", h.abs()),
                h.abs() - df,
            ),
        },
        Rails::Parallel(dirs) => implied(
            dirs.iter().map(|&u| Rotational::new(u, dir(w), 0.0)),
            "two fixed points on two parallel mobile lines: the lines' direction to them",
        ),
        Rails::Apart(miss) => incompatible(
            format!("fixed points {df} m apart cannot lie on parallel mobile lines farther apart"),
            miss,
        ),
    }
}

/// The second line's constraint replaced by the plane `across`, with the
/// angle `rc` that makes the two equivalent.
fn across_rails(t: Translational, rc: Rotational, why: &'static str) -> Rule {
    Rule::Substitute {
        remove: [false, true],
        alts: Additions::from_iter([Addition::Both(t, rc)]),
        why,
    }
}

/// What two lines (of one frame) leave a segment of length `len` between
/// them, in that frame (see [`two_mobile_points_on_two_fixed_lines`]).
enum Rails {
    /// Crossing lines: the segment's component along their common normal
    /// `n` is `h`; `across` is the plane through the second line along
    /// `n`.
    Crossing { n: Dir, h: f64, across: Plane },
    /// Parallel lines: the segment is one of these directions.
    Parallel(ArrayVec<Dir, 2>),
    /// Parallel lines farther apart than the segment is long, by this.
    Apart(f64),
}

fn rails(len: f64, l1: &Line, l2: &Line) -> Rails {
    let cross = l1.dir.cross(&l2.dir);
    let gap = l2.point - l1.point;
    if cross.norm() >= ANGULAR_EPS {
        let n = dir(cross);
        let across = Plane {
            point: l2.point,
            normal: dir(n.cross(&l2.dir)),
        };
        return Rails::Crossing {
            n,
            h: n.dot(&gap),
            across,
        };
    }
    // Parallel: the offset across them, and what is left along them.
    let w = gap - l1.dir.into_inner() * l1.dir.dot(&gap);
    let along2 = len * len - w.norm_squared();
    if along2 < -2.0 * len * LINEAR_EPS {
        return Rails::Apart(w.norm() - len);
    }
    let along = along2.max(0.0).sqrt();
    if along < LINEAR_EPS {
        return Rails::Parallel(ArrayVec::from_iter([dir(w)]));
    }
    let u = l1.dir.into_inner() * along;
    Rails::Parallel(ArrayVec::from_iter([dir(w + u), dir(w - u)]))
}

/// Mobile point `p` on fixed line `lf` parallel to fixed plane `pf`, mobile
/// point `q` on the plane: the segment `pq` makes a fixed angle with the
/// plane's normal.
fn point_on_line_parallel_to_plane_and_point_on_plane(
    p: &Point3<f64>,
    lf: &Line,
    q: &Point3<f64>,
    pf: &Plane,
) -> Rule {
    let h = pf.signed_distance(&lf.point);
    let v = q - p;
    match angle_from_cos(dir(v), pf.normal, -h / v.norm()) {
        Some(rc) => implied(
            [rc],
            "point on a line parallel to a plane + point on the plane",
        ),
        None => incompatible(
            "points too close for line and plane apart",
            h.abs() - v.norm(),
        ),
    }
}

/// The first rule that applies to the pair, in the precedence of the
/// module doc.
pub(super) fn rule(a: &Translational, b: &Translational) -> Rule {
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
