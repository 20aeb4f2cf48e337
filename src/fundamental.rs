//! The fundamental constraints of the PMF method (paper §2.1): five
//! translational and one rotational, and the translational locus each one
//! defines for a fixed rotation.
//!
//! A pose is `(R, t)`: a mobile point `p` is at `R p + t` in the world frame.

use nalgebra::{Point3, Rotation3, Vector3};

use crate::geometry::{Dir, Line, Plane};

/// The input constraints (indices into the problem's constraint list) a
/// fundamental constraint was derived from: a bit set of
/// [`Sources::CAPACITY`] input constraints (which bounds the constraints
/// of one problem, the solver's `MAX_CONSTRAINTS`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sources(u64);

impl Sources {
    /// How many input constraints a provenance can name (the bits of its
    /// word).
    pub const CAPACITY: usize = u64::BITS as usize;

    /// Derived from input constraint `i` alone (`i < CAPACITY`; beyond it,
    /// from nothing).
    pub fn one(i: usize) -> Self {
        Sources(1u64.checked_shl(i as u32).unwrap_or(0))
    }

    /// Input constraints `0..n` (all of them when `n ≥ CAPACITY`).
    pub fn first(n: usize) -> Self {
        Sources(match 1u64.checked_shl(n as u32) {
            Some(bit) => bit - 1,
            None => u64::MAX,
        })
    }

    /// The union of two provenances.
    pub fn union(&self, other: &Sources) -> Sources {
        Sources(self.0 | other.0)
    }

    /// Whether input constraint `i` is among them.
    pub fn contains(&self, i: usize) -> bool {
        i < Self::CAPACITY && self.0 >> i & 1 == 1
    }

    /// The indices, ascending.
    pub fn indices(&self) -> Vec<usize> {
        self.iter().collect()
    }

    /// The indices, ascending, without allocating.
    pub fn iter(&self) -> impl Iterator<Item = usize> {
        let bits = self.0;
        (0..Self::CAPACITY).filter(move |i| bits >> i & 1 == 1)
    }
}

/// A pure translational fundamental constraint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Translational {
    /// `d(Pm, Pf, r)`: the mobile point is at distance `r` from the fixed point.
    PointPoint {
        /// Mobile point (mobile frame).
        pm: Point3<f64>,
        /// Fixed point (world frame).
        pf: Point3<f64>,
        /// Distance (metres, ≥ 0).
        r: f64,
    },
    /// `d(Pm, Lf, r)`: the mobile point is at distance `r` from the fixed line.
    PointLine {
        /// Mobile point (mobile frame).
        pm: Point3<f64>,
        /// Fixed line (world frame).
        lf: Line,
        /// Distance (metres, ≥ 0).
        r: f64,
    },
    /// `d(Pm, Πf, 0)`: the mobile point lies on the fixed plane.
    PointPlane {
        /// Mobile point (mobile frame).
        pm: Point3<f64>,
        /// Fixed plane (world frame).
        pf: Plane,
    },
    /// `d(Lm, Pf, r)`: the fixed point is at distance `r` from the mobile line.
    LinePoint {
        /// Mobile line (mobile frame).
        lm: Line,
        /// Fixed point (world frame).
        pf: Point3<f64>,
        /// Distance (metres, ≥ 0).
        r: f64,
    },
    /// `d(Πm, Pf, 0)`: the fixed point lies on the mobile plane.
    PlanePoint {
        /// Mobile plane (mobile frame).
        pm: Plane,
        /// Fixed point (world frame).
        pf: Point3<f64>,
    },
}

/// The rotational fundamental constraint `a(um, uf, α)`: `(R um)·uf = cos α`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotational {
    /// Mobile vector (mobile frame).
    pub um: Dir,
    /// Fixed vector (world frame).
    pub uf: Dir,
    /// Angle (radians, in [0, π]).
    pub alpha: f64,
}

impl Rotational {
    /// The constraint, normalised so that an angle of π becomes a parallelism
    /// (α = 0) with the fixed vector reversed.
    pub fn new(um: Dir, uf: Dir, alpha: f64) -> Self {
        if (alpha - std::f64::consts::PI).abs() < crate::tol::ANGULAR_EPS {
            Rotational {
                um,
                uf: -uf,
                alpha: 0.0,
            }
        } else {
            Rotational { um, uf, alpha }
        }
    }

    /// True when this is a parallelism (α = 0).
    pub fn is_parallel(&self) -> bool {
        self.alpha.abs() < crate::tol::ANGULAR_EPS
    }

    /// Signed residual `(R um)·uf − cos α` (dimensionless).
    pub fn residual(&self, r: &Rotation3<f64>) -> f64 {
        (r * self.um).dot(&self.uf) - self.alpha.cos()
    }
}

/// The kind of a translational locus or piece (sphere, line, circle…), for
/// reports and parameter names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LocusKind {
    /// Any translation.
    Free,
    /// A plane.
    Plane,
    /// A line.
    Line,
    /// A point.
    Point,
    /// A sphere.
    Sphere,
    /// A cylinder.
    Cylinder,
    /// A circle.
    Circle,
    /// An ellipse.
    Ellipse,
    /// A loop of the curve where a cylinder meets a sphere or another
    /// cylinder.
    Curve,
    /// A subspace described numerically, in a local chart (its DOF are the
    /// chart's, not the piece's).
    Numeric,
}

impl LocusKind {
    /// Degrees of freedom of a piece of this kind.
    pub fn dof(self) -> usize {
        match self {
            LocusKind::Free => 3,
            LocusKind::Plane | LocusKind::Sphere | LocusKind::Cylinder => 2,
            LocusKind::Line | LocusKind::Circle | LocusKind::Ellipse | LocusKind::Curve => 1,
            LocusKind::Point | LocusKind::Numeric => 0,
        }
    }
}

impl LocusKind {
    /// Its name in reports and on the wire (`snake_case`, as serialised).
    pub fn name(self) -> &'static str {
        match self {
            LocusKind::Free => "free",
            LocusKind::Plane => "plane",
            LocusKind::Line => "line",
            LocusKind::Point => "point",
            LocusKind::Sphere => "sphere",
            LocusKind::Cylinder => "cylinder",
            LocusKind::Circle => "circle",
            LocusKind::Ellipse => "ellipse",
            LocusKind::Curve => "curve",
            LocusKind::Numeric => "numeric chart",
        }
    }
}

impl std::fmt::Display for LocusKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A fundamental constraint with the input constraints it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Tagged<T> {
    /// The constraint.
    pub c: T,
    /// Where it came from.
    pub src: Sources,
}

/// The locus of the translation `t` that one translational constraint allows
/// for a fixed rotation (world frame, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Locus {
    /// `n·t = c`.
    Plane {
        /// Unit normal.
        n: Vector3<f64>,
        /// Offset.
        c: f64,
    },
    /// `t = p + s d`.
    Line {
        /// A point.
        p: Vector3<f64>,
        /// Unit direction.
        d: Vector3<f64>,
    },
    /// `t = p`.
    Point {
        /// The point.
        p: Vector3<f64>,
    },
    /// `|t − c| = r`.
    Sphere {
        /// Centre.
        c: Vector3<f64>,
        /// Radius (> 0).
        r: f64,
    },
    /// `dist(t, axis) = r`.
    Cylinder {
        /// A point on the axis.
        a: Vector3<f64>,
        /// Unit axis direction.
        d: Vector3<f64>,
        /// Radius (> 0).
        r: f64,
    },
}

impl Locus {
    /// Its kind: a single locus is its own piece of translations.
    pub fn kind(&self) -> LocusKind {
        match self {
            Locus::Plane { .. } => LocusKind::Plane,
            Locus::Line { .. } => LocusKind::Line,
            Locus::Point { .. } => LocusKind::Point,
            Locus::Sphere { .. } => LocusKind::Sphere,
            Locus::Cylinder { .. } => LocusKind::Cylinder,
        }
    }
}

impl Translational {
    /// The locus of `t` for rotation `rot`.
    pub fn locus(&self, rot: &Rotation3<f64>) -> Locus {
        let eps = crate::tol::LINEAR_EPS;
        match *self {
            Translational::PointPoint { pm, pf, r } => {
                let c = pf.coords - rot * pm.coords;
                if r < eps {
                    Locus::Point { p: c }
                } else {
                    Locus::Sphere { c, r }
                }
            }
            Translational::PointLine { pm, lf, r } => {
                let a = lf.point.coords - rot * pm.coords;
                if r < eps {
                    Locus::Line {
                        p: a,
                        d: lf.dir.into_inner(),
                    }
                } else {
                    Locus::Cylinder {
                        a,
                        d: lf.dir.into_inner(),
                        r,
                    }
                }
            }
            Translational::PointPlane { pm, pf } => {
                let n = pf.normal.into_inner();
                Locus::Plane {
                    n,
                    c: n.dot(&(pf.point.coords - rot * pm.coords)),
                }
            }
            Translational::LinePoint { lm, pf, r } => {
                let a = pf.coords - rot * lm.point.coords;
                let d = rot * lm.dir.into_inner();
                if r < eps {
                    Locus::Line { p: a, d }
                } else {
                    Locus::Cylinder { a, d, r }
                }
            }
            Translational::PlanePoint { pm, pf } => {
                let n = rot * pm.normal.into_inner();
                Locus::Plane {
                    n,
                    c: n.dot(&(pf.coords - rot * pm.point.coords)),
                }
            }
        }
    }

    /// The same constraint with the roles of the objects exchanged: it
    /// holds at pose `(R, t)` exactly when this one holds at the inverse
    /// pose `(Rᵀ, −Rᵀt)`, which places the fixed object in the mobile one's
    /// frame. A point on a plane becomes a plane through a point, a point
    /// near a line a line near a point; a fixed direction becomes a
    /// mobile one, so what turns with `R` here is still there.
    pub fn exchanged(&self) -> Translational {
        match *self {
            Translational::PointPoint { pm, pf, r } => {
                Translational::PointPoint { pm: pf, pf: pm, r }
            }
            Translational::PointLine { pm, lf, r } => {
                Translational::LinePoint { lm: lf, pf: pm, r }
            }
            Translational::LinePoint { lm, pf, r } => {
                Translational::PointLine { pm: pf, lf: lm, r }
            }
            Translational::PointPlane { pm, pf } => Translational::PlanePoint { pm: pf, pf: pm },
            Translational::PlanePoint { pm, pf } => Translational::PointPlane { pm: pf, pf: pm },
        }
    }

    /// The same constraint with the mobile object's frame moved by `−m`
    /// and the fixed object's by `−f`, each line's and plane's point taken
    /// nearest its frame's new origin: it holds at `(R, t)` exactly when
    /// this one holds at `(R, t − R m + f)`, so at the same rotations.
    pub fn shifted(&self, m: &Vector3<f64>, f: &Vector3<f64>) -> Translational {
        let point = |p: &Point3<f64>, by: &Vector3<f64>| Point3::from(p.coords - by);
        let line = |l: &Line, by: &Vector3<f64>| Line {
            point: Point3::from(l.foot_from(by)),
            dir: l.dir,
        };
        let plane = |pl: &Plane, by: &Vector3<f64>| Plane {
            point: Point3::from(pl.foot_from(by)),
            normal: pl.normal,
        };
        match *self {
            Translational::PointPoint { pm, pf, r } => Translational::PointPoint {
                pm: point(&pm, m),
                pf: point(&pf, f),
                r,
            },
            Translational::PointLine { pm, lf, r } => Translational::PointLine {
                pm: point(&pm, m),
                lf: line(&lf, f),
                r,
            },
            Translational::LinePoint { lm, pf, r } => Translational::LinePoint {
                lm: line(&lm, m),
                pf: point(&pf, f),
                r,
            },
            Translational::PointPlane { pm, pf } => Translational::PointPlane {
                pm: point(&pm, m),
                pf: plane(&pf, f),
            },
            Translational::PlanePoint { pm, pf } => Translational::PlanePoint {
                pm: plane(&pm, m),
                pf: point(&pf, f),
            },
        }
    }

    /// The kind of [`Self::locus`] (the same at every rotation).
    pub fn locus_kind(&self) -> LocusKind {
        self.locus(&Rotation3::identity()).kind()
    }

    /// Short human-readable name, as in the paper's notation.
    pub fn name(&self) -> &'static str {
        match self {
            Translational::PointPoint { .. } => "d(Pm,Pf,r)",
            Translational::PointLine { .. } => "d(Pm,Lf,r)",
            Translational::PointPlane { .. } => "d(Pm,Πf,0)",
            Translational::LinePoint { .. } => "d(Lm,Pf,r)",
            Translational::PlanePoint { .. } => "d(Πm,Pf,0)",
        }
    }
}
