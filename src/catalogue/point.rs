//! Mobile point against a fixed point, line or plane (six input constraints).

use nalgebra::Point3;

use super::{side_residual, sides, t_alts, Alternatives, Constraint, Relation};
use crate::fundamental::Translational;
use crate::geometry::{Element, Line, Plane};

/// Point–point coincidence: `d(Pm, Pf, 0)`.
pub fn point_point_coincident(pm: &Point3<f64>, pf: &Point3<f64>) -> Alternatives {
    point_point_distance(pm, pf, 0.0)
}

/// Point–point distance `d`: `d(Pm, Pf, d)`.
pub fn point_point_distance(pm: &Point3<f64>, pf: &Point3<f64>, d: f64) -> Alternatives {
    t_alts([Translational::PointPoint {
        pm: *pm,
        pf: *pf,
        r: d,
    }])
}

/// Point on line: `d(Pm, Lf, 0)`.
pub fn point_line_coincident(pm: &Point3<f64>, lf: &Line) -> Alternatives {
    point_line_distance(pm, lf, 0.0)
}

/// Point–line distance `d`: `d(Pm, Lf, d)`.
pub fn point_line_distance(pm: &Point3<f64>, lf: &Line, d: f64) -> Alternatives {
    t_alts([Translational::PointLine {
        pm: *pm,
        lf: *lf,
        r: d,
    }])
}

/// Point on plane: `d(Pm, Πf, 0)`.
pub fn point_plane_coincident(pm: &Point3<f64>, pf: &Plane) -> Alternatives {
    t_alts([Translational::PointPlane { pm: *pm, pf: *pf }])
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
    let d = if c.relation == Relation::Coincident {
        0.0
    } else {
        c.value
    };
    match fixed {
        Element::Point(pf) => ((p - pf).norm() - d).abs(),
        Element::Line(lf) => (lf.distance_to(p) - d).abs(),
        Element::Plane(pf) => side_residual(pf.signed_distance(p), d, c.side),
    }
}
