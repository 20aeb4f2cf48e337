//! Translational synthesis: for one fixed rotation, intersect the loci of
//! the translation `t` (planes, lines, points, spheres, cylinders) in
//! closed form where it exists, and by 1-D root finding along a circle or
//! ellipse where it does not. No heap allocation: everything lives in
//! fixed-size arrays (see [`crate::tol::MAX_BRANCH_TRANSLATIONAL`]).

use arrayvec::ArrayVec;
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};

use crate::fundamental::Locus;
use crate::geometry::plane_basis;
use crate::tol::{ANGULAR_EPS, CONSISTENCY_EPS, LINEAR_EPS, ROOT_SAMPLES};
use nalgebra::Unit;

type V = Vector3<f64>;

/// The set of translations allowed for one rotation: one connected piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TransLocus {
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
}

/// The kind of a [`TransLocus`], for reports.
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
}

impl LocusKind {
    /// Degrees of freedom of a piece of this kind.
    pub fn dof(self) -> usize {
        match self {
            LocusKind::Free => 3,
            LocusKind::Plane | LocusKind::Sphere | LocusKind::Cylinder => 2,
            LocusKind::Line | LocusKind::Circle | LocusKind::Ellipse => 1,
            LocusKind::Point => 0,
        }
    }
}

impl std::fmt::Display for LocusKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = serde_json::to_value(self).ok();
        f.write_str(s.as_ref().and_then(|v| v.as_str()).unwrap_or("?"))
    }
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
pub type Pieces = ArrayVec<TransLocus, 8>;

#[derive(Clone, Copy)]
struct Lin {
    n: V,
    c: f64,
    which: usize,
}

#[derive(Clone, Copy)]
enum Quad {
    Sphere { c: V, r: f64 },
    Cylinder { a: V, d: V, r: f64 },
}

#[derive(Clone, Copy)]
struct QuadAt {
    q: Quad,
    which: usize,
}

impl Quad {
    /// Signed distance of `t` from the surface (metres).
    fn residual(&self, t: &V) -> f64 {
        match self {
            Quad::Sphere { c, r } => (t - c).norm() - r,
            Quad::Cylinder { a, d, r } => (t - a).cross(d).norm() - r,
        }
    }

    /// `a s² + b s + c` for `t = o + s u`: the squared form.
    fn on_line(&self, o: &V, u: &V) -> (f64, f64, f64) {
        match self {
            Quad::Sphere { c, r } => {
                let w = o - c;
                (u.dot(u), 2.0 * u.dot(&w), w.dot(&w) - r * r)
            }
            Quad::Cylinder { a, d, r } => {
                let w = (o - a).cross(d);
                let v = u.cross(d);
                (v.dot(&v), 2.0 * v.dot(&w), w.dot(&w) - r * r)
            }
        }
    }
}

fn unit(v: V) -> V {
    Unit::new_normalize(v).into_inner()
}

fn push<T, const N: usize>(v: &mut ArrayVec<T, N>, x: T) -> Result<(), TransFail> {
    v.try_push(x).map_err(|_| TransFail::TooMany)
}

/// Intersects the loci (each with its index, used in failures).
pub fn intersect(loci: impl Iterator<Item = Locus>) -> Result<Pieces, TransFail> {
    let mut out = Pieces::new();
    intersect_into(loci, &mut out)?;
    Ok(out)
}

/// [`intersect`], writing the pieces into `out` (cleared first): no copy
/// of the piece array.
pub fn intersect_into(
    loci: impl Iterator<Item = Locus>,
    out: &mut Pieces,
) -> Result<(), TransFail> {
    out.clear();
    let mut loci = loci.peekable();
    let Some(first) = loci.next() else {
        return push(out, TransLocus::Free);
    };
    if loci.peek().is_none() {
        // One locus: it is its own intersection.
        return push(out, single(first));
    }
    let mut lin = ArrayVec::new();
    let mut kept = ArrayVec::new();
    collect(std::iter::once(first).chain(loci), &mut lin, &mut kept)?;
    let affine = reduce_linear(&lin)?;
    intersect_affine(affine, &kept, out)
}

/// The piece of translations that one locus allows.
fn single(l: Locus) -> TransLocus {
    match l {
        Locus::Plane { n, c } => {
            let (e1, e2) = plane_basis(&Unit::new_unchecked(n));
            TransLocus::Plane { o: n * c, e1, e2 }
        }
        Locus::Line { p, d } => TransLocus::Line {
            o: p - d * d.dot(&p),
            d,
        },
        Locus::Point { p } => TransLocus::Point(p),
        Locus::Sphere { c, r } => TransLocus::Sphere { c, r },
        Locus::Cylinder { a, d, r } => cylinder(a, d, r),
    }
}

/// The cylinder piece about the axis through `a` along unit `d`, radius `r`.
fn cylinder(a: V, d: V, r: f64) -> TransLocus {
    let (e1, e2) = plane_basis(&Unit::new_unchecked(d));
    TransLocus::Cylinder { a, d, r, e1, e2 }
}

/// Residuals (metres) of the equations left over once the others fix what
/// they can of the translation: zero exactly where the rotation is right.
/// `None` when nothing is left over.
pub fn excess_residuals(loci: impl Iterator<Item = Locus>) -> Option<ArrayVec<f64, 80>> {
    let mut lin = ArrayVec::new();
    let mut quads = ArrayVec::new();
    collect(loci, &mut lin, &mut quads).ok()?;
    let b = basis_solve(&lin);
    let mut out = ArrayVec::new();
    for l in b.excess(&lin) {
        out.push(l.n.dot(&b.t0) - l.c);
    }
    if b.k == 3 {
        for qa in &quads {
            out.push(qa.q.residual(&b.t0));
        }
    }
    (!out.is_empty()).then_some(out)
}

/// The plane `|t − p0|² − r0² = |t − p1|² − r1²` (both surfaces through
/// `t`), or `None` when the centres coincide and the radii agree (the same
/// surface twice).
fn difference_plane(
    p0: V,
    r0: f64,
    p1: V,
    r1: f64,
    which: usize,
) -> Result<Option<Lin>, TransFail> {
    let w = p1 - p0;
    let nw = w.norm();
    if nw < LINEAR_EPS {
        return if (r1 - r0).abs() > LINEAR_EPS {
            Err(TransFail::Inconsistent {
                residual: r1 - r0,
                which,
            })
        } else {
            Ok(None)
        };
    }
    let rhs = 0.5 * (r0 * r0 - r1 * r1 + p1.norm_squared() - p0.norm_squared());
    Ok(Some(Lin {
        n: w / nw,
        c: rhs / nw,
        which,
    }))
}

fn collect(
    loci: impl Iterator<Item = Locus>,
    lin: &mut ArrayVec<Lin, 64>,
    kept: &mut ArrayVec<QuadAt, 16>,
) -> Result<(), TransFail> {
    let mut quads: ArrayVec<QuadAt, 16> = ArrayVec::new();
    for (which, l) in loci.enumerate() {
        match l {
            Locus::Plane { n, c } => push(lin, Lin { n, c, which })?,
            Locus::Line { p, d } => {
                let (e1, e2) = plane_basis(&Unit::new_unchecked(d));
                push(
                    lin,
                    Lin {
                        n: e1,
                        c: e1.dot(&p),
                        which,
                    },
                )?;
                push(
                    lin,
                    Lin {
                        n: e2,
                        c: e2.dot(&p),
                        which,
                    },
                )?;
            }
            Locus::Point { p } => {
                for k in 0..3 {
                    let n = V::ith(k, 1.0);
                    push(lin, Lin { n, c: p[k], which })?;
                }
            }
            Locus::Sphere { c, r } => push(
                &mut quads,
                QuadAt {
                    q: Quad::Sphere { c, r },
                    which,
                },
            )?,
            Locus::Cylinder { a, d, r } => push(
                &mut quads,
                QuadAt {
                    q: Quad::Cylinder { a, d, r },
                    which,
                },
            )?,
        }
    }
    // Differences of spheres, and of cylinders with parallel axes, are
    // linear: keep the first of each and replace the others by planes.
    for qa in quads.iter() {
        let mut replaced = false;
        for k in kept.iter() {
            // Centres (projected on the plane normal to the axes, for
            // cylinders) and radii of a pair whose difference is linear.
            let pair = match (k.q, qa.q) {
                (Quad::Sphere { c: c0, r: r0 }, Quad::Sphere { c, r }) => Some((c0, r0, c, r)),
                (
                    Quad::Cylinder {
                        a: a0,
                        d: d0,
                        r: r0,
                    },
                    Quad::Cylinder { a, d, r },
                ) if d.cross(&d0).norm() < ANGULAR_EPS => {
                    Some((a0 - d0 * a0.dot(&d0), r0, a - d0 * a.dot(&d0), r))
                }
                _ => None,
            };
            if let Some((p0, r0, p1, r1)) = pair {
                if let Some(l) = difference_plane(p0, r0, p1, r1, qa.which)? {
                    push(lin, l)?;
                }
                replaced = true;
                break;
            }
        }
        if !replaced {
            push(kept, *qa)?;
        }
    }
    Ok(())
}

enum Affine {
    All,
    Plane { o: V, m: V },
    Line { o: V, d: V },
    Point(V),
}

struct Basis {
    k: usize,
    t0: V,
    q: [V; 3],
    chosen: [usize; 3],
}

impl Basis {
    /// The equations not in the basis.
    fn excess<'a>(&'a self, lin: &'a [Lin]) -> impl Iterator<Item = &'a Lin> + 'a {
        lin.iter()
            .enumerate()
            .filter(|(i, _)| !self.chosen[..self.k].contains(i))
            .map(|(_, l)| l)
    }
}

/// Solves the linear equations, reporting the first that disagrees.
fn reduce_linear(lin: &[Lin]) -> Result<Affine, TransFail> {
    let b = basis_solve(lin);
    let (k, t0, q) = (b.k, b.t0, b.q);
    for l in b.excess(lin) {
        let res = l.n.dot(&t0) - l.c;
        if res.abs() > CONSISTENCY_EPS {
            return Err(TransFail::Inconsistent {
                residual: res,
                which: l.which,
            });
        }
    }
    Ok(match k {
        0 => Affine::All,
        1 => Affine::Plane { o: t0, m: q[0] },
        2 => Affine::Line {
            o: t0,
            d: unit(q[0].cross(&q[1])),
        },
        _ => Affine::Point(t0),
    })
}

/// Picks independent equations in order and solves them (minimum norm):
/// modified Gram–Schmidt on the normals, then forward substitution, so
/// `t0` lies in the span of the chosen normals.
fn basis_solve(lin: &[Lin]) -> Basis {
    let mut q = [V::zeros(); 3];
    let mut chosen = [usize::MAX; 3];
    // Row k: the chosen normal k in the orthonormal basis (lower triangular).
    let mut coef = [[0.0; 3]; 3];
    let mut k = 0;
    for (i, l) in lin.iter().enumerate() {
        if k == 3 {
            break;
        }
        let mut r = l.n;
        let mut row = [0.0; 3];
        for (j, b) in q[..k].iter().enumerate() {
            row[j] = b.dot(&r);
            r -= b * row[j];
        }
        let norm = r.norm();
        if norm > 1e-7 {
            row[k] = norm;
            q[k] = r / norm;
            coef[k] = row;
            chosen[k] = i;
            k += 1;
        }
    }
    let mut y = [0.0; 3];
    let mut t0 = V::zeros();
    for i in 0..k {
        let mut rhs = lin[chosen[i]].c;
        for j in 0..i {
            rhs -= coef[i][j] * y[j];
        }
        y[i] = rhs / coef[i][i];
        t0 += q[i] * y[i];
    }
    Basis { k, t0, q, chosen }
}

fn check_point(t: V, quads: &[QuadAt]) -> Result<V, TransFail> {
    for qa in quads {
        let res = qa.q.residual(&t);
        if res.abs() > CONSISTENCY_EPS {
            return Err(TransFail::Inconsistent {
                residual: res,
                which: qa.which,
            });
        }
    }
    Ok(t)
}

/// Points `o + s u` on the line that lie on `qa`, then checked on the rest.
fn line_pieces(o: V, u: V, quads: &[QuadAt], out: &mut Pieces) -> Result<(), TransFail> {
    let start = out.len();
    let Some((first, rest)) = quads.split_first() else {
        return push(out, TransLocus::Line { o, d: u });
    };
    let (a, b, c) = first.q.on_line(&o, &u);
    if a < ANGULAR_EPS * ANGULAR_EPS {
        // Line parallel to the cylinder axis: inside it or not.
        let res = first.q.residual(&o);
        if res.abs() > CONSISTENCY_EPS {
            return Err(TransFail::Inconsistent {
                residual: res,
                which: first.which,
            });
        }
        return line_pieces(o, u, rest, out);
    }
    let disc = b * b - 4.0 * a * c;
    let scale = b * b + (4.0 * a * c).abs();
    if disc < -1e-12 * scale.max(1e-18) {
        return Err(TransFail::Empty);
    }
    let sq = disc.max(0.0).sqrt();
    let mut roots: ArrayVec<f64, 2> = ArrayVec::new();
    // Numerically stable quadratic roots.
    let qq = -0.5 * (b + b.signum() * sq);
    if qq.abs() > 0.0 {
        roots.push(qq / a);
        roots.push(c / qq);
    } else {
        roots.push(0.0);
    }
    roots.sort_by(f64::total_cmp);
    if roots.len() == 2 && (roots[1] - roots[0]).abs() < LINEAR_EPS {
        roots.pop();
    }
    let mut last_err = TransFail::Empty;
    for s in roots {
        // Polish on the signed residual (one Newton step on the quadratic).
        let f = a * s * s + b * s + c;
        let df = 2.0 * a * s + b;
        let s = if df.abs() > 1e-12 { s - f / df } else { s };
        match check_point(o + u * s, rest) {
            Ok(p) => push(out, TransLocus::Point(p))?,
            Err(e) => last_err = e,
        }
    }
    if out.len() == start {
        Err(last_err)
    } else {
        Ok(())
    }
}

/// Points of a closed curve `curve(φ)` that lie on the first quadric,
/// checked on the rest; the curve itself if the quadric contains it.
fn curve_pieces(curve: TransLocus, quads: &[QuadAt], out: &mut Pieces) -> Result<(), TransFail> {
    let start = out.len();
    let Some((first, rest)) = quads.split_first() else {
        return push(out, curve);
    };
    let at = |phi: f64| curve.at(&[phi]);
    let f = |phi: f64| first.q.residual(&at(phi));
    let n = ROOT_SAMPLES;
    let mut max_abs: f64 = 0.0;
    for i in 0..n {
        max_abs = max_abs.max(f(TAU * i as f64 / n as f64).abs());
    }
    if max_abs < CONSISTENCY_EPS {
        return curve_pieces(curve, rest, out);
    }
    let roots = crate::rotation::roots_on(&f, -PI, PI, n);
    let mut last_err = TransFail::Empty;
    for phi in roots {
        match check_point(at(phi), rest) {
            Ok(p) => {
                if !out
                    .iter()
                    .any(|x| matches!(x, TransLocus::Point(q) if (q - p).norm() < LINEAR_EPS))
                {
                    let _ = out.try_push(TransLocus::Point(p));
                }
            }
            Err(e) => last_err = e,
        }
    }
    if out.len() == start {
        Err(last_err)
    } else {
        Ok(())
    }
}

fn intersect_affine(aff: Affine, quads: &[QuadAt], out: &mut Pieces) -> Result<(), TransFail> {
    let start = out.len();
    match aff {
        Affine::Point(t) => push(out, TransLocus::Point(check_point(t, quads)?)),
        Affine::Line { o, d } => line_pieces(o, d, quads, out),
        Affine::Plane { o, m } => {
            let (e1, e2) = plane_basis(&Unit::new_unchecked(m));
            // Closed forms first: a cylinder whose axis is parallel to the
            // plane gives lines, then a sphere gives a circle.
            let rank = |q: &QuadAt| match q.q {
                Quad::Cylinder { d, .. } if d.dot(&m).abs() < ANGULAR_EPS => 0,
                Quad::Sphere { .. } => 1,
                Quad::Cylinder { .. } => 2,
            };
            let mut sorted: ArrayVec<QuadAt, 16> = ArrayVec::new();
            let quads = if quads.len() > 1 {
                sorted.extend(quads.iter().copied());
                sorted.sort_by_key(rank);
                &sorted[..]
            } else {
                quads
            };
            let Some((first, rest)) = quads.split_first() else {
                return push(out, TransLocus::Plane { o, e1, e2 });
            };
            match first.q {
                Quad::Sphere { c, r } => {
                    let h = (c - o).dot(&m);
                    let rho2 = r * r - h * h;
                    let centre = c - m * h;
                    if rho2 < -2.0 * r * CONSISTENCY_EPS {
                        return Err(TransFail::Empty);
                    }
                    if rho2 <= 2.0 * r * LINEAR_EPS {
                        return push(out, TransLocus::Point(check_point(centre, rest)?));
                    }
                    curve_pieces(
                        TransLocus::Circle {
                            c: centre,
                            r: rho2.sqrt(),
                            e1,
                            e2,
                        },
                        rest,
                        out,
                    )
                }
                Quad::Cylinder { a, d, r } => {
                    let dm = d.dot(&m);
                    if dm.abs() < ANGULAR_EPS {
                        // Axis parallel to the plane: 0, 1 or 2 lines.
                        let h = (a - o).dot(&m);
                        let w2 = r * r - h * h;
                        if w2 < -2.0 * r * CONSISTENCY_EPS {
                            return Err(TransFail::Empty);
                        }
                        let base = a - m * h;
                        let side = unit(m.cross(&d));
                        let w = w2.max(0.0).sqrt();
                        let offs: &[f64] = if w <= LINEAR_EPS {
                            &[0.0]
                        } else {
                            &[-1.0, 1.0]
                        };
                        let mut last_err = TransFail::Empty;
                        for s in offs {
                            if let Err(e) = line_pieces(base + side * (w * s), d, rest, out) {
                                last_err = e;
                            }
                        }
                        return if out.len() == start {
                            Err(last_err)
                        } else {
                            Ok(())
                        };
                    }
                    // Ellipse: centre where the axis meets the plane.
                    let s = (o - a).dot(&m) / dm;
                    let centre = a + d * s;
                    let minor = unit(m.cross(&d));
                    let major = unit(m.cross(&minor));
                    curve_pieces(
                        TransLocus::Ellipse {
                            c: centre,
                            a: r / dm.abs(),
                            b: r,
                            e1: major,
                            e2: minor,
                        },
                        rest,
                        out,
                    )
                }
            }
        }
        Affine::All => match quads {
            [] => push(out, TransLocus::Free),
            [q] => push(
                out,
                match q.q {
                    Quad::Sphere { c, r } => TransLocus::Sphere { c, r },
                    Quad::Cylinder { a, d, r } => cylinder(a, d, r),
                },
            ),
            [_, second, ..] => {
                // A sphere with cylinders, or cylinders with skew axes:
                // a space curve without closed form.
                Err(TransFail::Unsupported {
                    which: second.which,
                })
            }
        },
    }
}

impl TransLocus {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.kind().dof()
    }

    /// Its kind.
    pub fn kind(&self) -> LocusKind {
        match self {
            TransLocus::Free => LocusKind::Free,
            TransLocus::Plane { .. } => LocusKind::Plane,
            TransLocus::Line { .. } => LocusKind::Line,
            TransLocus::Point(_) => LocusKind::Point,
            TransLocus::Sphere { .. } => LocusKind::Sphere,
            TransLocus::Cylinder { .. } => LocusKind::Cylinder,
            TransLocus::Circle { .. } => LocusKind::Circle,
            TransLocus::Ellipse { .. } => LocusKind::Ellipse,
        }
    }

    /// The translation for parameters `p` (first `dof()` entries).
    pub fn at(&self, p: &[f64]) -> V {
        match *self {
            TransLocus::Free => V::new(p[0], p[1], p[2]),
            TransLocus::Plane { o, e1, e2 } => o + e1 * p[0] + e2 * p[1],
            TransLocus::Line { o, d } => o + d * p[0],
            TransLocus::Point(t) => t,
            TransLocus::Sphere { c, r } => {
                let (st, ct) = p[0].sin_cos();
                let (sf, cf) = p[1].sin_cos();
                c + V::new(st * cf, st * sf, ct) * r
            }
            TransLocus::Cylinder { a, d, r, e1, e2 } => {
                a + d * p[0] + (e1 * p[1].cos() + e2 * p[1].sin()) * r
            }
            TransLocus::Circle { c, r, e1, e2 } => c + (e1 * p[0].cos() + e2 * p[0].sin()) * r,
            TransLocus::Ellipse { c, a, b, e1, e2 } => {
                c + e1 * (a * p[0].cos()) + e2 * (b * p[0].sin())
            }
        }
    }

    /// The nearest translation of the piece to `t`, with its parameters.
    pub fn project(&self, t: &V) -> (ArrayVec<f64, 3>, V) {
        let mut p = ArrayVec::new();
        match *self {
            TransLocus::Free => p.extend([t.x, t.y, t.z]),
            TransLocus::Plane { o, e1, e2 } => p.extend([(t - o).dot(&e1), (t - o).dot(&e2)]),
            TransLocus::Line { o, d } => p.push((t - o).dot(&d)),
            TransLocus::Point(_) => {}
            TransLocus::Sphere { c, .. } => {
                let w = t - c;
                let w = if w.norm() < LINEAR_EPS {
                    V::z()
                } else {
                    w.normalize()
                };
                p.extend([w.z.clamp(-1.0, 1.0).acos(), w.y.atan2(w.x)]);
            }
            TransLocus::Cylinder { a, d, e1, e2, .. } => {
                let w = t - a;
                let s = w.dot(&d);
                let rad = w - d * s;
                p.extend([s, rad.dot(&e2).atan2(rad.dot(&e1))]);
            }
            TransLocus::Circle { c, e1, e2, .. } => {
                let w = t - c;
                p.push(w.dot(&e2).atan2(w.dot(&e1)));
            }
            TransLocus::Ellipse { c, a, b, e1, e2 } => {
                let w = t - c;
                let (x, y) = (w.dot(&e1), w.dot(&e2));
                let mut phi = (y / b).atan2(x / a);
                // Newton on d/dφ |e(φ) − w|² = 0.
                for _ in 0..30 {
                    let (s, co) = phi.sin_cos();
                    let g = (a * co - x) * (-a * s) + (b * s - y) * (b * co);
                    let h = a * a * s * s - (a * co - x) * a * co + b * b * co * co
                        - (b * s - y) * b * s;
                    if h.abs() < 1e-300 {
                        break;
                    }
                    let step = g / h;
                    phi -= step.clamp(-0.5, 0.5);
                    if step.abs() < 1e-15 {
                        break;
                    }
                }
                p.push(phi);
            }
        }
        let at = self.at(&p);
        (p, at)
    }

    /// A short description with the locus parameters (world frame, metres).
    pub fn describe(&self) -> String {
        let v = |x: &V| format!("[{:.6}, {:.6}, {:.6}]", x.x, x.y, x.z);
        match self {
            TransLocus::Free => "free translation (3 DOF)".into(),
            TransLocus::Plane { o, e1, e2 } => {
                format!("plane through {} with normal {}", v(o), v(&e1.cross(e2)))
            }
            TransLocus::Line { o, d } => format!("line through {} along {}", v(o), v(d)),
            TransLocus::Point(t) => format!("point {}", v(t)),
            TransLocus::Sphere { c, r } => format!("sphere centre {} radius {r:.6}", v(c)),
            TransLocus::Cylinder { a, d, r, .. } => format!(
                "cylinder axis through {} along {} radius {r:.6}",
                v(a),
                v(d)
            ),
            TransLocus::Circle { c, r, e1, e2 } => format!(
                "circle centre {} normal {} radius {r:.6}",
                v(c),
                v(&e1.cross(e2))
            ),
            TransLocus::Ellipse { c, a, b, e1, e2 } => format!(
                "ellipse centre {} semi-axes {a:.6} along {} and {b:.6} along {}",
                v(c),
                v(e1),
                v(e2)
            ),
        }
    }
}
