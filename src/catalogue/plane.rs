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

/// Fixed line in mobile plane: `d(Πm, Pf, 0)` with `Pf ∈ Lf`, and
/// `a(nΠm, dLf, π/2)`.
pub fn plane_line_coincident(pm: &Plane, lf: &Line) -> Alternatives {
    plane_line_distance(pm, lf, 0.0, Side::Either)
}

/// Plane–line distance `d` (parallel at distance `d`).
pub fn plane_line_distance(pm: &Plane, lf: &Line, d: f64, side: Side) -> Alternatives {
    let t = plane_point_distance(pm, &lf.point, d, side);
    with_rotations(t, r_alts([Rotational::new(pm.normal, lf.dir, FRAC_PI_2)]))
}

/// Plane parallel to line: `a(nΠm, dLf, π/2)`.
pub fn plane_line_parallel(pm: &Plane, lf: &Line) -> Alternatives {
    plane_line_angle(pm, lf, FRAC_PI_2)
}

/// Plane perpendicular to line: `a(nΠm, ±dLf, 0)`.
pub fn plane_line_perpendicular(pm: &Plane, lf: &Line, sense: Sense) -> Alternatives {
    r_alts(parallel_alternatives(pm.normal, lf.dir, sense))
}

/// Plane–line angle `α` between the plane normal and the line direction.
pub fn plane_line_angle(pm: &Plane, lf: &Line, alpha: f64) -> Alternatives {
    r_alts([Rotational::new(pm.normal, lf.dir, alpha)])
}

/// Plane–plane coincidence: `d(Pm, Πf, 0)` with `Pm ∈ Πm`, and
/// `a(nΠm, ±nΠf, 0)`.
pub fn plane_plane_coincident(pm: &Plane, pf: &Plane, sense: Sense) -> Alternatives {
    plane_plane_distance(pm, pf, 0.0, sense, Side::Either)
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

/// Plane–plane parallel: `a(nΠm, ±nΠf, 0)`.
pub fn plane_plane_parallel(pm: &Plane, pf: &Plane, sense: Sense) -> Alternatives {
    r_alts(parallel_alternatives(pm.normal, pf.normal, sense))
}

/// Plane–plane perpendicular: `a(nΠm, nΠf, π/2)`.
pub fn plane_plane_perpendicular(pm: &Plane, pf: &Plane) -> Alternatives {
    plane_plane_angle(pm, pf, FRAC_PI_2)
}

/// Plane–plane angle `α` between the normals: `a(nΠm, nΠf, α)`.
pub fn plane_plane_angle(pm: &Plane, pf: &Plane, alpha: f64) -> Alternatives {
    r_alts([Rotational::new(pm.normal, pf.normal, alpha)])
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
    let d = if c.relation == Coincident {
        0.0
    } else {
        c.value
    };
    let n = p.normal.into_inner();
    match fixed {
        Element::Point(pf) => side_residual(p.signed_distance(pf), d, c.side),
        Element::Line(lf) => {
            let df = lf.dir.into_inner();
            match c.relation {
                Coincident | Distance => angle_residual(&n, &df, FRAC_PI_2).max(side_residual(
                    p.signed_distance(&lf.point),
                    d,
                    c.side,
                )),
                Parallel => angle_residual(&n, &df, FRAC_PI_2),
                Perpendicular => parallel_residual(&n, &df, c.sense),
                Angle => angle_residual(&n, &df, c.value),
            }
        }
        Element::Plane(pf) => {
            let nf = pf.normal.into_inner();
            match c.relation {
                Coincident | Distance => parallel_residual(&n, &nf, c.sense).max(side_residual(
                    pf.signed_distance(&p.point),
                    d,
                    c.side,
                )),
                Parallel => parallel_residual(&n, &nf, c.sense),
                Perpendicular => angle_residual(&n, &nf, FRAC_PI_2),
                Angle => angle_residual(&n, &nf, c.value),
            }
        }
    }
}
