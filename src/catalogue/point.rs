//! Mobile point against a fixed point, line or plane (six input constraints).

use nalgebra::Point3;

use super::{side_residual, sides, t_alts, Alternatives, Constraint, Relation, Side};
use crate::fundamental::Translational;
use crate::geometry::{Element, Line, Plane};

/// Point–point coincidence: `d(Pm, Pf, 0)`.
pub fn point_point_coincident(pm: &Point3<f64>, pf: &Point3<f64>) -> Alternatives {
    point_point_distance(pm, pf, 0.0)
}

/// Residual of [`point_point_coincident`] (metres), mobile point placed.
pub fn point_point_coincident_residual(p: &Point3<f64>, pf: &Point3<f64>) -> f64 {
    point_point_distance_residual(p, pf, 0.0)
}

/// Point–point distance `d`: `d(Pm, Pf, d)`.
pub fn point_point_distance(pm: &Point3<f64>, pf: &Point3<f64>, d: f64) -> Alternatives {
    t_alts([Translational::PointPoint {
        pm: *pm,
        pf: *pf,
        r: d,
    }])
}

/// Residual of [`point_point_distance`] (metres), mobile point placed.
pub fn point_point_distance_residual(p: &Point3<f64>, pf: &Point3<f64>, d: f64) -> f64 {
    ((p - pf).norm() - d).abs()
}

/// Point on line: `d(Pm, Lf, 0)`.
pub fn point_line_coincident(pm: &Point3<f64>, lf: &Line) -> Alternatives {
    point_line_distance(pm, lf, 0.0)
}

/// Residual of [`point_line_coincident`] (metres), mobile point placed.
pub fn point_line_coincident_residual(p: &Point3<f64>, lf: &Line) -> f64 {
    point_line_distance_residual(p, lf, 0.0)
}

/// Point–line distance `d`: `d(Pm, Lf, d)`.
pub fn point_line_distance(pm: &Point3<f64>, lf: &Line, d: f64) -> Alternatives {
    t_alts([Translational::PointLine {
        pm: *pm,
        lf: *lf,
        r: d,
    }])
}

/// Residual of [`point_line_distance`] (metres), mobile point placed.
pub fn point_line_distance_residual(p: &Point3<f64>, lf: &Line, d: f64) -> f64 {
    (lf.distance_to(p) - d).abs()
}

/// Point on plane: `d(Pm, Πf, 0)`.
pub fn point_plane_coincident(pm: &Point3<f64>, pf: &Plane) -> Alternatives {
    t_alts([Translational::PointPlane { pm: *pm, pf: *pf }])
}

/// Residual of [`point_plane_coincident`] (metres), mobile point placed.
pub fn point_plane_coincident_residual(p: &Point3<f64>, pf: &Plane) -> f64 {
    side_residual(pf.signed_distance(p), 0.0, Side::Either)
}

/// Point–plane distance `d`: coincidence with the fixed plane offset by
/// `±d` (one branch per allowed side).
pub fn point_plane_distance(pm: &Point3<f64>, pf: &Plane, c: &Constraint) -> Alternatives {
    t_alts(
        sides(c.side, c.value)
            .into_iter()
            .map(|off| Translational::PointPlane {
                pm: *pm,
                pf: pf.offset(off),
            }),
    )
}

/// Residual of [`point_plane_distance`] (metres), mobile point placed:
/// the signed distance against `±d` on the side asked for.
pub fn point_plane_distance_residual(p: &Point3<f64>, pf: &Plane, d: f64, side: Side) -> f64 {
    side_residual(pf.signed_distance(p), d, side)
}

#[inline]
pub(super) fn decompose(c: &Constraint, pm: &Point3<f64>, fixed: &Element) -> Alternatives {
    match (fixed, c.relation) {
        (Element::Point(pf), Relation::Coincident) => point_point_coincident(pm, pf),
        (Element::Point(pf), _) => point_point_distance(pm, pf, c.value),
        (Element::Line(lf), Relation::Coincident) => point_line_coincident(pm, lf),
        (Element::Line(lf), _) => point_line_distance(pm, lf, c.value),
        (Element::Plane(pf), Relation::Coincident) => point_plane_coincident(pm, pf),
        (Element::Plane(pf), _) => point_plane_distance(pm, pf, c),
    }
}

/// Residual of a mobile point already placed in the world.
pub(super) fn residual(c: &Constraint, p: &Point3<f64>, fixed: &Element) -> f64 {
    match (fixed, c.relation) {
        (Element::Point(pf), Relation::Coincident) => point_point_coincident_residual(p, pf),
        (Element::Point(pf), _) => point_point_distance_residual(p, pf, c.value),
        (Element::Line(lf), Relation::Coincident) => point_line_coincident_residual(p, lf),
        (Element::Line(lf), _) => point_line_distance_residual(p, lf, c.value),
        (Element::Plane(pf), Relation::Coincident) => point_plane_coincident_residual(p, pf),
        (Element::Plane(pf), _) => point_plane_distance_residual(p, pf, c.value, c.side),
    }
}
