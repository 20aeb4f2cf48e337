//! The closed-form intersection of translational loci for one rotation
//! (DESIGN.md 3.5): linear loci (planes, lines, points) are reduced to one
//! affine subspace by Gram–Schmidt; spheres and cylinders with parallel
//! axes are differenced into planes; what remains is intersected with the
//! affine part (plane ∩ sphere = circle, plane ∩ cylinder = lines or an
//! ellipse, line ∩ quadric = up to two points), and curves against further
//! quadrics by 1-D root finding.

use arrayvec::ArrayVec;
use nalgebra::{Unit, Vector3};
use std::f64::consts::{PI, TAU};

use super::curve::{loops_into, Quadric as Quad};
use super::{Piece, Pieces, TransFail};
use crate::fundamental::Locus;
use crate::geometry::plane_basis;
use crate::numeric::{roots_from, turn_samples};
use crate::tol::{ANGULAR_EPS, CONSISTENCY_EPS, LINEAR_EPS, ROOT_SAMPLES};

type V = Vector3<f64>;

/// Rank test of the linear equations: a normal whose component orthogonal
/// to the normals already chosen is shorter than this (unit normals, so a
/// sine of the angle to their span) adds no equation and is checked as an
/// excess one instead. 1e-7 sits between the rounding of a Gram–Schmidt
/// step (about 1e-15) and the smallest angle between loci that users
/// mean as distinct (1e-6 rad, DESIGN.md 3.7): below it, solving with the
/// equation would amplify rounding by more than 1e7.
const RANK_EPS: f64 = 1e-7;

/// A line–quadric discriminant this far below zero, relative to the size of
/// its terms, is rounding of a tangency, not a miss: 1e-12 leaves four
/// orders of magnitude above the double-precision cancellation error.
const DISCRIMINANT_RELATIVE_EPS: f64 = 1e-12;
/// Floor of the discriminant's scale, so a degenerate quadratic (all
/// coefficients zero) is not called a miss by a zero tolerance.
const DISCRIMINANT_SCALE_FLOOR: f64 = 1e-18;

/// The Newton polish of a quadratic root is skipped where the slope is
/// below this (a double root: the step would be rounding divided by zero).
const POLISH_MIN_SLOPE: f64 = 1e-12;

#[derive(Clone, Copy)]
struct Lin {
    n: V,
    c: f64,
    which: usize,
}

#[derive(Clone, Copy)]
struct QuadAt {
    q: Quad,
    which: usize,
}

fn unit(v: V) -> V {
    Unit::new_normalize(v).into_inner()
}

/// `Ok` where pieces were written into `out` after `start`, else `err`
/// (the last reason a candidate failed).
pub(super) fn found_since(out: &Pieces, start: usize, err: TransFail) -> Result<(), TransFail> {
    if out.len() == start {
        Err(err)
    } else {
        Ok(())
    }
}

pub(super) fn push<T, const N: usize>(v: &mut ArrayVec<T, N>, x: T) -> Result<(), TransFail> {
    v.try_push(x).map_err(|_| TransFail::TooMany)
}

/// Intersects the loci, writing the pieces into `out` (cleared first):
/// no copy of the piece array. A failure names the offending locus by its
/// position in `loci`.
pub fn intersect_into(
    loci: impl Iterator<Item = Locus>,
    out: &mut Pieces,
) -> Result<(), TransFail> {
    out.clear();
    let mut loci = loci.peekable();
    let Some(first) = loci.next() else {
        return push(out, Piece::Free);
    };
    if loci.peek().is_none() {
        // One locus: it is its own intersection.
        return push(out, single(first));
    }
    let mut all: ArrayVec<Locus, 16> = ArrayVec::new();
    for l in std::iter::once(first).chain(loci) {
        all.try_push(l).map_err(|_| TransFail::TooMany)?;
    }
    let mut lin = ArrayVec::new();
    let mut kept = ArrayVec::new();
    collect(all.iter().copied(), &mut lin, &mut kept)?;
    let affine = reduce_linear(&lin)?;
    intersect_affine(affine, &kept, out)?;
    for piece in out.iter_mut() {
        if let Piece::Point(p) = piece {
            *p = super::polish::polish_point(*p, &all);
        }
    }
    Ok(())
}

/// The piece of translations that one locus allows.
fn single(l: Locus) -> Piece {
    match l {
        Locus::Plane { n, c } => {
            let (e1, e2) = plane_basis(&Unit::new_unchecked(n));
            Piece::Plane { o: n * c, e1, e2 }
        }
        Locus::Line { p, d } => Piece::Line {
            o: p - d * d.dot(&p),
            d,
        },
        Locus::Point { p } => Piece::Point(p),
        Locus::Sphere { c, r } => Piece::Sphere { c, r },
        Locus::Cylinder { a, d, r } => cylinder(a, d, r),
    }
}

/// The cylinder piece about the axis through `a` along unit `d`, radius `r`.
fn cylinder(a: V, d: V, r: f64) -> Piece {
    let (e1, e2) = plane_basis(&Unit::new_unchecked(d));
    Piece::Cylinder { a, d, r, e1, e2 }
}

/// Residuals (metres) of the equations left over once the others fix what
/// they can of the translation: zero exactly where the rotation is right.
/// `None` when nothing is left over, or when what is left over is not
/// computed here: more quadrics than the linear equations leave dimensions
/// (two cylinders on a line where two planes meet: their points must
/// agree), whose residuals alone would say every rotation is right.
pub fn excess_residuals(loci: impl Iterator<Item = Locus>) -> Option<ArrayVec<f64, 80>> {
    let mut lin = ArrayVec::new();
    let mut quads = ArrayVec::new();
    collect(loci, &mut lin, &mut quads).ok()?;
    let b = basis_solve(&lin);
    if b.k < 3 && quads.len() > 3 - b.k {
        return None;
    }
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
    difference_quadrics(&quads, lin, kept)
}

/// Differences of spheres, and of cylinders with parallel axes, are
/// linear: keeps the first of each family in `kept` and replaces the others
/// by planes in `lin`.
fn difference_quadrics(
    quads: &[QuadAt],
    lin: &mut ArrayVec<Lin, 64>,
    kept: &mut ArrayVec<QuadAt, 16>,
) -> Result<(), TransFail> {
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
        if norm > RANK_EPS {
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
        return push(out, Piece::Line { o, d: u });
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
    if disc < -DISCRIMINANT_RELATIVE_EPS * scale.max(DISCRIMINANT_SCALE_FLOOR) {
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
        let s = if df.abs() > POLISH_MIN_SLOPE {
            s - f / df
        } else {
            s
        };
        match check_point(o + u * s, rest) {
            Ok(p) => push(out, Piece::Point(p))?,
            Err(e) => last_err = e,
        }
    }
    found_since(out, start, last_err)
}

/// Points of a closed curve `curve(φ)` that lie on the first quadric,
/// checked on the rest; the curve itself if the quadric contains it.
fn curve_pieces(curve: Piece, quads: &[QuadAt], out: &mut Pieces) -> Result<(), TransFail> {
    let start = out.len();
    let Some((first, rest)) = quads.split_first() else {
        return push(out, curve);
    };
    let at = |phi: f64| curve.at(&[phi]);
    let f = |phi: f64| first.q.residual(&at(phi));
    // The samples at −π + 2πi/n, once: a space curve's from its ruling
    // forms.
    let n = ROOT_SAMPLES;
    let mut v = [0.0; ROOT_SAMPLES];
    match curve {
        Piece::Curve(ref c) => c.sampled(n, &V::zeros(), |i, p| v[i] = first.q.residual(&p)),
        // A circle's or an ellipse's from the table of the angles' cosines
        // and sines (their sines and cosines were a quarter of the work of
        // a family whose loops are sampled at every rotation it tries).
        Piece::Circle { .. } | Piece::Ellipse { .. } => {
            for (x, &(c, s)) in v.iter_mut().zip(turn_samples()) {
                *x = first.q.residual(&curve.conic_at(c, s).expect("a conic"));
            }
        }
        _ => {
            for (i, x) in v.iter_mut().enumerate() {
                *x = f(-PI + TAU * i as f64 / n as f64);
            }
        }
    }
    if v.iter().fold(0.0f64, |m, x| m.max(x.abs())) < CONSISTENCY_EPS {
        return curve_pieces(curve, rest, out);
    }
    let roots = roots_from(&f, -PI, PI, n, |i| v[i % n]);
    let mut last_err = TransFail::Empty;
    for phi in roots {
        match check_point(at(phi), rest) {
            Ok(p) => {
                if !out
                    .iter()
                    .any(|x| matches!(x, Piece::Point(q) if (q - p).norm() < LINEAR_EPS))
                {
                    let _ = out.try_push(Piece::Point(p));
                }
            }
            Err(e) => last_err = e,
        }
    }
    found_since(out, start, last_err)
}

fn intersect_affine(aff: Affine, quads: &[QuadAt], out: &mut Pieces) -> Result<(), TransFail> {
    match aff {
        Affine::Point(t) => push(out, Piece::Point(check_point(t, quads)?)),
        Affine::Line { o, d } => line_pieces(o, d, quads, out),
        Affine::Plane { o, m } => plane_pieces(o, m, quads, out),
        Affine::All => match quads {
            [] => push(out, Piece::Free),
            [q] => push(
                out,
                match q.q {
                    Quad::Sphere { c, r } => Piece::Sphere { c, r },
                    Quad::Cylinder { a, d, r } => cylinder(a, d, r),
                },
            ),
            _ => space_curves(quads, out),
        },
    }
}

/// Two quadrics or more and no linear locus: the loops where a cylinder
/// meets a sphere, or a second cylinder (their differences were linear
/// otherwise), then the points where further quadrics cross them.
fn space_curves(quads: &[QuadAt], out: &mut Pieces) -> Result<(), TransFail> {
    let is_cylinder = |q: &QuadAt| matches!(q.q, Quad::Cylinder { .. });
    let Some(base) = quads.iter().position(is_cylinder) else {
        return Err(TransFail::Unsupported {
            which: quads[1].which,
        });
    };
    // A sphere cuts the rulings best (α = 1), else the next cylinder.
    let cut = (0..quads.len())
        .find(|&i| i != base && !is_cylinder(&quads[i]))
        .or_else(|| (0..quads.len()).find(|&i| i != base))
        .expect("two quadrics or more");
    let Quad::Cylinder { a, d, r } = quads[base].q else {
        unreachable!("chosen as a cylinder")
    };
    let mut loops = Pieces::new();
    loops_into((a, d, r), quads[cut].q, quads[cut].which, &mut loops)?;
    let mut rest: ArrayVec<QuadAt, 16> = ArrayVec::new();
    rest.extend(
        (0..quads.len())
            .filter(|&i| i != base && i != cut)
            .map(|i| quads[i]),
    );
    let start = out.len();
    let mut last_err = TransFail::Empty;
    for piece in loops {
        let found = match piece {
            Piece::Point(p) => check_point(p, &rest).and_then(|p| push(out, Piece::Point(p))),
            curve => curve_pieces(curve, &rest, out),
        };
        if let Err(e) = found {
            last_err = e;
        }
    }
    found_since(out, start, last_err)
}

/// The plane through `o` with unit normal `m`, intersected with the quadrics.
fn plane_pieces(o: V, m: V, quads: &[QuadAt], out: &mut Pieces) -> Result<(), TransFail> {
    // Closed forms first: a cylinder whose axis is parallel to the plane
    // gives lines, then a sphere gives a circle.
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
    let (e1, e2) = plane_basis(&Unit::new_unchecked(m));
    let Some((first, rest)) = quads.split_first() else {
        return push(out, Piece::Plane { o, e1, e2 });
    };
    match first.q {
        Quad::Sphere { c, r } => {
            // plane ∩ sphere: a circle (or a touching point).
            let h = (c - o).dot(&m);
            let rho2 = r * r - h * h;
            let centre = c - m * h;
            if rho2 < -2.0 * r * CONSISTENCY_EPS {
                return Err(TransFail::Empty);
            }
            if rho2 <= 2.0 * r * LINEAR_EPS {
                return push(out, Piece::Point(check_point(centre, rest)?));
            }
            let circle = Piece::Circle {
                c: centre,
                r: rho2.sqrt(),
                e1,
                e2,
            };
            curve_pieces(circle, rest, out)
        }
        Quad::Cylinder { a, d, r } if d.dot(&m).abs() < ANGULAR_EPS => {
            plane_parallel_cylinder(o, m, (a, d, r), rest, out)
        }
        Quad::Cylinder { a, d, r } => {
            // plane ∩ oblique cylinder: an ellipse centred where the axis
            // meets the plane.
            let dm = d.dot(&m);
            let s = (o - a).dot(&m) / dm;
            let centre = a + d * s;
            let minor = unit(m.cross(&d));
            let major = unit(m.cross(&minor));
            let ellipse = Piece::Ellipse {
                c: centre,
                a: r / dm.abs(),
                b: r,
                e1: major,
                e2: minor,
            };
            curve_pieces(ellipse, rest, out)
        }
    }
}

/// The plane through `o` (unit normal `m`) and a cylinder `(a, d, r)` whose
/// axis is parallel to it: 0, 1 or 2 lines, then intersected with `rest`.
fn plane_parallel_cylinder(
    o: V,
    m: V,
    (a, d, r): (V, V, f64),
    rest: &[QuadAt],
    out: &mut Pieces,
) -> Result<(), TransFail> {
    let start = out.len();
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
    found_since(out, start, last_err)
}

#[cfg(test)]
mod tests;
