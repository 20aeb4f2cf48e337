//! The loops where the loci of constraints all on one mobile point meet,
//! built once for every rotation.

use nalgebra::{Rotation3, Vector3};

use arrayvec::ArrayVec;

use super::{intersect_into, Piece, Pieces, TransFail};
use crate::fundamental::{Locus, Translational};
use crate::tol::MAX_BRANCH_TRANSLATIONAL;

/// The translational intersection of two or more constraints all on one
/// mobile point `pm`, each a sphere or a cylinder of its positions and
/// one a cylinder (a reach and a clearance of a tool's tip): loops of a
/// space curve, the points where further quadrics cut them, or nothing.
/// The point's world position is `t + R·pm`, so at a rotation `R` the
/// loci are those at the identity moved by `pm − R·pm`, and so is their
/// intersection: each rotation moves the one built at the identity
/// instead of building it again.
#[derive(Debug, Clone)]
pub struct MovedLoops {
    /// The mobile point.
    pm: Vector3<f64>,
    /// The intersection at the identity.
    loops: Result<Pieces, TransFail>,
}

impl MovedLoops {
    /// The intersection of `trans`, where its constraints are as above.
    pub fn of(trans: &[Translational]) -> Option<Self> {
        if trans.len() < 2 {
            return None;
        }
        let point = |t: &Translational| match t {
            Translational::PointPoint { pm, .. } | Translational::PointLine { pm, .. } => {
                Some(pm.coords)
            }
            _ => None,
        };
        let pm = point(&trans[0])?;
        if !trans.iter().all(|t| point(t) == Some(pm)) {
            return None;
        }
        // Their loci at the identity, each a sphere or a cylinder (not a
        // point or a line, at a zero distance), one a cylinder.
        let identity = Rotation3::identity();
        let mut loci: ArrayVec<Locus, MAX_BRANCH_TRANSLATIONAL> = ArrayVec::new();
        for t in trans {
            loci.try_push(t.locus(&identity)).ok()?;
        }
        let quadric = |l: &Locus| matches!(l, Locus::Sphere { .. } | Locus::Cylinder { .. });
        let cylinder = |l: &Locus| matches!(l, Locus::Cylinder { .. });
        if !loci.iter().all(quadric) || !loci.iter().any(cylinder) {
            return None;
        }
        let mut pieces = Pieces::new();
        let loops = intersect_into(loci.iter().copied(), &mut pieces).map(|()| pieces);
        // Loops and points move with the loci (a line's or a plane's
        // origin, nearest the world's, would not).
        let moves = |p: &Piece| matches!(p, Piece::Curve(_) | Piece::Point(_));
        match &loops {
            Ok(pieces) if !pieces.iter().all(moves) => None,
            _ => Some(MovedLoops { pm, loops }),
        }
    }

    /// The intersection at rotation `r`, written into `out` (cleared
    /// first).
    pub fn at(&self, r: &Rotation3<f64>, out: &mut Pieces) -> Result<(), TransFail> {
        out.clear();
        let pieces = self.loops.as_ref().map_err(|e| *e)?;
        let v = self.pm - r * self.pm;
        out.extend(pieces.iter().map(|p| match p {
            Piece::Curve(c) => Piece::Curve(c.moved(&v)),
            Piece::Point(x) => Piece::Point(x + v),
            other => *other,
        }));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Line, Plane};
    use crate::translation::distance_to;
    use nalgebra::{Point3, Unit};

    /// A tip `pm` 1.2 from a fixed point and 0.5 from a fixed line that
    /// passes 0.3 from it: two loops of a space curve.
    fn reach_and_clearance(pm: Point3<f64>) -> Vec<Translational> {
        let lf = Line::new(Point3::new(0.3, 0.0, 0.0), Vector3::new(0.2, 1.0, 0.1)).unwrap();
        vec![
            Translational::PointPoint {
                pm,
                pf: Point3::origin(),
                r: 1.2,
            },
            Translational::PointLine { pm, lf, r: 0.5 },
        ]
    }

    /// At every rotation the moved loops are as many as the loci's own
    /// intersection has, and every point of them is on every locus there.
    #[test]
    fn the_moved_loops_are_the_loops_of_the_loci_at_each_rotation() {
        let trans = reach_and_clearance(Point3::new(0.4, -0.2, 0.7));
        let loops = MovedLoops::of(&trans).expect("two loops");
        assert_eq!(loops.loops.as_ref().map(|l| l.len()), Ok(2));
        let (mut moved, mut fresh) = (Pieces::new(), Pieces::new());
        for k in 0..50 {
            let axis = Unit::new_normalize(Vector3::new(
                (0.7 * k as f64).sin(),
                (1.1 * k as f64).cos(),
                0.3 + 0.01 * k as f64,
            ));
            let r = Rotation3::from_axis_angle(&axis, 0.37 * k as f64 - 3.0);
            loops.at(&r, &mut moved).unwrap();
            intersect_into(trans.iter().map(|t| t.locus(&r)), &mut fresh).unwrap();
            assert_eq!(moved.len(), fresh.len(), "rotation {k}");
            for piece in &moved {
                for i in 0..16 {
                    let p = piece.at(&[-3.0 + 0.4 * i as f64]);
                    for t in &trans {
                        let miss = distance_to(&t.locus(&r), &p);
                        assert!(miss < 1e-12, "rotation {k}: {miss:e}");
                    }
                }
            }
        }
    }

    /// Constraints on two points, on a plane, or on spheres alone (whose
    /// intersection has an origin that does not move with the loci) are
    /// intersected at each rotation as before.
    #[test]
    fn only_loops_of_one_point_are_moved() {
        let mut two = reach_and_clearance(Point3::new(0.4, -0.2, 0.7));
        if let Translational::PointLine { pm, .. } = &mut two[1] {
            *pm = Point3::new(0.4, -0.2, 0.6);
        }
        assert!(MovedLoops::of(&two).is_none());
        let pm = Point3::new(0.1, 0.2, 0.3);
        let plane = |n: Vector3<f64>| Translational::PointPlane {
            pm,
            pf: Plane::new(Point3::origin(), n).unwrap(),
        };
        assert!(MovedLoops::of(&[plane(Vector3::x()), plane(Vector3::y())]).is_none());
        assert!(MovedLoops::of(&reach_and_clearance(pm)[..1]).is_none());
        let sphere = |c: [f64; 3]| Translational::PointPoint {
            pm,
            pf: Point3::from(c),
            r: 1.0,
        };
        assert!(MovedLoops::of(&[sphere([0.0; 3]), sphere([1.0, 0.0, 0.0])]).is_none());
        let mut on_plane = reach_and_clearance(pm);
        on_plane.push(plane(Vector3::z()));
        assert!(MovedLoops::of(&on_plane).is_none());
    }
}
