//! The loops where the loci of constraints all on one mobile point meet,
//! built once for every rotation.

use nalgebra::{Rotation3, Vector3};

use super::{intersect_into, Piece, Pieces};
use crate::fundamental::Translational;

/// The translational intersection of two or more constraints all on one
/// mobile point `pm`, where it is loops of a space curve (a reach and a
/// clearance of a tool's tip). The point's world position is `t + R·pm`,
/// so at a rotation `R` the loci are those at the identity moved by
/// `pm − R·pm`, and so are their loops: each rotation moves the loops
/// built at the identity instead of building them again.
#[derive(Debug, Clone)]
pub struct MovedLoops {
    /// The mobile point.
    pm: Vector3<f64>,
    /// The loops at the identity.
    loops: Pieces,
}

impl MovedLoops {
    /// The loops of `trans`, where there are two constraints or more, all
    /// on one mobile point, and their loci meet in loops.
    pub fn of(trans: &[Translational]) -> Option<Self> {
        if trans.len() < 2 {
            return None;
        }
        let point = |t: &Translational| match t {
            Translational::PointPoint { pm, .. }
            | Translational::PointLine { pm, .. }
            | Translational::PointPlane { pm, .. } => Some(pm.coords),
            Translational::LinePoint { .. } | Translational::PlanePoint { .. } => None,
        };
        let pm = point(&trans[0])?;
        if !trans.iter().all(|t| point(t) == Some(pm)) {
            return None;
        }
        let mut loops = Pieces::new();
        let identity = Rotation3::identity();
        intersect_into(trans.iter().map(|t| t.locus(&identity)), &mut loops).ok()?;
        let curves = !loops.is_empty() && loops.iter().all(|p| matches!(p, Piece::Curve(_)));
        curves.then_some(MovedLoops { pm, loops })
    }

    /// The loops at rotation `r`, written into `out` (cleared first).
    pub fn at(&self, r: &Rotation3<f64>, out: &mut Pieces) {
        let v = self.pm - r * self.pm;
        out.clear();
        out.extend(self.loops.iter().map(|p| match p {
            Piece::Curve(c) => Piece::Curve(c.moved(&v)),
            other => *other,
        }));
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
        assert_eq!(loops.loops.len(), 2);
        let (mut moved, mut fresh) = (Pieces::new(), Pieces::new());
        for k in 0..50 {
            let axis = Unit::new_normalize(Vector3::new(
                (0.7 * k as f64).sin(),
                (1.1 * k as f64).cos(),
                0.3 + 0.01 * k as f64,
            ));
            let r = Rotation3::from_axis_angle(&axis, 0.37 * k as f64 - 3.0);
            loops.at(&r, &mut moved);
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

    /// Constraints on two points, or loci that meet in no loop, are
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
    }
}
