//! Near-degenerate input (DESIGN.md 3.9): directions within a small angle
//! of parallel, antiparallel or perpendicular to each other, and angle
//! values near 0, π/2 or π, but not at them. The rewriting rules decide
//! "parallel or not" with a tolerance and then treat such a set as if it
//! were exactly degenerate: what they return verifies, but solutions of
//! the exact set can be missing. Such a solve is completed by the numeric
//! stage on every branch, and its answer does not claim completeness.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::Vector3;

use crate::catalogue::Relation;
use crate::geometry::Element;
use crate::solver::Problem;

/// Offsets (radians) from a special angle above this are not rounding: a
/// direction normalised in double precision, moved by a few rigid
/// transforms, stays within 1e-15 of where it was.
const ROUNDING: f64 = 1e-14;

/// Offsets below this are within the rules' angular tolerances' reach
/// (their decisions, or the conditioning they leave, differ from the exact
/// set's): ten times the largest angular tolerance of the rules.
const NEAR: f64 = 1e-6;

/// How far `a` (radians) is from 0, π/2 or π.
fn off_special(a: f64) -> f64 {
    a.abs().min((a - FRAC_PI_2).abs()).min((a - PI).abs())
}

/// The characteristic direction of an element (none for a point).
fn direction(e: &Element) -> Option<Vector3<f64>> {
    match e {
        Element::Point(_) => None,
        Element::Line(l) => Some(l.dir.into_inner()),
        Element::Plane(p) => Some(p.normal.into_inner()),
    }
}

/// How far two unit vectors are from parallel, antiparallel or
/// perpendicular (radians, to first order: the sine of the offset).
fn off_special_pair(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().min(a.dot(b).abs())
}

/// The smallest offset from a degenerate configuration that is neither
/// rounding nor clear of the rules' tolerances, if the problem has one:
/// between two mobile directions, two fixed directions, or an angle value
/// and a special angle. (No allocation: it runs on every solve of two
/// constraints or more.)
pub(in crate::solver) fn near_degenerate(problem: &Problem) -> Option<f64> {
    let near = |o: f64| (ROUNDING..NEAR).contains(&o).then_some(o);
    let mut found: Option<f64> = None;
    let mut note = |o: Option<f64>| {
        if let Some(o) = o {
            found = Some(found.map_or(o, |f| f.min(o)));
        }
    };
    for c in &problem.constraints {
        if c.relation == Relation::Angle {
            note(near(off_special(c.value)));
        }
    }
    for els in [&problem.mobile, &problem.fixed] {
        for (i, a) in els.iter().enumerate() {
            let Some(a) = direction(a) else { continue };
            for b in els[i + 1..].iter().filter_map(direction) {
                note(near(off_special_pair(&a, &b)));
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::Constraint;
    use crate::geometry::{Line, Plane};
    use nalgebra::Point3;

    fn two_planes(tilt: f64) -> Problem {
        let p = |n: Vector3<f64>| Element::Plane(Plane::new(Point3::origin(), n).unwrap());
        Problem {
            mobile: vec![
                p(Vector3::z()),
                p(Vector3::new(tilt.sin(), 0.0, tilt.cos())),
            ],
            fixed: vec![
                Element::Line(Line::new(Point3::origin(), Vector3::x()).unwrap()),
                p(Vector3::z()),
            ],
            constraints: vec![
                Constraint::new(Relation::Coincident, 0, 1, 0.0),
                Constraint::new(Relation::Angle, 1, 0, FRAC_PI_2),
            ],
        }
    }

    #[test]
    fn faces_a_micro_radian_from_parallel_are_near_degenerate() {
        let o = near_degenerate(&two_planes(3e-8)).unwrap();
        assert!((o - 3e-8).abs() < 1e-12, "{o:e}");
    }

    #[test]
    fn exactly_parallel_faces_and_rounding_are_not() {
        assert_eq!(near_degenerate(&two_planes(0.0)), None);
        assert_eq!(near_degenerate(&two_planes(1e-16)), None);
        assert_eq!(near_degenerate(&two_planes(0.3)), None);
    }

    #[test]
    fn an_angle_value_near_a_right_angle_is_near_degenerate() {
        let mut pb = two_planes(0.3);
        pb.constraints[1].value = FRAC_PI_2 + 2e-9;
        assert!(near_degenerate(&pb).is_some());
    }
}
