//! Geometric elements: points, lines and planes on nalgebra.
//!
//! Mobile elements are expressed in the mobile object's frame, fixed elements
//! in the world frame. Lengths are metres.

use nalgebra::{Isometry3, Point3, Rotation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::tol;

/// A unit direction or normal vector.
pub type Dir = Unit<Vector3<f64>>;

/// Why an element could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A coordinate was NaN or infinite. Fix: send finite numbers.
    #[error("{what} has a non-finite component ({value:?})")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The offending vector.
        value: [f64; 3],
    },
    /// A direction or normal had (near) zero length and cannot be normalised.
    /// Fix: give a non-zero vector.
    #[error("{what} has zero length (norm {norm:e})")]
    ZeroVector {
        /// Which quantity.
        what: &'static str,
        /// Its norm.
        norm: f64,
    },
}

/// Normalises `v`, rejecting NaN, infinite and zero vectors.
pub fn unit(what: &'static str, v: Vector3<f64>) -> Result<Dir, GeometryError> {
    finite(what, &v)?;
    let n2 = v.norm_squared();
    if n2 < tol::ZERO_NORM_SQ {
        return Err(GeometryError::ZeroVector {
            what,
            norm: n2.sqrt(),
        });
    }
    // Scale first so that huge components (1e300) do not overflow the norm.
    let scaled = v / v.amax();
    Ok(Unit::new_normalize(scaled))
}

/// Checks that every component of `v` is finite.
pub fn finite(what: &'static str, v: &Vector3<f64>) -> Result<(), GeometryError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(GeometryError::NonFinite {
            what,
            value: [v.x, v.y, v.z],
        })
    }
}

/// A line: a point on it and its unit direction (the direction's sense
/// matters for angle constraints).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Line {
    /// A point on the line (metres).
    pub point: Point3<f64>,
    /// Unit direction.
    pub dir: Dir,
}

/// A plane: a point on it and its unit normal (the normal's sense matters
/// for angles and signed distances).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// A point on the plane (metres).
    pub point: Point3<f64>,
    /// Unit normal.
    pub normal: Dir,
}

impl Line {
    /// Builds a line, rejecting non-finite points and zero directions.
    pub fn new(point: Point3<f64>, dir: Vector3<f64>) -> Result<Self, GeometryError> {
        finite("line point", &point.coords)?;
        Ok(Line {
            point,
            dir: unit("line direction", dir)?,
        })
    }

    /// Distance (metres) from `p` to the line.
    pub fn distance_to(&self, p: &Point3<f64>) -> f64 {
        (p - self.point).cross(&self.dir).norm()
    }

    /// The foot of the perpendicular from `o` to the line, as an offset
    /// from `o`.
    pub fn foot_from(&self, o: &Vector3<f64>) -> Vector3<f64> {
        let (p, d) = (self.point.coords - o, self.dir.into_inner());
        p - d * d.dot(&p)
    }

    /// The line moved by `iso`.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Line {
        Line {
            point: iso * self.point,
            dir: iso.rotation * self.dir,
        }
    }
}

impl Plane {
    /// Builds a plane, rejecting non-finite points and zero normals.
    pub fn new(point: Point3<f64>, normal: Vector3<f64>) -> Result<Self, GeometryError> {
        finite("plane point", &point.coords)?;
        Ok(Plane {
            point,
            normal: unit("plane normal", normal)?,
        })
    }

    /// Signed distance (metres) from the plane to `p`, positive on the side
    /// the normal points to.
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        (p - self.point).dot(&self.normal)
    }

    /// The same plane shifted by `offset` metres along its normal.
    pub fn offset(&self, offset: f64) -> Plane {
        Plane {
            point: self.point + self.normal.into_inner() * offset,
            normal: self.normal,
        }
    }

    /// The foot of the perpendicular from `o` to the plane, as an offset
    /// from `o`.
    pub fn foot_from(&self, o: &Vector3<f64>) -> Vector3<f64> {
        let n = self.normal.into_inner();
        n * n.dot(&(self.point.coords - o))
    }

    /// The plane moved by `iso`.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Plane {
        Plane {
            point: iso * self.point,
            normal: iso.rotation * self.normal,
        }
    }
}

/// The kind of a geometric element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementKind {
    /// A point.
    Point,
    /// A line.
    Line,
    /// A plane.
    Plane,
}

impl std::fmt::Display for ElementKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ElementKind::Point => "point",
            ElementKind::Line => "line",
            ElementKind::Plane => "plane",
        })
    }
}

/// A point, line or plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Element {
    /// A point (metres).
    Point(Point3<f64>),
    /// A line.
    Line(Line),
    /// A plane.
    Plane(Plane),
}

impl Element {
    /// Its kind.
    pub fn kind(&self) -> ElementKind {
        match self {
            Element::Point(_) => ElementKind::Point,
            Element::Line(_) => ElementKind::Line,
            Element::Plane(_) => ElementKind::Plane,
        }
    }

    /// Its point: the point itself, or the given point of a line or plane.
    pub fn anchor(&self) -> Point3<f64> {
        match self {
            Element::Point(p) => *p,
            Element::Line(l) => l.point,
            Element::Plane(p) => p.point,
        }
    }

    /// The element with every length multiplied by `s` (its point moved
    /// toward the origin, its direction or normal kept).
    pub fn scaled(&self, s: f64) -> Element {
        let point = |p: &Point3<f64>| Point3::from(p.coords * s);
        match self {
            Element::Point(p) => Element::Point(point(p)),
            Element::Line(l) => Element::Line(Line {
                point: point(&l.point),
                ..*l
            }),
            Element::Plane(p) => Element::Plane(Plane {
                point: point(&p.point),
                ..*p
            }),
        }
    }

    /// The element moved by `iso`.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Element {
        match self {
            Element::Point(p) => Element::Point(iso * p),
            Element::Line(l) => Element::Line(l.transformed(iso)),
            Element::Plane(p) => Element::Plane(p.transformed(iso)),
        }
    }

    /// The element moved by the pose `(r, t)`: a point `p` goes to `r p + t`.
    pub fn moved(&self, r: &Rotation3<f64>, t: &Vector3<f64>) -> Element {
        let point = |p: &Point3<f64>| Point3::from(r * p.coords + t);
        match self {
            Element::Point(p) => Element::Point(point(p)),
            Element::Line(l) => Element::Line(Line {
                point: point(&l.point),
                dir: Unit::new_unchecked(r * l.dir.into_inner()),
            }),
            Element::Plane(p) => Element::Plane(Plane {
                point: point(&p.point),
                normal: Unit::new_unchecked(r * p.normal.into_inner()),
            }),
        }
    }
}

/// [`angle_between`] takes atan by its series `x − x³/3 + x⁵/5` where
/// `x² = tan²` (or `cot²`) is below this: the next term, `x⁷/7`, is then
/// below 1.5e-19 of the result, under a double's rounding.
const ATAN_SERIES_RATIO: f64 = 1e-6;

/// The angle (radians, in [0, π]) between two vectors, well conditioned
/// near 0 and π.
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let (s2, c) = (a.cross(b).norm_squared(), a.dot(b));
    let c2 = c * c;
    // Near 0, π/2 and π (where constraints hold, so where verification
    // looks), atan by its series: exact to rounding, cheaper than atan2.
    // From squares: the square root runs beside the polynomial.
    let atan_small = |x2: f64| x2.sqrt() * (1.0 - x2 * (1.0 / 3.0 - x2 * 0.2));
    if s2 < ATAN_SERIES_RATIO * c2 {
        let t = atan_small(s2 / c2);
        if c > 0.0 {
            t
        } else {
            PI - t
        }
    } else if c2 < ATAN_SERIES_RATIO * s2 {
        let t = atan_small(c2 / s2);
        if c > 0.0 {
            FRAC_PI_2 - t
        } else {
            FRAC_PI_2 + t
        }
    } else {
        s2.sqrt().atan2(c)
    }
}

/// A unit vector perpendicular to `v`.
pub fn any_perpendicular(v: &Dir) -> Dir {
    let a = if v.x.abs() < 0.6 {
        Vector3::x()
    } else if v.y.abs() < 0.6 {
        Vector3::y()
    } else {
        Vector3::z()
    };
    Unit::new_normalize(v.cross(&a))
}

/// The rotation of least angle taking `from` to `to` (a half turn about a
/// perpendicular axis when they are opposite).
pub fn rotation_between(from: &Dir, to: &Dir) -> Rotation3<f64> {
    let c = from.dot(to);
    if c > -0.9 {
        // Rodrigues in closed form (no trigonometry): R = c I + [v]× + v vᵀ/(1 + c)
        // with v = from × to; well conditioned away from opposite vectors.
        let v = from.cross(to);
        let k = 1.0 / (1.0 + c);
        return Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            c + k * v.x * v.x,
            k * v.x * v.y - v.z,
            k * v.x * v.z + v.y,
            k * v.x * v.y + v.z,
            c + k * v.y * v.y,
            k * v.y * v.z - v.x,
            k * v.x * v.z - v.y,
            k * v.y * v.z + v.x,
            c + k * v.z * v.z,
        ));
    }
    match Rotation3::rotation_between(from, to) {
        Some(r) if r.matrix().iter().all(|x| x.is_finite()) => r,
        _ => {
            if from.dot(to) > 0.0 {
                Rotation3::identity()
            } else {
                Rotation3::from_axis_angle(&any_perpendicular(from), std::f64::consts::PI)
            }
        }
    }
}

/// Rotation by `angle` radians about `axis`.
pub fn rot(axis: &Dir, angle: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(axis, angle)
}

/// Converts a rotation matrix to a unit quaternion.
pub fn quat(r: &Rotation3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(r)
}

/// Two unit vectors `e1`, `e2` completing `n` to a right-handed orthonormal
/// frame (`e1 × e2 = n`).
pub fn plane_basis(n: &Dir) -> (Vector3<f64>, Vector3<f64>) {
    let e1 = any_perpendicular(n).into_inner();
    let e2 = n.cross(&e1);
    (e1, e2)
}

/// The angle (radians) of the rotation between two orientations, accurate
/// near zero (unlike `acos` of the trace).
pub fn rotation_distance(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let q = a.inverse() * b;
    2.0 * q.imag().norm().atan2(q.scalar().abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_and_nan_directions_are_rejected() {
        assert!(matches!(
            Line::new(Point3::origin(), Vector3::zeros()),
            Err(GeometryError::ZeroVector { .. })
        ));
        assert!(matches!(
            Plane::new(Point3::new(f64::NAN, 0.0, 0.0), Vector3::z()),
            Err(GeometryError::NonFinite { .. })
        ));
    }

    #[test]
    fn huge_directions_normalise_without_overflow() {
        // Regression (found by tests/fuzz.rs): 1e300 overflowed the norm and
        // gave a zero "unit" vector.
        let l = Line::new(Point3::origin(), Vector3::new(1e300, 0.0, 0.0)).unwrap();
        assert!((l.dir.into_inner() - Vector3::x()).norm() < 1e-15);
    }

    #[test]
    fn rotation_between_takes_one_vector_to_the_other_by_the_least_angle() {
        for k in 0..2000 {
            let t = k as f64 * 0.37;
            let a = Unit::new_normalize(Vector3::new(t.sin(), (2.0 * t).cos(), 0.3 + t.cos()));
            let b = Unit::new_normalize(Vector3::new(
                (1.3 * t).cos(),
                t.sin() - 0.2,
                (0.7 * t).sin(),
            ));
            let r = rotation_between(&a, &b);
            assert!((r * a.into_inner() - b.into_inner()).norm() < 1e-14);
            assert!(
                (r.matrix() * r.matrix().transpose() - nalgebra::Matrix3::identity()).norm()
                    < 1e-14
            );
            assert!((r.angle() - angle_between(&a, &b)).abs() < 1e-12);
        }
    }

    #[test]
    fn rotation_between_opposite_vectors_is_a_half_turn() {
        let a = Vector3::z_axis();
        let b = -Vector3::z_axis();
        let r = rotation_between(&a, &b);
        assert!((r * a.into_inner() - b.into_inner()).norm() < 1e-12);
    }

    #[test]
    fn angle_between_matches_atan2_across_its_fast_paths() {
        for k in 0..20000 {
            let th = std::f64::consts::PI * k as f64 / 20000.0;
            let th = th + 1e-7 * (k as f64 * 0.37).sin();
            let a = Vector3::new(0.3, -0.5, 0.8).normalize() * 2.5;
            let b = Rotation3::from_axis_angle(&Unit::new_normalize(a.cross(&Vector3::z())), th)
                * a
                * 0.7;
            let reference = a.cross(&b).norm().atan2(a.dot(&b));
            assert!((angle_between(&a, &b) - reference).abs() < 9e-16, "θ {th}");
        }
    }

    #[test]
    fn angle_between_is_accurate_near_zero() {
        let a = Vector3::new(1.0, 0.0, 0.0);
        let b = Vector3::new(1.0, 1e-12, 0.0);
        assert!((angle_between(&a, &b) - 1e-12).abs() < 1e-20);
    }
}
