//! Shared generators and an independent geometric checker for the core
//! tests. The residuals here are written from the definitions of the
//! constraints, not from the solver's decomposition.
#![allow(dead_code)]

pub mod practical;

use nalgebra::{DMatrix, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use pmf::{Constraint, Element, ElementKind, Line, Plane, Problem, Relation, Sense, Side};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

pub type Rng8 = ChaCha8Rng;

pub fn rng(seed: u64) -> Rng8 {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn vec3(r: &mut Rng8, s: f64) -> Vector3<f64> {
    Vector3::new(r.gen_range(-s..s), r.gen_range(-s..s), r.gen_range(-s..s))
}

pub fn unit(r: &mut Rng8) -> Vector3<f64> {
    loop {
        let v = vec3(r, 1.0);
        if v.norm() > 0.2 && v.norm() < 1.0 {
            return v.normalize();
        }
    }
}

pub fn pose(r: &mut Rng8) -> Isometry3<f64> {
    let q = UnitQuaternion::from_scaled_axis(unit(r) * r.gen_range(0.0..PI));
    Isometry3::from_parts(Translation3::from(vec3(r, 1.0)), q)
}

pub fn element(r: &mut Rng8, k: ElementKind) -> Element {
    let p = Point3::from(vec3(r, 1.0));
    match k {
        ElementKind::Point => Element::Point(p),
        ElementKind::Line => Element::Line(Line::new(p, unit(r)).unwrap()),
        ElementKind::Plane => Element::Plane(Plane::new(p, unit(r)).unwrap()),
    }
}

/// The 30 (relation, mobile kind, fixed kind) of the catalogue.
pub fn catalogue() -> Vec<(Relation, ElementKind, ElementKind)> {
    use ElementKind::*;
    use Relation::*;
    let mut v = Vec::new();
    for m in [Point, Line, Plane] {
        for f in [Point, Line, Plane] {
            let rels: &[Relation] = if m == Point || f == Point {
                &[Coincident, Distance]
            } else {
                &[Coincident, Distance, Parallel, Perpendicular, Angle]
            };
            for rel in rels {
                v.push((*rel, m, f));
            }
        }
    }
    v
}

fn dir_of(e: &Element) -> Vector3<f64> {
    match e {
        Element::Line(l) => l.dir.into_inner(),
        Element::Plane(p) => p.normal.into_inner(),
        Element::Point(_) => Vector3::zeros(),
    }
}

fn point_of(e: &Element) -> Point3<f64> {
    match e {
        Element::Point(p) => *p,
        Element::Line(l) => l.point,
        Element::Plane(p) => p.point,
    }
}

fn with_dir(e: &Element, d: Vector3<f64>) -> Element {
    match e {
        Element::Line(l) => Element::Line(Line::new(l.point, d).unwrap()),
        Element::Plane(p) => Element::Plane(Plane::new(p.point, d).unwrap()),
        Element::Point(_) => *e,
    }
}

fn with_point(e: &Element, p: Point3<f64>) -> Element {
    match e {
        Element::Line(l) => Element::Line(Line { point: p, ..*l }),
        Element::Plane(pl) => Element::Plane(Plane { point: p, ..*pl }),
        Element::Point(_) => Element::Point(p),
    }
}

pub fn perp_to(r: &mut Rng8, v: &Vector3<f64>) -> Vector3<f64> {
    let w = unit(r);
    (w - v * w.dot(v)).normalize()
}

/// Makes the fixed element `f` satisfy `rel` with mobile element `m`
/// placed at `x` (where the relation needs it: coincidences, parallelism
/// and perpendicularity), and returns the constraint's value measured at
/// `x`, with sense and side pinned at random to what `x` shows.
pub fn make_satisfied(
    r: &mut Rng8,
    rel: Relation,
    m: &Element,
    f: Element,
    x: &Isometry3<f64>,
) -> (Element, f64, Sense, Side) {
    use ElementKind::*;
    let mw = m.transformed(x);
    let (mk, fk) = (m.kind(), f.kind());
    let md = dir_of(&mw);
    let mp = point_of(&mw);
    let mut f = f;
    // Orientation relations first.
    let has_dir = mk != Point && fk != Point;
    let parallel_type = has_dir
        && match (mk, fk) {
            (Line, Line) | (Plane, Plane) => {
                matches!(
                    rel,
                    Relation::Coincident | Relation::Distance | Relation::Parallel
                )
            }
            _ => rel == Relation::Perpendicular,
        };
    let perp_type = has_dir && !parallel_type && rel != Relation::Angle;
    if parallel_type {
        let s = if r.gen_bool(0.5) { 1.0 } else { -1.0 };
        f = with_dir(&f, md * s);
    } else if perp_type {
        f = with_dir(&f, perp_to(r, &md));
    }
    // Coincidences: move the fixed element onto the mobile one.
    if rel == Relation::Coincident {
        f = match (mk, fk) {
            (Point, _) => with_point(&f, mp),
            (Line, Point) => {
                let Element::Line(l) = mw else { unreachable!() };
                Element::Point(l.point + l.dir.into_inner() * r.gen_range(-1.0..1.0))
            }
            (Plane, Point) => {
                let w = perp_to(r, &md) * r.gen_range(-1.0..1.0);
                Element::Point(mp + w)
            }
            (Line, _) | (Plane, _) => {
                // Put a point of the mobile element on the fixed one.
                let (Element::Line(_) | Element::Plane(_)) = f else {
                    unreachable!()
                };
                with_point(&f, mp)
            }
        };
        if let (Plane, Line) = (mk, fk) {
            // The fixed line lies in the mobile plane: its point in the plane.
            f = with_point(&f, mp + perp_to(r, &md) * 0.3);
        }
    }
    let value = match rel {
        Relation::Distance => distance(&mw, &f),
        Relation::Angle => angle(&md, &dir_of(&f)),
        _ => 0.0,
    };
    let sense = if parallel_type && r.gen_bool(0.5) {
        if md.dot(&dir_of(&f)) > 0.0 {
            Sense::Aligned
        } else {
            Sense::Opposed
        }
    } else {
        Sense::Either
    };
    let sided = rel == Relation::Distance
        && matches!(
            (mk, fk),
            (Point, Plane) | (Line, Plane) | (Plane, Plane) | (Plane, Point) | (Plane, Line)
        );
    let side = if sided && r.gen_bool(0.5) {
        let s = signed_side(&mw, &f);
        if s >= 0.0 {
            Side::Positive
        } else {
            Side::Negative
        }
    } else {
        Side::Either
    };
    (f, value, sense, side)
}

fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

fn line_dist(l: &Line, p: &Point3<f64>) -> f64 {
    (p - l.point).cross(&l.dir).norm()
}

/// Signed distance used for `side`: the mobile element's point from the
/// fixed plane, or the fixed element's point from the mobile plane.
fn signed_side(mw: &Element, f: &Element) -> f64 {
    match (mw, f) {
        (_, Element::Plane(pf)) => (point_of(mw) - pf.point).dot(&pf.normal),
        (Element::Plane(pm), _) => (point_of(f) - pm.point).dot(&pm.normal),
        _ => 0.0,
    }
}

/// Distance between a placed mobile element and a fixed one, as the
/// catalogue defines it (parallel pairs: distance between them).
fn distance(mw: &Element, f: &Element) -> f64 {
    match (mw, f) {
        (Element::Point(p), Element::Point(q)) => (p - q).norm(),
        (Element::Point(p), Element::Line(l)) | (Element::Line(l), Element::Point(p)) => {
            line_dist(l, p)
        }
        (Element::Point(p), Element::Plane(pl)) | (Element::Plane(pl), Element::Point(p)) => {
            (p - pl.point).dot(&pl.normal).abs()
        }
        (Element::Line(a), Element::Line(b)) => line_dist(b, &a.point),
        (Element::Line(a), Element::Plane(pl)) => (a.point - pl.point).dot(&pl.normal).abs(),
        (Element::Plane(pl), Element::Line(b)) => (b.point - pl.point).dot(&pl.normal).abs(),
        (Element::Plane(a), Element::Plane(b)) => (a.point - b.point).dot(&b.normal).abs(),
    }
}

/// Independent residual of constraint `c` at pose `x` (metres/radians).
pub fn residual(pb: &Problem, c: &Constraint, x: &Isometry3<f64>) -> f64 {
    use Relation::*;
    let mw = pb.mobile[c.mobile].transformed(x);
    let f = pb.fixed[c.fixed];
    let (md, fd) = (dir_of(&mw), dir_of(&f));
    let th = angle(&md, &fd);
    let par = match c.sense {
        Sense::Aligned => th,
        Sense::Opposed => PI - th,
        Sense::Either => th.min(PI - th),
    };
    let d = if c.relation == Coincident {
        0.0
    } else {
        c.value
    };
    let sided = |s: f64| match c.side {
        Side::Positive => (s - d).abs(),
        Side::Negative => (s + d).abs(),
        Side::Either => (s.abs() - d).abs(),
    };
    let has_dir = mw.kind() != ElementKind::Point && f.kind() != ElementKind::Point;
    let lin = match (&mw, &f) {
        (_, Element::Plane(_)) | (Element::Plane(_), _) => sided(signed_side(&mw, &f)),
        _ => (distance(&mw, &f) - d).abs(),
    };
    let same_kind = mw.kind() == f.kind();
    match c.relation {
        Coincident | Distance if !has_dir => lin,
        Coincident | Distance => {
            let ang = if same_kind {
                par
            } else {
                (th - FRAC_PI_2).abs()
            };
            ang.max(lin)
        }
        Parallel => {
            if same_kind {
                par
            } else {
                (th - FRAC_PI_2).abs()
            }
        }
        Perpendicular => {
            if same_kind {
                (th - FRAC_PI_2).abs()
            } else {
                par
            }
        }
        Angle => (th - c.value).abs(),
    }
}

pub fn max_residual(pb: &Problem, x: &Isometry3<f64>) -> f64 {
    pb.constraints
        .iter()
        .map(|c| residual(pb, c, x))
        .fold(0.0, f64::max)
}

/// Smooth equations g(x) = 0 of one constraint at pose x, for the
/// Jacobian rank (the sense/side chosen as seen at the reference pose).
fn equations(pb: &Problem, c: &Constraint, x: &Isometry3<f64>, at: &Isometry3<f64>) -> Vec<f64> {
    use Relation::*;
    let mw = pb.mobile[c.mobile].transformed(x);
    let m0 = pb.mobile[c.mobile].transformed(at);
    let f = pb.fixed[c.fixed];
    let (md, fd) = (dir_of(&mw), dir_of(&f));
    let same_kind = mw.kind() == f.kind();
    let has_dir = mw.kind() != ElementKind::Point && f.kind() != ElementKind::Point;
    let d = if c.relation == Coincident {
        0.0
    } else {
        c.value
    };
    let cross = |a: &Vector3<f64>, b: &Vector3<f64>| {
        let v = a.cross(b);
        vec![v.x, v.y, v.z]
    };
    let mut eq = Vec::new();
    // Orientation part.
    if has_dir {
        let parallel_like = match c.relation {
            Coincident | Distance | Parallel => same_kind,
            Perpendicular => !same_kind,
            Angle => false,
        };
        if parallel_like {
            eq.extend(cross(&md, &fd));
        } else {
            let target = match c.relation {
                Angle => c.value,
                _ => FRAC_PI_2,
            };
            if target.abs() < 1e-6 || (target - PI).abs() < 1e-6 {
                eq.extend(cross(&md, &fd));
            } else {
                eq.push(md.dot(&fd) - target.cos());
            }
        }
        if !matches!(c.relation, Coincident | Distance) {
            return eq;
        }
    }
    // Position part.
    match (&mw, &f) {
        (Element::Point(p), Element::Point(q)) => {
            if d < 1e-12 {
                eq.extend((p - q).iter().copied());
            } else {
                eq.push((p - q).norm_squared() - d * d);
            }
        }
        (Element::Point(p), Element::Line(l)) | (Element::Line(l), Element::Point(p)) => {
            let v = (p - l.point).cross(&l.dir);
            if d < 1e-12 {
                eq.extend(v.iter().copied());
            } else {
                eq.push(v.norm_squared() - d * d);
            }
        }
        (Element::Line(a), Element::Line(b)) => {
            let v = (a.point - b.point).cross(&b.dir);
            if d < 1e-12 {
                eq.extend(v.iter().copied());
            } else {
                eq.push(v.norm_squared() - d * d);
            }
        }
        _ => {
            // Anything with a plane: signed distance, side as at `at`.
            let s0 = signed_side(&m0, &f);
            let s = signed_side(&mw, &f);
            eq.push(s - s0.signum() * d);
        }
    }
    eq
}

/// 6 − rank of the constraint Jacobian at `x` (numerical, central
/// differences on exponential coordinates): `None` where a singular value
/// lies between 1e-9 and 1e-5 of the largest, too small to count as rank
/// and too large to be the differences' error (a few 1e-10): `x` is then
/// within about that of a singular configuration (a line nearly tangent
/// to the sphere a pinned point sweeps: two isolated poses close
/// together, which a rank threshold would call one subspace).
pub fn jacobian_dof(pb: &Problem, x: &Isometry3<f64>) -> Option<usize> {
    let h = 1e-6;
    let eval = |dx: &[f64; 6]| -> Vec<f64> {
        let dt = Vector3::new(dx[0], dx[1], dx[2]);
        let dr = UnitQuaternion::from_scaled_axis(Vector3::new(dx[3], dx[4], dx[5]));
        let y = Isometry3::from_parts(
            Translation3::from(x.translation.vector + dt),
            dr * x.rotation,
        );
        pb.constraints
            .iter()
            .flat_map(|c| equations(pb, c, &y, x))
            .collect()
    };
    let g0 = eval(&[0.0; 6]);
    let mut j = DMatrix::zeros(g0.len(), 6);
    for k in 0..6 {
        let mut a = [0.0; 6];
        let mut b = [0.0; 6];
        a[k] = h;
        b[k] = -h;
        let (ga, gb) = (eval(&a), eval(&b));
        for i in 0..g0.len() {
            j[(i, k)] = (ga[i] - gb[i]) / (2.0 * h);
        }
    }
    let sv = j.svd(false, false).singular_values;
    let smax = sv.iter().cloned().fold(0.0, f64::max);
    let scale = smax.max(1e-3);
    if std::env::var("PMF_SV").is_ok() {
        println!("Jacobian singular values at X*: {:?}", sv.as_slice());
    }
    if sv.iter().any(|&s| s > 1e-9 * scale && s <= 1e-5 * scale) {
        return None;
    }
    Some(6 - sv.iter().filter(|&&s| s > 1e-6 * scale).count())
}

pub fn same_pose(a: &Isometry3<f64>, b: &Isometry3<f64>, tol: f64) -> bool {
    (a.translation.vector - b.translation.vector).norm() < tol
        && (a.rotation.to_rotation_matrix().matrix() - b.rotation.to_rotation_matrix().matrix())
            .norm()
            < tol
}

/// A small angle of the kind CAD rounding leaves: 10^U(−12, −6) radians, or
/// exactly zero one time in four.
pub fn tiny(r: &mut Rng8) -> f64 {
    if r.gen_bool(0.25) {
        0.0
    } else {
        10f64.powf(r.gen_range(-12.0..-6.0)) * if r.gen_bool(0.5) { 1.0 } else { -1.0 }
    }
}

/// `v` turned by `angle` about a random axis perpendicular to it.
pub fn turned(r: &mut Rng8, v: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let axis = perp_to(r, v);
    UnitQuaternion::from_scaled_axis(axis * angle) * v
}

/// A direction at a special angle (0, π/2 or π) from `v`, off by a tiny
/// angle.
pub fn near_special(r: &mut Rng8, v: &Vector3<f64>) -> Vector3<f64> {
    let special = [0.0, FRAC_PI_2, PI][r.gen_range(0..3)];
    let off = tiny(r);
    turned(r, v, special + off).normalize()
}

/// The direction of a line or plane (zero for a point).
pub fn direction_of(e: &Element) -> Vector3<f64> {
    dir_of(e)
}

/// `e` with direction `d` (points unchanged).
pub fn redirected(e: &Element, d: Vector3<f64>) -> Element {
    with_dir(e, d)
}

/// The problem and pose scaled by `s` (lengths only; angles unchanged).
pub fn scaled(pb: &Problem, x: &Isometry3<f64>, s: f64) -> (Problem, Isometry3<f64>) {
    let y = Isometry3::from_parts(Translation3::from(x.translation.vector * s), x.rotation);
    (pb.scaled(s), y)
}

/// `pb` with `n` extra constraints that `x` satisfies, each between a
/// mobile element already in the problem and a new fixed one: redundant
/// when the problem is rigid (it may cut other solutions off, never `x`).
pub fn with_extras(r: &mut Rng8, pb: &Problem, x: &Isometry3<f64>, n: usize) -> Problem {
    let cat = catalogue();
    let mut out = pb.clone();
    for _ in 0..n {
        let mi = r.gen_range(0..out.mobile.len());
        let mk = out.mobile[mi].kind();
        let specs: Vec<_> = cat.iter().filter(|s| s.1 == mk).collect();
        let &(rel, _, fk) = specs[r.gen_range(0..specs.len())];
        let f0 = element(r, fk);
        let (f, value, sense, side) = make_satisfied(r, rel, &out.mobile[mi], f0, x);
        out.fixed.push(f);
        let mut c = Constraint::new(rel, mi, out.fixed.len() - 1, value);
        c.sense = sense;
        c.side = side;
        out.constraints.push(c);
    }
    out
}

/// `pb` with every fixed element's point moved `by` metres in a random
/// direction, as CAD rounding leaves it (directions unchanged).
pub fn rounded(r: &mut Rng8, pb: &Problem, by: f64) -> Problem {
    let mut out = pb.clone();
    for f in &mut out.fixed {
        let p = point_of(f) + unit(r) * by;
        *f = with_point(f, p);
    }
    out
}
