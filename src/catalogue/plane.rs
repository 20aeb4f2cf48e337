//! Mobile plane against a fixed point, line or plane (twelve input
//! constraints).

use nalgebra::Point3;
use std::f64::consts::FRAC_PI_2;

use super::{
    angle_residual, parallel_alternatives, parallel_residual, r_alts, side_residual, sides, t_alts,
    with_rotations, Alternatives, Constraint, Relation, Sense, Side,
};
use crate::fundamental::{Rotational, Translational};
use crate::geometry::{Element, Line, Plane};

/// Fixed point on mobile plane: `d(Πm, Pf, 0)`.
pub fn plane_point_coincident(pm: &Plane, pf: &Point3<f64>) -> Alternatives {
    t_alts([Translational::PlanePoint { pm: *pm, pf: *pf }])
}

/// Residual of [`plane_point_coincident`] (metres), mobile plane placed.
pub fn plane_point_coincident_residual(p: &Plane, pf: &Point3<f64>) -> f64 {
    plane_point_distance_residual(p, pf, 0.0, Side::Either)
}

/// Plane–point distance `d`: the fixed point on the mobile plane offset by
/// `±d` along its own normal.
pub fn plane_point_distance(pm: &Plane, pf: &Point3<f64>, d: f64, side: Side) -> Alternatives {
    t_alts(
        sides(side, d)
            .into_iter()
            .map(|off| Translational::PlanePoint {
                pm: pm.offset(off),
                pf: *pf,
            }),
    )
}

/// Residual of [`plane_point_distance`] (metres), mobile plane placed.
pub fn plane_point_distance_residual(p: &Plane, pf: &Point3<f64>, d: f64, side: Side) -> f64 {
    side_residual(p.signed_distance(pf), d, side)
}

/// Fixed line in mobile plane: `d(Πm, Pf, 0)` with `Pf ∈ Lf`, and
/// `a(nΠm, dLf, π/2)`.
pub fn plane_line_coincident(pm: &Plane, lf: &Line) -> Alternatives {
    plane_line_distance(pm, lf, 0.0, Side::Either)
}

/// Residual of [`plane_line_coincident`] (radians or metres, the larger),
/// mobile plane placed.
pub fn plane_line_coincident_residual(p: &Plane, lf: &Line) -> f64 {
    plane_line_distance_residual(p, lf, 0.0, Side::Either)
}

/// Plane–line distance `d` (parallel at distance `d`).
pub fn plane_line_distance(pm: &Plane, lf: &Line, d: f64, side: Side) -> Alternatives {
    let t = plane_point_distance(pm, &lf.point, d, side);
    with_rotations(t, r_alts([Rotational::new(pm.normal, lf.dir, FRAC_PI_2)]))
}

/// Residual of [`plane_line_distance`] (radians or metres, the larger),
/// mobile plane placed.
pub fn plane_line_distance_residual(p: &Plane, lf: &Line, d: f64, side: Side) -> f64 {
    plane_line_parallel_residual(p, lf).max(side_residual(p.signed_distance(&lf.point), d, side))
}

/// Plane parallel to line: `a(nΠm, dLf, π/2)`.
pub fn plane_line_parallel(pm: &Plane, lf: &Line) -> Alternatives {
    plane_line_angle(pm, lf, FRAC_PI_2)
}

/// Residual of [`plane_line_parallel`] (radians), mobile plane placed.
pub fn plane_line_parallel_residual(p: &Plane, lf: &Line) -> f64 {
    plane_line_angle_residual(p, lf, FRAC_PI_2)
}

/// Plane perpendicular to line: `a(nΠm, ±dLf, 0)`.
pub fn plane_line_perpendicular(pm: &Plane, lf: &Line, sense: Sense) -> Alternatives {
    r_alts(parallel_alternatives(pm.normal, lf.dir, sense))
}

/// Residual of [`plane_line_perpendicular`] (radians), mobile plane placed.
pub fn plane_line_perpendicular_residual(p: &Plane, lf: &Line, sense: Sense) -> f64 {
    parallel_residual(&p.normal, &lf.dir, sense)
}

/// Plane–line angle `α` between the plane normal and the line direction.
pub fn plane_line_angle(pm: &Plane, lf: &Line, alpha: f64) -> Alternatives {
    r_alts([Rotational::new(pm.normal, lf.dir, alpha)])
}

/// Residual of [`plane_line_angle`] (radians), mobile plane placed.
pub fn plane_line_angle_residual(p: &Plane, lf: &Line, alpha: f64) -> f64 {
    angle_residual(&p.normal, &lf.dir, alpha)
}

/// Plane–plane coincidence: `d(Pm, Πf, 0)` with `Pm ∈ Πm`, and
/// `a(nΠm, ±nΠf, 0)`.
pub fn plane_plane_coincident(pm: &Plane, pf: &Plane, sense: Sense) -> Alternatives {
    plane_plane_distance(pm, pf, 0.0, sense, Side::Either)
}

/// Residual of [`plane_plane_coincident`] (radians or metres, the larger),
/// mobile plane placed.
pub fn plane_plane_coincident_residual(p: &Plane, pf: &Plane, sense: Sense) -> f64 {
    plane_plane_distance_residual(p, pf, 0.0, sense, Side::Either)
}

/// Plane–plane distance `d` (parallel at distance `d`): the mobile plane's
/// point on the fixed plane offset by `±d`, and `a(nΠm, ±nΠf, 0)`.
pub fn plane_plane_distance(
    pm: &Plane,
    pf: &Plane,
    d: f64,
    sense: Sense,
    side: Side,
) -> Alternatives {
    let t = t_alts(
        sides(side, d)
            .into_iter()
            .map(|off| Translational::PointPlane {
                pm: pm.point,
                pf: pf.offset(off),
            }),
    );
    with_rotations(
        t,
        r_alts(parallel_alternatives(pm.normal, pf.normal, sense)),
    )
}

/// Residual of [`plane_plane_distance`] (radians or metres, the larger),
/// mobile plane placed.
pub fn plane_plane_distance_residual(
    p: &Plane,
    pf: &Plane,
    d: f64,
    sense: Sense,
    side: Side,
) -> f64 {
    plane_plane_parallel_residual(p, pf, sense).max(side_residual(
        pf.signed_distance(&p.point),
        d,
        side,
    ))
}

/// Plane–plane parallel: `a(nΠm, ±nΠf, 0)`.
pub fn plane_plane_parallel(pm: &Plane, pf: &Plane, sense: Sense) -> Alternatives {
    r_alts(parallel_alternatives(pm.normal, pf.normal, sense))
}

/// Residual of [`plane_plane_parallel`] (radians), mobile plane placed.
pub fn plane_plane_parallel_residual(p: &Plane, pf: &Plane, sense: Sense) -> f64 {
    parallel_residual(&p.normal, &pf.normal, sense)
}

/// Plane–plane perpendicular: `a(nΠm, nΠf, π/2)`.
pub fn plane_plane_perpendicular(pm: &Plane, pf: &Plane) -> Alternatives {
    plane_plane_angle(pm, pf, FRAC_PI_2)
}

/// Residual of [`plane_plane_perpendicular`] (radians), mobile plane placed.
pub fn plane_plane_perpendicular_residual(p: &Plane, pf: &Plane) -> f64 {
    plane_plane_angle_residual(p, pf, FRAC_PI_2)
}

/// Plane–plane angle `α` between the normals: `a(nΠm, nΠf, α)`.
pub fn plane_plane_angle(pm: &Plane, pf: &Plane, alpha: f64) -> Alternatives {
    r_alts([Rotational::new(pm.normal, pf.normal, alpha)])
}

/// Residual of [`plane_plane_angle`] (radians), mobile plane placed.
pub fn plane_plane_angle_residual(p: &Plane, pf: &Plane, alpha: f64) -> f64 {
    angle_residual(&p.normal, &pf.normal, alpha)
}

#[inline]
pub(super) fn decompose(c: &Constraint, pm: &Plane, fixed: &Element) -> Alternatives {
    use Relation::*;
    match (fixed, c.relation) {
        (Element::Point(pf), Coincident) => plane_point_coincident(pm, pf),
        (Element::Point(pf), _) => plane_point_distance(pm, pf, c.value, c.side),
        (Element::Line(lf), Coincident) => plane_line_coincident(pm, lf),
        (Element::Line(lf), Distance) => plane_line_distance(pm, lf, c.value, c.side),
        (Element::Line(lf), Parallel) => plane_line_parallel(pm, lf),
        (Element::Line(lf), Perpendicular) => plane_line_perpendicular(pm, lf, c.sense),
        (Element::Line(lf), Angle) => plane_line_angle(pm, lf, c.value),
        (Element::Plane(pf), Coincident) => plane_plane_coincident(pm, pf, c.sense),
        (Element::Plane(pf), Distance) => plane_plane_distance(pm, pf, c.value, c.sense, c.side),
        (Element::Plane(pf), Parallel) => plane_plane_parallel(pm, pf, c.sense),
        (Element::Plane(pf), Perpendicular) => plane_plane_perpendicular(pm, pf),
        (Element::Plane(pf), Angle) => plane_plane_angle(pm, pf, c.value),
    }
}

/// Residual of a mobile plane already placed in the world.
pub(super) fn residual(c: &Constraint, p: &Plane, fixed: &Element) -> f64 {
    use Relation::*;
    match (fixed, c.relation) {
        (Element::Point(pf), Coincident) => plane_point_coincident_residual(p, pf),
        (Element::Point(pf), _) => plane_point_distance_residual(p, pf, c.value, c.side),
        (Element::Line(lf), Coincident) => plane_line_coincident_residual(p, lf),
        (Element::Line(lf), Distance) => plane_line_distance_residual(p, lf, c.value, c.side),
        (Element::Line(lf), Parallel) => plane_line_parallel_residual(p, lf),
        (Element::Line(lf), Perpendicular) => plane_line_perpendicular_residual(p, lf, c.sense),
        (Element::Line(lf), Angle) => plane_line_angle_residual(p, lf, c.value),
        (Element::Plane(pf), Coincident) => plane_plane_coincident_residual(p, pf, c.sense),
        (Element::Plane(pf), Distance) => {
            plane_plane_distance_residual(p, pf, c.value, c.sense, c.side)
        }
        (Element::Plane(pf), Parallel) => plane_plane_parallel_residual(p, pf, c.sense),
        (Element::Plane(pf), Perpendicular) => plane_plane_perpendicular_residual(p, pf),
        (Element::Plane(pf), Angle) => plane_plane_angle_residual(p, pf, c.value),
    }
}
