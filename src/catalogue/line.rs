//! Mobile line against a fixed point, line or plane (twelve input
//! constraints).

use nalgebra::Point3;
use std::f64::consts::FRAC_PI_2;

use super::{
    angle_residual, parallel_alternatives, parallel_residual, r_alts, side_residual, sides, t_alts,
    with_rotations, Alternatives, Constraint, Relation, Sense, Side,
};
use crate::fundamental::{Rotational, Translational};
use crate::geometry::{Element, Line, Plane};

/// Fixed point on mobile line: `d(Lm, Pf, 0)`.
pub fn line_point_coincident(lm: &Line, pf: &Point3<f64>) -> Alternatives {
    line_point_distance(lm, pf, 0.0)
}

/// Residual of [`line_point_coincident`] (metres), mobile line placed.
pub fn line_point_coincident_residual(l: &Line, pf: &Point3<f64>) -> f64 {
    line_point_distance_residual(l, pf, 0.0)
}

/// Line–point distance `d`: `d(Lm, Pf, d)`.
pub fn line_point_distance(lm: &Line, pf: &Point3<f64>, d: f64) -> Alternatives {
    t_alts([Translational::LinePoint {
        lm: *lm,
        pf: *pf,
        r: d,
    }])
}

/// Residual of [`line_point_distance`] (metres), mobile line placed.
pub fn line_point_distance_residual(l: &Line, pf: &Point3<f64>, d: f64) -> f64 {
    (l.distance_to(pf) - d).abs()
}

/// Line–line coincidence: `d(Pm, Lf, 0)` with `Pm ∈ Lm`, and `a(dLm, ±dLf, 0)`.
pub fn line_line_coincident(lm: &Line, lf: &Line, sense: Sense) -> Alternatives {
    line_line_distance(lm, lf, 0.0, sense)
}

/// Residual of [`line_line_coincident`] (radians or metres, the larger),
/// mobile line placed.
pub fn line_line_coincident_residual(l: &Line, lf: &Line, sense: Sense) -> f64 {
    line_line_distance_residual(l, lf, 0.0, sense)
}

/// Line–line distance `d` (parallel at distance `d`): `d(Pm, Lf, d)` with
/// `Pm ∈ Lm`, and `a(dLm, ±dLf, 0)`.
pub fn line_line_distance(lm: &Line, lf: &Line, d: f64, sense: Sense) -> Alternatives {
    let t = t_alts([Translational::PointLine {
        pm: lm.point,
        lf: *lf,
        r: d,
    }]);
    with_rotations(t, r_alts(parallel_alternatives(lm.dir, lf.dir, sense)))
}

/// Residual of [`line_line_distance`] (radians or metres, the larger),
/// mobile line placed.
pub fn line_line_distance_residual(l: &Line, lf: &Line, d: f64, sense: Sense) -> f64 {
    line_line_parallel_residual(l, lf, sense).max((lf.distance_to(&l.point) - d).abs())
}

/// Line–line parallel: `a(dLm, ±dLf, 0)`.
pub fn line_line_parallel(lm: &Line, lf: &Line, sense: Sense) -> Alternatives {
    r_alts(parallel_alternatives(lm.dir, lf.dir, sense))
}

/// Residual of [`line_line_parallel`] (radians), mobile line placed.
pub fn line_line_parallel_residual(l: &Line, lf: &Line, sense: Sense) -> f64 {
    parallel_residual(&l.dir, &lf.dir, sense)
}

/// Line–line perpendicular: `a(dLm, dLf, π/2)`.
pub fn line_line_perpendicular(lm: &Line, lf: &Line) -> Alternatives {
    line_line_angle(lm, lf, FRAC_PI_2)
}

/// Residual of [`line_line_perpendicular`] (radians), mobile line placed.
pub fn line_line_perpendicular_residual(l: &Line, lf: &Line) -> f64 {
    line_line_angle_residual(l, lf, FRAC_PI_2)
}

/// Line–line angle `α`: `a(dLm, dLf, α)`.
pub fn line_line_angle(lm: &Line, lf: &Line, alpha: f64) -> Alternatives {
    r_alts([Rotational::new(lm.dir, lf.dir, alpha)])
}

/// Residual of [`line_line_angle`] (radians), mobile line placed.
pub fn line_line_angle_residual(l: &Line, lf: &Line, alpha: f64) -> f64 {
    angle_residual(&l.dir, &lf.dir, alpha)
}

/// Line in plane: `d(Pm, Πf, 0)` with `Pm ∈ Lm`, and `a(dLm, nΠf, π/2)`.
pub fn line_plane_coincident(lm: &Line, pf: &Plane) -> Alternatives {
    with_rotations(
        t_alts([Translational::PointPlane {
            pm: lm.point,
            pf: *pf,
        }]),
        r_alts([Rotational::new(lm.dir, pf.normal, FRAC_PI_2)]),
    )
}

/// Residual of [`line_plane_coincident`] (radians or metres, the larger),
/// mobile line placed.
pub fn line_plane_coincident_residual(l: &Line, pf: &Plane) -> f64 {
    line_plane_distance_residual(l, pf, 0.0, Side::Either)
}

/// Line–plane distance `d` (parallel at distance `d`): the line's point on
/// the plane offset by `±d`, and `a(dLm, nΠf, π/2)`.
pub fn line_plane_distance(lm: &Line, pf: &Plane, c: &Constraint) -> Alternatives {
    with_rotations(
        t_alts(
            sides(c.side, c.value)
                .into_iter()
                .map(|off| Translational::PointPlane {
                    pm: lm.point,
                    pf: pf.offset(off),
                }),
        ),
        r_alts([Rotational::new(lm.dir, pf.normal, FRAC_PI_2)]),
    )
}

/// Residual of [`line_plane_distance`] (radians or metres, the larger),
/// mobile line placed.
pub fn line_plane_distance_residual(l: &Line, pf: &Plane, d: f64, side: Side) -> f64 {
    line_plane_parallel_residual(l, pf).max(side_residual(pf.signed_distance(&l.point), d, side))
}

/// Line parallel to plane: `a(dLm, nΠf, π/2)`.
pub fn line_plane_parallel(lm: &Line, pf: &Plane) -> Alternatives {
    line_plane_angle(lm, pf, FRAC_PI_2)
}

/// Residual of [`line_plane_parallel`] (radians), mobile line placed.
pub fn line_plane_parallel_residual(l: &Line, pf: &Plane) -> f64 {
    line_plane_angle_residual(l, pf, FRAC_PI_2)
}

/// Line perpendicular to plane: `a(dLm, ±nΠf, 0)`.
pub fn line_plane_perpendicular(lm: &Line, pf: &Plane, sense: Sense) -> Alternatives {
    r_alts(parallel_alternatives(lm.dir, pf.normal, sense))
}

/// Residual of [`line_plane_perpendicular`] (radians), mobile line placed.
pub fn line_plane_perpendicular_residual(l: &Line, pf: &Plane, sense: Sense) -> f64 {
    parallel_residual(&l.dir, &pf.normal, sense)
}

/// Line–plane angle `α` between the line direction and the plane normal:
/// `a(dLm, nΠf, α)`.
pub fn line_plane_angle(lm: &Line, pf: &Plane, alpha: f64) -> Alternatives {
    r_alts([Rotational::new(lm.dir, pf.normal, alpha)])
}

/// Residual of [`line_plane_angle`] (radians), mobile line placed.
pub fn line_plane_angle_residual(l: &Line, pf: &Plane, alpha: f64) -> f64 {
    angle_residual(&l.dir, &pf.normal, alpha)
}

#[inline]
pub(super) fn decompose(c: &Constraint, lm: &Line, fixed: &Element) -> Alternatives {
    use Relation::*;
    match (fixed, c.relation) {
        (Element::Point(pf), Coincident) => line_point_coincident(lm, pf),
        (Element::Point(pf), _) => line_point_distance(lm, pf, c.value),
        (Element::Line(lf), Coincident) => line_line_coincident(lm, lf, c.sense),
        (Element::Line(lf), Distance) => line_line_distance(lm, lf, c.value, c.sense),
        (Element::Line(lf), Parallel) => line_line_parallel(lm, lf, c.sense),
        (Element::Line(lf), Perpendicular) => line_line_perpendicular(lm, lf),
        (Element::Line(lf), Angle) => line_line_angle(lm, lf, c.value),
        (Element::Plane(pf), Coincident) => line_plane_coincident(lm, pf),
        (Element::Plane(pf), Distance) => line_plane_distance(lm, pf, c),
        (Element::Plane(pf), Parallel) => line_plane_parallel(lm, pf),
        (Element::Plane(pf), Perpendicular) => line_plane_perpendicular(lm, pf, c.sense),
        (Element::Plane(pf), Angle) => line_plane_angle(lm, pf, c.value),
    }
}

/// Residual of a mobile line already placed in the world.
pub(super) fn residual(c: &Constraint, l: &Line, fixed: &Element) -> f64 {
    use Relation::*;
    match (fixed, c.relation) {
        (Element::Point(pf), Coincident) => line_point_coincident_residual(l, pf),
        (Element::Point(pf), _) => line_point_distance_residual(l, pf, c.value),
        (Element::Line(lf), Coincident) => line_line_coincident_residual(l, lf, c.sense),
        (Element::Line(lf), Distance) => line_line_distance_residual(l, lf, c.value, c.sense),
        (Element::Line(lf), Parallel) => line_line_parallel_residual(l, lf, c.sense),
        (Element::Line(lf), Perpendicular) => line_line_perpendicular_residual(l, lf),
        (Element::Line(lf), Angle) => line_line_angle_residual(l, lf, c.value),
        (Element::Plane(pf), Coincident) => line_plane_coincident_residual(l, pf),
        (Element::Plane(pf), Distance) => line_plane_distance_residual(l, pf, c.value, c.side),
        (Element::Plane(pf), Parallel) => line_plane_parallel_residual(l, pf),
        (Element::Plane(pf), Perpendicular) => line_plane_perpendicular_residual(l, pf, c.sense),
        (Element::Plane(pf), Angle) => line_plane_angle_residual(l, pf, c.value),
    }
}
