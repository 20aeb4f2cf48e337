//! Translational synthesis: for one fixed rotation, the loci of the
//! translation `t` (planes, lines, points, spheres, cylinders) are
//! intersected ([`intersect_into`], in `intersect.rs`) into *pieces*: the
//! connected components of the allowed translations, each a [`Piece`] with
//! its own parameters (a cylinder and a sphere or a second cylinder give
//! the loops of a space curve, [`Curve`], in `curve.rs`). No heap allocation: everything lives in fixed-size
//! arrays (see [`crate::tol::MAX_BRANCH_TRANSLATIONAL`]).

mod curve;
mod gap;
mod intersect;
mod moved;
mod polish;

pub(crate) use curve::MOST_LOOPS;
pub use curve::{Curve, Quadric, Run};
pub use gap::{conflict_gap, distance_to, gap, minimal_conflict};
pub use intersect::{excess_residuals, intersect_into};
pub use moved::MovedLoops;

use arrayvec::ArrayVec;
use nalgebra::Vector3;

use crate::fundamental::LocusKind;
use crate::tol::LINEAR_EPS;

type V = Vector3<f64>;

/// A translation projected onto a [`Piece`]: the piece's parameters there
/// and the point.
pub type Projection = (ArrayVec<f64, 3>, V);

/// The set of translations allowed for one rotation: one connected piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// Any translation (3 DOF): parameters x, y, z (metres).
    Free,
    /// `o + u e1 + v e2` (2 DOF).
    Plane {
        /// Origin.
        o: V,
        /// In-plane unit vectors.
        e1: V,
        /// Second in-plane unit vector.
        e2: V,
    },
    /// `o + s d` (1 DOF).
    Line {
        /// Origin.
        o: V,
        /// Unit direction.
        d: V,
    },
    /// A single translation.
    Point(V),
    /// `|t − c| = r` (2 DOF): polar angle θ from world z, azimuth φ.
    Sphere {
        /// Centre.
        c: V,
        /// Radius.
        r: f64,
    },
    /// `a + s d + r (cos φ e1 + sin φ e2)` (2 DOF).
    Cylinder {
        /// Axis point.
        a: V,
        /// Axis direction.
        d: V,
        /// Radius.
        r: f64,
        /// Radial unit vectors.
        e1: V,
        /// Second radial unit vector.
        e2: V,
    },
    /// `c + r (cos φ e1 + sin φ e2)` (1 DOF).
    Circle {
        /// Centre.
        c: V,
        /// Radius.
        r: f64,
        /// In-plane unit vectors.
        e1: V,
        /// Second in-plane unit vector.
        e2: V,
    },
    /// `c + a cos φ e1 + b sin φ e2` (1 DOF).
    Ellipse {
        /// Centre.
        c: V,
        /// Semi-axis along `e1`.
        a: f64,
        /// Semi-axis along `e2`.
        b: f64,
        /// Major-axis unit vector.
        e1: V,
        /// Minor-axis unit vector.
        e2: V,
    },
    /// A loop of the curve where a cylinder meets a sphere or a second
    /// cylinder (1 DOF: the angle ψ, see [`Curve`]).
    Curve(Curve),
}

/// Bisection steps for the nearest point of an ellipse: each halves the
/// bracket of the root; it stops earlier, where the midpoint no longer
/// differs from an end (a double's precision).
const ELLIPSE_BISECTIONS: usize = 200;

/// The angle φ of the point (a cos φ, b sin φ) of an ellipse nearest
/// (x, y), both in its own axes. The nearest point is (a² x/(t+a²),
/// b² y/(t+b²)) at the one root t > −min(a,b)² of
/// (a x/(t+a²))² + (b y/(t+b²))² = 1, a function decreasing in t, so
/// bisection finds it whatever the point (Newton on the angle converges
/// to a far critical point from inside a long, thin ellipse). On an axis
/// the nearest point is in closed form.
fn ellipse_nearest_angle(a: f64, b: f64, x: f64, y: f64) -> f64 {
    // In the first quadrant, the long axis first.
    let swap = a < b;
    let (e0, e1, y0, y1) = if swap {
        (b, a, y.abs(), x.abs())
    } else {
        (a, b, x.abs(), y.abs())
    };
    let (x0, x1) = if y1 > 0.0 && y0 > 0.0 {
        // Scaled: t = s·e1², z the point over the semi-axes.
        let (z0, z1) = (y0 / e0, y1 / e1);
        let r0 = (e0 / e1).powi(2);
        let n0 = r0 * z0;
        let f = |s: f64| (n0 / (s + r0)).powi(2) + (z1 / (s + 1.0)).powi(2) - 1.0;
        let g = z0 * z0 + z1 * z1 - 1.0;
        let (mut lo, mut hi) = if g < 0.0 {
            (z1 - 1.0, 0.0)
        } else {
            (0.0, n0.hypot(z1) - 1.0)
        };
        let mut s = 0.0;
        if g != 0.0 {
            for _ in 0..ELLIPSE_BISECTIONS {
                s = 0.5 * (lo + hi);
                if s == lo || s == hi {
                    break;
                }
                match f(s) {
                    v if v > 0.0 => lo = s,
                    v if v < 0.0 => hi = s,
                    _ => break,
                }
            }
        }
        (r0 * y0 / (s + r0), y1 / (s + 1.0))
    } else if y1 > 0.0 {
        // On the short axis.
        (0.0, e1)
    } else {
        // On the long axis: inside the evolute's cusp two nearest points
        // (the one on the positive side taken), else the vertex.
        let (num, den) = (e0 * y0, e0 * e0 - e1 * e1);
        if num < den {
            let u = num / den;
            (e0 * u, e1 * (1.0 - u * u).max(0.0).sqrt())
        } else {
            (e0, 0.0)
        }
    };
    let (px, py) = if swap { (x1, x0) } else { (x0, x1) };
    (py.copysign(y) / b).atan2(px.copysign(x) / a)
}

/// Why the intersection has no piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TransFail {
    /// Empty for this rotation (an inequality failed: a sphere misses a
    /// plane, …); other rotations of a family may work.
    Empty,
    /// More equations than unknowns and they disagree by `residual`: a
    /// condition on the rotation. `which` is the index of the offending
    /// locus.
    Inconsistent {
        /// Signed residual (metres).
        residual: f64,
        /// Index of the locus.
        which: usize,
    },
    /// The intersection has no closed form here (for example two cylinders
    /// with skew axes): reported, never guessed.
    Unsupported {
        /// Index of the locus.
        which: usize,
    },
    /// More translational constraints than the fixed-size storage holds.
    TooMany,
}

/// Pieces of an intersection (discrete components: two points, two lines…).
pub type Pieces = ArrayVec<Piece, 8>;

impl Piece {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.kind().dof()
    }

    /// Its kind.
    pub fn kind(&self) -> LocusKind {
        match self {
            Piece::Free => LocusKind::Free,
            Piece::Plane { .. } => LocusKind::Plane,
            Piece::Line { .. } => LocusKind::Line,
            Piece::Point(_) => LocusKind::Point,
            Piece::Sphere { .. } => LocusKind::Sphere,
            Piece::Cylinder { .. } => LocusKind::Cylinder,
            Piece::Circle { .. } => LocusKind::Circle,
            Piece::Ellipse { .. } => LocusKind::Ellipse,
            Piece::Curve(_) => LocusKind::Curve,
        }
    }

    /// The translation for parameters `p` (first `dof()` entries).
    ///
    /// # Panics
    /// If `p` has fewer than `dof()` entries ([`crate::Solution::instance`]
    /// checks the length first).
    pub fn at(&self, p: &[f64]) -> V {
        match *self {
            Piece::Free => V::new(p[0], p[1], p[2]),
            Piece::Plane { o, e1, e2 } => o + e1 * p[0] + e2 * p[1],
            Piece::Line { o, d } => o + d * p[0],
            Piece::Point(t) => t,
            Piece::Sphere { c, r } => {
                let (st, ct) = p[0].sin_cos();
                let (sf, cf) = p[1].sin_cos();
                c + V::new(st * cf, st * sf, ct) * r
            }
            Piece::Cylinder { a, d, r, e1, e2 } => {
                a + d * p[0] + (e1 * p[1].cos() + e2 * p[1].sin()) * r
            }
            Piece::Circle { .. } | Piece::Ellipse { .. } => {
                let (s, c) = p[0].sin_cos();
                self.conic_at(c, s).expect("a circle or an ellipse")
            }
            Piece::Curve(ref curve) => curve.at(p[0]),
        }
    }

    /// A circle's or an ellipse's translation at the angle whose cosine
    /// and sine are `(c, s)` (the same arithmetic as [`Self::at`], so that
    /// a table of them gives its samples exactly); `None` for other pieces.
    pub(crate) fn conic_at(&self, cos: f64, sin: f64) -> Option<V> {
        match *self {
            Piece::Circle { c, r, e1, e2 } => Some(c + (e1 * cos + e2 * sin) * r),
            Piece::Ellipse { c, a, b, e1, e2 } => Some(c + e1 * (a * cos) + e2 * (b * sin)),
            _ => None,
        }
    }

    /// The nearest translation of the piece to `t`, with its parameters.
    pub fn project(&self, t: &V) -> Projection {
        let mut p = ArrayVec::new();
        match *self {
            Piece::Free => p.extend([t.x, t.y, t.z]),
            Piece::Plane { o, e1, e2 } => p.extend([(t - o).dot(&e1), (t - o).dot(&e2)]),
            Piece::Line { o, d } => p.push((t - o).dot(&d)),
            Piece::Point(_) => {}
            Piece::Sphere { c, .. } => {
                let w = t - c;
                let w = if w.norm() < LINEAR_EPS {
                    V::z()
                } else {
                    w.normalize()
                };
                p.extend([w.z.clamp(-1.0, 1.0).acos(), w.y.atan2(w.x)]);
            }
            Piece::Cylinder { a, d, e1, e2, .. } => {
                let w = t - a;
                let s = w.dot(&d);
                let rad = w - d * s;
                p.extend([s, rad.dot(&e2).atan2(rad.dot(&e1))]);
            }
            Piece::Circle { c, e1, e2, .. } => {
                let w = t - c;
                p.push(w.dot(&e2).atan2(w.dot(&e1)));
            }
            Piece::Ellipse { c, a, b, e1, e2 } => {
                let w = t - c;
                let (x, y) = (w.dot(&e1), w.dot(&e2));
                p.push(ellipse_nearest_angle(a, b, x, y));
            }
            Piece::Curve(ref curve) => p.push(curve.nearest(t)),
        }
        let at = self.at(&p);
        (p, at)
    }

    /// A short description with the locus parameters (world frame, metres).
    pub fn describe(&self) -> String {
        let v = |x: &V| format!("[{:.6}, {:.6}, {:.6}]", x.x, x.y, x.z);
        match self {
            Piece::Free => "free translation (3 DOF)".into(),
            Piece::Plane { o, e1, e2 } => {
                format!("plane through {} with normal {}", v(o), v(&e1.cross(e2)))
            }
            Piece::Line { o, d } => format!("line through {} along {}", v(o), v(d)),
            Piece::Point(t) => format!("point {}", v(t)),
            Piece::Sphere { c, r } => format!("sphere centre {} radius {r:.6}", v(c)),
            Piece::Cylinder { a, d, r, .. } => format!(
                "cylinder axis through {} along {} radius {r:.6}",
                v(a),
                v(d)
            ),
            Piece::Circle { c, r, e1, e2 } => format!(
                "circle centre {} normal {} radius {r:.6}",
                v(c),
                v(&e1.cross(e2))
            ),
            Piece::Ellipse { c, a, b, e1, e2 } => format!(
                "ellipse centre {} semi-axes {a:.6} along {} and {b:.6} along {}",
                v(c),
                v(e1),
                v(e2)
            ),
            Piece::Curve(curve) => curve.describe(),
        }
    }
}
