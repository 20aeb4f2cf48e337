//! Sequential pinning (DESIGN.md 3.8): the paper's sequential idea carried
//! to the points of the mobile object.
//!
//! The world position `w = R q + t` of a mobile point `q` is constrained by
//! its own translational constraints (a fixed point, line, plane, sphere or
//! cylinder each) and, once another mobile point `p` is pinned at a fixed
//! point `a`, by rigidity: `w` lies on the sphere about `a` of radius
//! `|q − p|`. None of these loci depends on the rotation, so their
//! intersection is found in closed form, as for a translation
//! ([`crate::translation::intersect_into`]):
//! - finitely many points (sphere ∩ line, three spheres, sphere ∩ sphere ∩
//!   plane, …): `q` is pinned, one branch per point;
//! - nothing: the constraints are incompatible, and the minimal subset of
//!   them that already fails is named;
//! - a curve or a surface (sphere ∩ plane, one sphere): nothing is
//!   concluded here; the pairwise rules turn it into an angle.
//!
//! Once two points are pinned, the pairwise rule "two pinned points" leaves a
//! rotation about their axis, and a third point is pinned the same way (its
//! rigidity spheres about both meet in a circle).

use arrayvec::ArrayVec;
use nalgebra::{Point3, Rotation3};
use smallvec::SmallVec;

use super::rules::{mobile_point, same_point};
use crate::fundamental::{Locus, Sources, Tagged, Translational};
use crate::tol::LINEAR_EPS;
use crate::translation::{
    conflict_gap, intersect_into, minimal_conflict, Piece, Pieces, TransFail,
};

/// Most loci on one mobile point considered at once (its own constraints
/// and the rigidity spheres).
const MAX_LOCI: usize = 12;

/// What sequential pinning found for one mobile point.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)] // returned by value, without allocation, as `Rule` is
pub(super) enum Pinning {
    /// No point can be pinned (or found incompatible).
    None,
    /// Mobile point `point` is at one of `at` (world frame): its own
    /// constraints `remove` (indices into the branch's translational
    /// constraints) are replaced by a coincidence with each, one branch
    /// each.
    Pinned {
        /// The mobile point (mobile frame).
        point: Point3<f64>,
        /// Its possible world positions.
        at: ArrayVec<Point3<f64>, 8>,
        /// The constraints it replaces.
        remove: SmallVec<[usize; 4]>,
        /// The input constraints behind the pin.
        src: Sources,
    },
    /// The loci on one point do not meet: `conflict` is a minimal set of
    /// input constraints that already fails.
    Incompatible {
        /// The minimal conflicting input constraints.
        conflict: Sources,
        /// Why.
        reason: String,
        /// How far apart (metres) the loci of the conflict are, when it
        /// holds two or three ([`conflict_gap`]; 0 for more).
        miss: f64,
    },
}

/// The locus of the world position of the constraint's mobile point.
fn world_locus(t: &Translational) -> Locus {
    let mut at_origin = *t;
    match &mut at_origin {
        Translational::PointPoint { pm, .. }
        | Translational::PointLine { pm, .. }
        | Translational::PointPlane { pm, .. } => *pm = Point3::origin(),
        _ => {}
    }
    at_origin.locus(&Rotation3::identity())
}

/// A mobile point pinned at a world point by a coincidence.
#[derive(Debug, Clone, Copy)]
struct Pin {
    /// The mobile point (mobile frame).
    point: Point3<f64>,
    /// Where it is (world frame).
    at: Point3<f64>,
    /// The coincidence's input constraints.
    src: Sources,
}

/// The pin a translational constraint makes, if it is a coincidence.
fn pin_of(t: &Tagged<Translational>) -> Option<Pin> {
    match t.c {
        Translational::PointPoint { pm, pf, r } if r < LINEAR_EPS => Some(Pin {
            point: pm,
            at: pf,
            src: t.src,
        }),
        _ => None,
    }
}

/// The loci on one mobile point, each with the input constraints behind it.
type Loci = ArrayVec<(Locus, Sources), MAX_LOCI>;

/// Looks for a mobile point that its loci pin, or that they cannot hold.
pub(super) fn pin_points(trans: &[Tagged<Translational>]) -> Pinning {
    if trans.len() < 2 {
        // One constraint is its own locus: nothing to intersect.
        return Pinning::None;
    }
    let pins: SmallVec<[Pin; 4]> = trans.iter().filter_map(pin_of).collect();
    for (i, t) in trans.iter().enumerate() {
        let Some(q) = mobile_point(&t.c) else {
            continue;
        };
        // Each point once, at its first constraint; pinned points are done.
        let first = trans[..i]
            .iter()
            .any(|o| mobile_point(&o.c).is_some_and(|p| same_point(&p, &q)));
        if first || pins.iter().any(|pin| same_point(&pin.point, &q)) {
            continue;
        }
        let own: SmallVec<[usize; 4]> = (i..trans.len())
            .filter(|&k| mobile_point(&trans[k].c).is_some_and(|p| same_point(&p, &q)))
            .collect();
        if own.len() + pins.len() < 2 {
            continue;
        }
        let mut loci = Loci::new();
        for &k in &own {
            if loci
                .try_push((world_locus(&trans[k].c), trans[k].src))
                .is_err()
            {
                return Pinning::None;
            }
        }
        for pin in &pins {
            let sphere = Locus::Sphere {
                c: pin.at.coords,
                r: (q - pin.point).norm(),
            };
            if loci.try_push((sphere, pin.src)).is_err() {
                return Pinning::None;
            }
        }
        if crosses_in_a_curve(&loci) {
            continue;
        }
        match meet(&loci) {
            Ok(at) if !at.is_empty() && at.iter().all(|x| matches!(x, Piece::Point(_))) => {
                let src = loci.iter().fold(Sources::default(), |s, l| s.union(&l.1));
                let at = at
                    .iter()
                    .filter_map(|x| match x {
                        Piece::Point(w) => Some(Point3::from(*w)),
                        _ => None,
                    })
                    .collect();
                return Pinning::Pinned {
                    point: q,
                    at,
                    remove: own,
                    src,
                };
            }
            Ok(_) => {}
            Err(TransFail::Empty | TransFail::Inconsistent { .. }) => {
                let kept = minimal_conflict(&loci, |l| l.0);
                let miss = conflict_gap(&kept, |l| l.0);
                return Pinning::Incompatible {
                    conflict: kept.iter().fold(Sources::default(), |s, l| s.union(&l.1)),
                    reason: "the loci of one mobile point (its constraints, and spheres about the points already pinned) do not meet".into(),
                    miss,
                };
            }
            Err(_) => {}
        }
    }
    Pinning::None
}

/// Whether the loci are a sphere and a cylinder that surely cross in a
/// curve (neither pin the point nor miss): the sphere's distances from
/// the axis span `[δ − R, δ + R]` (`δ` its centre's), and the cylinder's
/// radius lies inside that by more than [`CROSSING_MARGIN`] of their sizes,
/// far from the tangencies where the cut is points or nothing (those, and
/// every other set, are intersected).
fn crosses_in_a_curve(loci: &[(Locus, Sources)]) -> bool {
    let (c, big, a, d, r) = match loci {
        [(Locus::Sphere { c, r: big }, _), (Locus::Cylinder { a, d, r }, _)]
        | [(Locus::Cylinder { a, d, r }, _), (Locus::Sphere { c, r: big }, _)] => (c, big, a, d, r),
        _ => return false,
    };
    let delta = (c - a).cross(d).norm();
    let margin = CROSSING_MARGIN * (big + r + delta);
    delta - big + margin < *r && *r < delta + big - margin
}

/// How far inside the span of its distances from the axis (a share of
/// the sizes) a sphere must cut a cylinder for [`crosses_in_a_curve`]:
/// far beyond the intersection's own tolerances (1e-8 of them).
const CROSSING_MARGIN: f64 = 1e-6;

/// The intersection of the loci.
fn meet(loci: &[(Locus, Sources)]) -> Result<Pieces, TransFail> {
    let mut out = Pieces::new();
    intersect_into(loci.iter().map(|l| l.0), &mut out).map(|()| out)
}

#[cfg(test)]
mod tests {
    //! Sequential pinning, one test per geometric case (DESIGN.md 3.8).
    use super::*;
    use crate::geometry::{Line, Plane};
    use nalgebra::Vector3;

    fn tag(c: Translational, i: usize) -> Tagged<Translational> {
        Tagged {
            c,
            src: Sources::one(i),
        }
    }

    /// Mobile point `pm` on fixed point `pf` (input constraint `i`).
    fn pinned(pm: Point3<f64>, pf: Point3<f64>, i: usize) -> Tagged<Translational> {
        tag(Translational::PointPoint { pm, pf, r: 0.0 }, i)
    }

    fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    fn pins(trans: &[Tagged<Translational>]) -> Vec<Point3<f64>> {
        match pin_points(trans) {
            Pinning::Pinned { at, .. } => at.to_vec(),
            other => panic!("not pinned: {other:?}"),
        }
    }

    /// A sphere and a cylinder said to cross in a curve do (their meet is
    /// loops of a space curve, never points or nothing); at the two
    /// tangencies, and just inside them, they are intersected instead.
    #[test]
    fn a_sphere_and_a_cylinder_said_to_cross_meet_in_loops() {
        use rand::{Rng, SeedableRng};
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut crossing = 0;
        for case in 0..2000 {
            let v = |g: &mut rand_chacha::ChaCha8Rng| {
                Vector3::new(
                    g.gen_range(-1.0..1.0),
                    g.gen_range(-1.0..1.0),
                    g.gen_range(-1.0..1.0),
                )
            };
            let (c, a, d) = (v(&mut g), v(&mut g), v(&mut g).normalize());
            let (big, r) = (g.gen_range(0.05..2.0), g.gen_range(0.05..2.0));
            let loci = [
                (Locus::Sphere { c, r: big }, Sources::one(0)),
                (Locus::Cylinder { a, d, r }, Sources::one(1)),
            ];
            if crosses_in_a_curve(&loci) {
                crossing += 1;
                let pieces = meet(&loci).unwrap_or_else(|e| panic!("case {case}: {e:?}"));
                assert!(!pieces.is_empty(), "case {case}");
                assert!(
                    pieces.iter().all(|p| matches!(p, Piece::Curve(_))),
                    "case {case}: {pieces:?}"
                );
            }
            // Tangent from outside and from inside, and 1e-9 within.
            let delta = (c - a).cross(&d).norm();
            for touch in [delta - big, delta + big].into_iter().filter(|&t| t > 0.01) {
                for off in [0.0, 1e-9, -1e-9] {
                    let tangent = [
                        loci[0],
                        (
                            Locus::Cylinder {
                                a,
                                d,
                                r: touch + off,
                            },
                            Sources::one(1),
                        ),
                    ];
                    assert!(!crosses_in_a_curve(&tangent), "case {case}");
                }
            }
        }
        assert!(crossing > 500, "{crossing} crossing of 2000");
    }

    #[test]
    fn sphere_line_a_pinned_point_and_a_point_on_a_line_pin_it_twice() {
        // P at the origin, Q one metre from P, on the line x = 0.6, z = 0.
        let trans = [
            pinned(p(0.0, 0.0, 0.0), p(0.0, 0.0, 0.0), 0),
            tag(
                Translational::PointLine {
                    pm: p(1.0, 0.0, 0.0),
                    lf: Line::new(p(0.6, 0.0, 0.0), Vector3::y()).unwrap(),
                    r: 0.0,
                },
                1,
            ),
        ];
        let mut at = pins(&trans);
        at.sort_by(|a, b| a.y.total_cmp(&b.y));
        assert!((at[0] - p(0.6, -0.8, 0.0)).norm() < 1e-12);
        assert!((at[1] - p(0.6, 0.8, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn sphere_sphere_sphere_three_distances_pin_a_point_twice() {
        let x = p(0.3, 0.2, 0.5);
        let trans: Vec<_> = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)]
            .iter()
            .enumerate()
            .map(|(i, c)| {
                tag(
                    Translational::PointPoint {
                        pm: p(0.1, 0.1, 0.1),
                        pf: *c,
                        r: (x - c).norm(),
                    },
                    i,
                )
            })
            .collect();
        let at = pins(&trans);
        assert_eq!(at.len(), 2);
        assert!(at.iter().any(|w| (w - x).norm() < 1e-9));
        assert!(at.iter().any(|w| (w - p(0.3, 0.2, -0.5)).norm() < 1e-9));
    }

    #[test]
    fn circle_plane_two_pinned_points_and_a_point_on_a_plane_pin_it_twice() {
        // P at the origin, Q at (2, 0, 0): S (at mobile (1, 1, 0)) turns on
        // a circle of radius 1 about the x axis, centre (1, 0, 0); the
        // plane z = 0.6 meets it twice.
        let plane = Plane::new(p(0.0, 0.0, 0.6), Vector3::z()).unwrap();
        let trans = [
            pinned(p(0.0, 0.0, 0.0), p(0.0, 0.0, 0.0), 0),
            pinned(p(2.0, 0.0, 0.0), p(2.0, 0.0, 0.0), 1),
            tag(
                Translational::PointPlane {
                    pm: p(1.0, 1.0, 0.0),
                    pf: plane,
                },
                2,
            ),
        ];
        let at = pins(&trans);
        assert_eq!(at.len(), 2);
        for w in at {
            assert!(
                (w.z - 0.6).abs() < 1e-12
                    && (w.x - 1.0).abs() < 1e-12
                    && (w.y.abs() - 0.8).abs() < 1e-12
            );
        }
    }

    #[test]
    fn sphere_plane_leaves_a_circle_and_pins_nothing() {
        let plane = Plane::new(p(0.0, 0.0, 0.6), Vector3::z()).unwrap();
        let trans = [
            pinned(p(0.0, 0.0, 0.0), p(0.0, 0.0, 0.0), 0),
            tag(
                Translational::PointPlane {
                    pm: p(1.0, 0.0, 0.0),
                    pf: plane,
                },
                1,
            ),
        ];
        assert!(matches!(pin_points(&trans), Pinning::None));
    }

    #[test]
    fn concentric_spheres_are_incompatible_and_only_they_are_named() {
        let trans = [
            tag(
                Translational::PointPoint {
                    pm: p(0.0, 0.0, 0.0),
                    pf: p(1.0, 2.0, 3.0),
                    r: 1.0,
                },
                0,
            ),
            tag(
                Translational::PointPoint {
                    pm: p(0.0, 0.0, 0.0),
                    pf: p(1.0, 2.0, 3.0),
                    r: 3.0,
                },
                1,
            ),
            tag(
                Translational::PointPlane {
                    pm: p(0.0, 0.0, 0.0),
                    pf: Plane::new(p(0.0, 0.0, 3.0), Vector3::z()).unwrap(),
                },
                2,
            ),
        ];
        let Pinning::Incompatible { conflict, miss, .. } = pin_points(&trans) else {
            panic!("not incompatible")
        };
        assert_eq!(conflict.indices(), vec![0, 1]);
        // Radii 1 m and 3 m about one centre: 2 m apart.
        assert!((miss - 2.0).abs() < 1e-12, "miss {miss}");
    }

    #[test]
    fn a_point_on_a_line_and_near_a_parallel_line_too_far_is_incompatible() {
        // On the z axis, and 1 m from a parallel line 3 m away.
        let trans = [
            tag(
                Translational::PointLine {
                    pm: p(0.0, 0.0, 0.0),
                    lf: Line::new(p(0.0, 0.0, 0.0), Vector3::z()).unwrap(),
                    r: 0.0,
                },
                0,
            ),
            tag(
                Translational::PointLine {
                    pm: p(0.0, 0.0, 0.0),
                    lf: Line::new(p(3.0, 0.0, 0.0), Vector3::z()).unwrap(),
                    r: 1.0,
                },
                1,
            ),
        ];
        let Pinning::Incompatible { conflict, miss, .. } = pin_points(&trans) else {
            panic!("not incompatible")
        };
        assert_eq!(conflict.indices(), vec![0, 1]);
        // The axis is 2 m from the cylinder about the other line.
        assert!((miss - 2.0).abs() < 1e-12, "miss {miss}");
    }
}
