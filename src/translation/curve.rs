//! The space curve where a cylinder meets a sphere or a second cylinder
//! whose axis is not parallel to its own (DESIGN.md 3.5), in closed form.
//!
//! Each ruling of the cylinder, `a + r u(φ) + s d`, meets the other
//! quadric where a quadratic `α s² + β(φ) s + γ(φ)` vanishes (α does not
//! depend on φ: 1 for a sphere, `|d × d'|²` for a cylinder). Its
//! discriminant is a trigonometric polynomial of degree 2 in φ, so it
//! changes sign at most four times around the cylinder, and the curve has
//! at most two components, each of one of two shapes ([`Run`]):
//! - where the discriminant is positive all the way round, two loops,
//!   one on each root;
//! - where it is positive on an arc of φ, a loop over that arc, out along
//!   the larger root and back along the smaller one, the two joining
//!   where the discriminant vanishes (the ruling touches the quadric).
//!
//! A loop's parameter ψ runs over one turn: on the whole turn φ = ψ; on an
//! arc φ = mid − half·cos ψ, with the larger root where sin ψ ≥ 0. The
//! square root of the discriminant then grows like |ψ| at the ends of the
//! arc, so the point moves smoothly through them.

use nalgebra::{Unit, Vector3};
use std::f64::consts::{PI, TAU};

use super::intersect::{found_since, push};
use super::{Piece, Pieces, TransFail};
use crate::geometry::plane_basis;
use crate::numeric::{bisect_from, refine_max_in};
use crate::tol::ANGULAR_EPS;
use crate::trig::{TrigQuadratic, DISC_ROUNDING};
use std::cell::Cell;

type V = Vector3<f64>;

/// Samples of ψ for the nearest point of a loop to a translation: each
/// sampled local minimum of the distance starts a golden-section and
/// Newton refinement. A loop is the cut of a quadric of degree 2 along the
/// rulings, so its distance to a point has few minima; 32 samples put one
/// in the basin of each (`the_nearest_point_of_a_loop_beats_a_dense_sweep`
/// passes at 32 over ten times its cases, fails at 3).
const PROJECT_SAMPLES: usize = 32;

/// Golden-section steps before the Newton steps of the nearest point's
/// refinement: they bring the bracket of one sample step each side to
/// 2e-2 of it, where Newton and the polish converge (the distance along a
/// loop is smooth).
const PROJECT_GOLDEN: usize = 8;

/// Gauss–Newton steps at most in the nearest point's polish.
const POLISH_STEPS: usize = 4;

/// The nearest point's first probe from a sample, a share of the sample
/// step, and how much farther each next probe goes.
const DESCENT_FIRST: f64 = 64.0;
/// See [`DESCENT_FIRST`].
const DESCENT_GROWTH: f64 = 8.0;

/// The most loops a space curve has: a cylinder's cut by a sphere or
/// another cylinder is where the discriminant of a quadratic along the
/// rulings (a trigonometric quadratic in the ruling's angle, at most four
/// roots) is positive, on at most two arcs, or all round (two turns).
pub(crate) const MOST_LOOPS: usize = 2;

/// Below this share of its terms' size the root's discriminant is too
/// small for its square root's derivative (an arc's ends).
const RATE_FLOOR: f64 = 1e-6;

/// Step of the central difference for a loop's tangent (radians): near
/// the cube root of the machine epsilon.
const TANGENT_STEP: f64 = 1e-6;

/// A quadric the loci of a translation can be: the surface a curve's
/// rulings are cut by, and the loci a curve is intersected with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quadric {
    /// `|t − c| = r`.
    Sphere {
        /// Centre.
        c: V,
        /// Radius.
        r: f64,
    },
    /// `|(t − a) × d| = r`.
    Cylinder {
        /// Axis point.
        a: V,
        /// Unit axis direction.
        d: V,
        /// Radius.
        r: f64,
    },
}

impl Quadric {
    /// The same quadric moved by `v`.
    pub fn moved(&self, v: &V) -> Quadric {
        match *self {
            Quadric::Sphere { c, r } => Quadric::Sphere { c: c + v, r },
            Quadric::Cylinder { a, d, r } => Quadric::Cylinder { a: a + v, d, r },
        }
    }

    /// Signed distance of `t` from the surface (metres).
    pub fn residual(&self, t: &V) -> f64 {
        match self {
            Quadric::Sphere { c, r } => (t - c).norm() - r,
            Quadric::Cylinder { a, d, r } => (t - a).cross(d).norm() - r,
        }
    }

    /// `a s² + b s + c` for `t = o + s u`: the squared form.
    pub fn on_line(&self, o: &V, u: &V) -> (f64, f64, f64) {
        match self {
            Quadric::Sphere { c, r } => {
                let w = o - c;
                (u.dot(u), 2.0 * u.dot(&w), w.dot(&w) - r * r)
            }
            Quadric::Cylinder { a, d, r } => {
                let w = (o - a).cross(d);
                let v = u.cross(d);
                (v.dot(&v), 2.0 * v.dot(&w), w.dot(&w) - r * r)
            }
        }
    }
}

/// A quadric cut along the rulings `o(c, s) = a + c·r e1 + s·r e2` of one
/// cylinder (axis `d`), in forms fixed over the turn: the vector `w` the
/// quadratic is made of is affine in the ruling angle's cosine and sine,
/// `w = w0 + c w1 + s w2`, and the quadratic is `α s² + 2 g·w s + w·w − ρ²`
/// ([`Quadric::on_line`]'s, with the cross products taken once).
struct RulingForms {
    /// The ruling's foot `o`'s constant, cosine and sine terms
    /// (`a`, `r e1`, `r e2`).
    foot: [V; 3],
    /// `w`'s constant, cosine and sine terms.
    w: [V; 3],
    /// `b` is twice its dot product with `w`.
    g: V,
    /// The leading coefficient.
    alpha: f64,
    /// The quadric's squared radius.
    rr: f64,
}

impl RulingForms {
    /// The foot of the ruling of cosine `c` and sine `s`.
    fn foot_at(&self, c: f64, s: f64) -> V {
        affine(&self.foot, c, s)
    }

    /// The quadratic's coefficients along the ruling of cosine `c` and
    /// sine `s`.
    fn on_ruling(&self, c: f64, s: f64) -> (f64, f64, f64) {
        let w = affine(&self.w, c, s);
        (self.alpha, 2.0 * self.g.dot(&w), w.dot(&w) - self.rr)
    }
}

/// `t0 + c t1 + s t2`.
fn affine([t0, t1, t2]: &[V; 3], c: f64, s: f64) -> V {
    t0 + t1 * c + t2 * s
}

/// Where a [`Curve`] is at one ψ, before the root along its ruling.
struct Stance {
    /// The cosine and sine of the ruling's angle φ.
    phi_cs: (f64, f64),
    /// The larger root.
    upper: bool,
    /// What is taken off the discriminant (see [`Run::Arc`]).
    off: f64,
    /// `dφ/dψ`.
    phi_rate: f64,
    /// The offset's rate along ψ.
    off_rate: f64,
}

impl Stance {
    /// The root this stance takes of `a s² + b s + c` (with the offset
    /// taken off its discriminant).
    fn root(&self, (a, b, c): (f64, f64, f64)) -> f64 {
        let sq = (b * b - 4.0 * a * c - self.off).max(0.0).sqrt();
        (-b + if self.upper { sq } else { -sq }) / (2.0 * a)
    }
}

/// Which part of the cut a loop of a [`Curve`] runs along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Run {
    /// φ = ψ over the whole turn, on the larger root (`upper`) or the
    /// smaller one.
    Turn {
        /// The larger root.
        upper: bool,
    },
    /// φ = lo·(1 + cos ψ)/2 + hi·(1 − cos ψ)/2 over the arc `[lo, hi]`
    /// where the ruling meets the quadric (exactly `lo` and `hi` at its
    /// ends): the larger root where sin ψ ≥ 0, the smaller one on the way
    /// back.
    Arc {
        /// Start of the arc (radians).
        lo: f64,
        /// Its end (radians, within a turn of `lo`).
        hi: f64,
        /// The discriminant at the two ends as computed (zero but for the
        /// rounding of the ends' angles), taken off along the arc so the
        /// two roots meet exactly there: the loop closes.
        ends: (f64, f64),
    },
}

/// One closed loop of the curve where the cylinder `(a, d, r)` meets the
/// quadric `q` (1 DOF: the angle ψ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curve {
    /// Axis point of the cylinder.
    pub a: V,
    /// Unit axis direction.
    pub d: V,
    /// Radial unit vector at φ = 0 (the other one is `d × e1`).
    pub e1: V,
    /// Radius.
    pub r: f64,
    /// The quadric cutting the rulings.
    pub q: Quadric,
    /// Which part of the cut this loop is.
    pub run: Run,
}

impl Curve {
    /// The same loop moved by `v` (its parameter ψ unchanged).
    pub fn moved(&self, v: &V) -> Curve {
        Curve {
            a: self.a + v,
            q: self.q.moved(v),
            ..*self
        }
    }

    /// The foot of the ruling at angle φ.
    fn ruling(&self, phi: f64) -> V {
        let (s, c) = phi.sin_cos();
        self.ruling_at(c, s)
    }

    /// The foot of the ruling at the angle of cosine `c` and sine `s`.
    fn ruling_at(&self, c: f64, s: f64) -> V {
        let e2 = self.d.cross(&self.e1);
        self.a + (self.e1 * c + e2 * s) * self.r
    }

    /// The translation at ψ.
    pub fn at(&self, psi: f64) -> V {
        let (s, c) = psi.sin_cos();
        self.at_cs(c, s)
    }

    /// Where the loop is at the ψ of cosine `c` and sine `s`: its ruling,
    /// which root it takes and what is taken off the discriminant (see
    /// [`Run`]), with the rates along ψ of the ruling's angle and of that
    /// offset.
    fn stance(&self, c: f64, s: f64) -> Stance {
        match self.run {
            Run::Turn { upper } => Stance {
                phi_cs: (c, s),
                upper,
                off: 0.0,
                phi_rate: 1.0,
                off_rate: 0.0,
            },
            Run::Arc { lo, hi, ends } => {
                let (w0, w1) = (0.5 * (1.0 + c), 0.5 * (1.0 - c));
                let (sp, cp) = (lo * w0 + hi * w1).sin_cos();
                Stance {
                    phi_cs: (cp, sp),
                    upper: s >= 0.0,
                    off: ends.0 * w0 + ends.1 * w1,
                    phi_rate: 0.5 * (hi - lo) * s,
                    off_rate: 0.5 * (ends.1 - ends.0) * s,
                }
            }
        }
    }

    /// The translation at the ψ of cosine `c` and sine `s`.
    fn at_cs(&self, c: f64, s: f64) -> V {
        let st = self.stance(c, s);
        let o = self.ruling_at(st.phi_cs.0, st.phi_cs.1);
        o + self.d * st.root(self.q.on_line(&o, &self.d))
    }

    /// The cut's quadratic along every ruling, in [`RulingForms`].
    fn ruling_forms(&self) -> RulingForms {
        let (re1, re2) = (self.e1 * self.r, self.d.cross(&self.e1) * self.r);
        let (w, g, rr) = match self.q {
            Quadric::Sphere { c, r } => ([self.a - c, re1, re2], self.d, r * r),
            Quadric::Cylinder { a, d, r } => (
                [(self.a - a).cross(&d), re1.cross(&d), re2.cross(&d)],
                self.d.cross(&d),
                r * r,
            ),
        };
        RulingForms {
            foot: [self.a, re1, re2],
            w,
            g,
            alpha: g.dot(&g),
            rr,
        }
    }

    /// The loop's points at the `n` angles ψ = −π + 2πi/`n` (`n` even),
    /// less `origin`, handed to `each` with their index `i` (not in order):
    /// from the ruling forms, the samples' cosines and sines turned by the
    /// step (`n` turns add a few ulps per turn: a sample only has to fall
    /// in a basin or on a side of a root), and on an arc both roots of a
    /// ruling at once (ψ and −ψ share it: its angle depends on cos ψ only).
    pub(super) fn sampled(&self, n: usize, origin: &V, each: impl FnMut(usize, V)) {
        self.sampled_with(&self.ruling_forms(), n, origin, each);
    }

    /// [`Self::sampled`] with the loop's ruling forms.
    fn sampled_with(
        &self,
        forms: &RulingForms,
        n: usize,
        origin: &V,
        mut each: impl FnMut(usize, V),
    ) {
        let (ss, cs) = (TAU / n as f64).sin_cos();
        let (mut c, mut s) = (-1.0, 0.0);
        let half = n / 2;
        let arc = matches!(self.run, Run::Arc { .. });
        for i in 0..if arc { half + 1 } else { n } {
            let st = self.stance(c, s);
            let (cp, sp) = st.phi_cs;
            let q = forms.on_ruling(cp, sp);
            let foot = forms.foot_at(cp, sp) - origin;
            each(i, foot + self.d * st.root(q));
            if arc && i > 0 && i < half {
                let other = Stance {
                    upper: !st.upper,
                    ..st
                };
                each(n - i, foot + self.d * other.root(q));
            }
            (c, s) = (c * cs - s * ss, s * cs + c * ss);
        }
    }

    /// The translation at ψ with its derivative along ψ, or `None` where
    /// the root's square root nearly vanishes (an arc's ends, where the
    /// point moves smoothly but its derivative is a ratio of vanishing
    /// terms).
    fn at_rate(&self, forms: &RulingForms, psi: f64) -> Option<(V, V)> {
        let (s, c) = psi.sin_cos();
        let st = self.stance(c, s);
        let (cp, sp) = st.phi_cs;
        let o = forms.foot_at(cp, sp);
        let v = (forms.foot[2] * cp - forms.foot[1] * sp) * st.phi_rate;
        let w = affine(&forms.w, cp, sp);
        let dw = (forms.w[2] * cp - forms.w[1] * sp) * st.phi_rate;
        let (a, b, cq) = (forms.alpha, 2.0 * forms.g.dot(&w), w.dot(&w) - forms.rr);
        let (db, dcq) = (2.0 * forms.g.dot(&dw), 2.0 * w.dot(&dw));
        let disc = b * b - 4.0 * a * cq - st.off;
        if disc <= RATE_FLOOR * (b * b + (4.0 * a * cq).abs()) {
            return None;
        }
        let sq = disc.sqrt();
        let dsq = (2.0 * b * db - 4.0 * a * dcq - st.off_rate) / (2.0 * sq);
        let sign = if st.upper { 1.0 } else { -1.0 };
        let (root, root_rate) = ((-b + sign * sq) / (2.0 * a), (-db + sign * dsq) / (2.0 * a));
        Some((o + self.d * root, v + self.d * root_rate))
    }

    /// The discriminant of the quadratic along the ruling at φ.
    fn discriminant(&self, phi: f64) -> f64 {
        let (a, b, c) = self.q.on_line(&self.ruling(phi), &self.d);
        b * b - 4.0 * a * c
    }

    /// The angle ψ of the loop's point nearest `t`: the best of
    /// [`PROJECT_SAMPLES`], refined.
    pub fn nearest(&self, t: &V) -> f64 {
        let f = |psi: f64| -(self.at(psi) - t).norm_squared();
        let forms = self.ruling_forms();
        let step = TAU / PROJECT_SAMPLES as f64;
        let psi = |i: usize| -PI + step * i as f64;
        let refine = |x: f64| {
            self.descend(&forms, x, step, t).unwrap_or_else(|half| {
                let x = refine_max_in(&f, (x, half), x - half, x + half, PROJECT_GOLDEN);
                self.polish_nearest(x, t)
            })
        };
        let mut v = [0.0; PROJECT_SAMPLES];
        self.sampled_with(&forms, PROJECT_SAMPLES, t, |i, p| v[i] = -p.norm_squared());
        // Each sampled local minimum of the distance is refined: on a long
        // loop the nearest sample can lie on the wrong side of it.
        let mut best = (f64::NEG_INFINITY, 0.0);
        for i in 0..PROJECT_SAMPLES {
            let (prev, next) = (
                v[(i + PROJECT_SAMPLES - 1) % PROJECT_SAMPLES],
                v[(i + 1) % PROJECT_SAMPLES],
            );
            if v[i] >= prev && v[i] >= next {
                let x = refine(psi(i));
                let fx = f(x);
                if fx > best.0 {
                    best = (fx, x);
                }
            }
        }
        // Back into one turn.
        (best.1 + PI).rem_euclid(TAU) - PI
    }

    /// The local minimum of the distance to `t` next to the sample `x0`:
    /// the root of its slope `T·(p − t)` (`T` the tangent) between probes
    /// a 64th of `step`, then ×8 out to `step`, on the side the distance
    /// falls toward (a root next to `x0` is not stepped over), by Illinois
    /// steps to rounding (the slope is linear in the error even where the
    /// distance is zero). From an arc's end, where the slope is not
    /// defined, it starts a 64th of `step` off it. Where it cannot (the
    /// slope not defined at a probe, or keeping its sign within a step),
    /// the half-width around `x0` that holds the minimum: a 64th of `step`
    /// at an arc's end the distance rises from on both sides, else `step`.
    fn descend(&self, forms: &RulingForms, x0: f64, step: f64, t: &V) -> Result<f64, f64> {
        let slope = |psi: f64| self.at_rate(forms, psi).map(|(p, v)| v.dot(&(p - t)));
        let (x0, g0) = match slope(x0) {
            Some(g) => (x0, g),
            // At an arc's end, where two of the samples fall, the slope is
            // not defined: start a probe off it, on a side the distance
            // falls toward.
            None => {
                let h = step / DESCENT_FIRST;
                match (slope(x0 + h), slope(x0 - h)) {
                    (Some(g), _) if g < 0.0 => (x0 + h, g),
                    (_, Some(g)) if g > 0.0 => (x0 - h, g),
                    (Some(_), Some(_)) => return Err(h),
                    _ => return Err(step),
                }
            }
        };
        if g0 == 0.0 {
            return Ok(x0);
        }
        let dir = if g0 > 0.0 { -1.0 } else { 1.0 };
        let (mut last, mut reach) = ((x0, g0), step / DESCENT_FIRST);
        loop {
            let d = reach.min(step);
            reach *= DESCENT_GROWTH;
            let x = x0 + dir * d;
            let Some(g) = slope(x) else {
                return Err(step);
            };
            if g == 0.0 {
                return Ok(x);
            }
            if (g > 0.0) != (g0 > 0.0) {
                // The root lies between values the slope had; where it had
                // none at a step (an arc's end nearby), it must have one
                // at the root too.
                let undefined = Cell::new(false);
                let at = |y| {
                    slope(y).unwrap_or_else(|| {
                        undefined.set(true);
                        f64::NAN
                    })
                };
                let root = bisect_from(&at, last, (x, g));
                let defined = !undefined.get() || slope(root).is_some();
                return if defined { Ok(root) } else { Err(step) };
            }
            if d >= step {
                return Err(step);
            }
            last = (x, g);
        }
    }

    /// Gauss–Newton steps on `at(ψ) − t` from ψ near a nearest point
    /// (the tangent by central differences): each squares the error where
    /// the point is on the loop).
    fn polish_nearest(&self, mut psi: f64, t: &V) -> f64 {
        let mut miss = (self.at(psi) - t).norm();
        for _ in 0..POLISH_STEPS {
            let h = TANGENT_STEP;
            let tangent = (self.at(psi + h) - self.at(psi - h)) / (2.0 * h);
            let next = psi - tangent.dot(&(self.at(psi) - t)) / tangent.norm_squared();
            let m = (self.at(next) - t).norm();
            if m.is_nan() || m >= miss {
                break;
            }
            (psi, miss) = (next, m);
        }
        psi
    }

    /// A short description (world frame, metres).
    pub fn describe(&self) -> String {
        let v = |x: &V| format!("[{:.6}, {:.6}, {:.6}]", x.x, x.y, x.z);
        let by = match self.q {
            Quadric::Sphere { c, r } => format!("sphere centre {} radius {r:.6}", v(&c)),
            Quadric::Cylinder { a, d, r } => format!(
                "cylinder axis through {} along {} radius {r:.6}",
                v(&a),
                v(&d)
            ),
        };
        // Where a user can see it: the side of the axis it keeps to, or the
        // two points where the rulings only touch the quadric (its ends).
        let run = match self.run {
            Run::Turn { upper: true } => {
                "the loop round the axis on the side its direction points to".to_string()
            }
            Run::Turn { upper: false } => {
                "the loop round the axis on the side opposite its direction".to_string()
            }
            Run::Arc { .. } => format!(
                "the loop between {} and {}",
                v(&self.at(0.0)),
                v(&self.at(PI))
            ),
        };
        format!(
            "{run} of the curve where the cylinder axis through {} along {} radius {:.6} meets the {by}",
            v(&self.a),
            v(&self.d),
            self.r
        )
    }
}

/// The discriminant along the rulings of `curve`, a trigonometric
/// polynomial of degree 2, with the rounding floor of its values (their
/// terms' size times [`DISC_ROUNDING`]).
fn discriminant_of(curve: &Curve) -> (TrigQuadratic, f64) {
    let forms = curve.ruling_forms();
    let (disc, terms) = TrigQuadratic::sampled(|c1, s1| {
        let (a, b, c) = forms.on_ruling(c1, s1);
        (b * b - 4.0 * a * c, b * b + (4.0 * a * c).abs())
    });
    (disc, DISC_ROUNDING * terms)
}

/// The loops where the cylinder `(a, d, r)` meets `q`, written into `out`
/// (points where a ruling only touches `q` and no loop passes). `Empty`
/// where they do not meet; `Unsupported` when `q` is a cylinder whose axis
/// is parallel to `d` (its difference with this one is linear and is taken
/// before, see `difference_quadrics`).
pub(super) fn loops_into(
    (a, d, r): (V, V, f64),
    q: Quadric,
    which: usize,
    out: &mut Pieces,
) -> Result<(), TransFail> {
    let (e1, _) = plane_basis(&Unit::new_unchecked(d));
    let base = Curve {
        a,
        d,
        e1,
        r,
        q,
        run: Run::Turn { upper: true },
    };
    let alpha = q.on_line(&a, &d).0;
    if alpha < ANGULAR_EPS * ANGULAR_EPS {
        return Err(TransFail::Unsupported { which });
    }
    let (disc, zero) = discriminant_of(&base);
    if disc.vanishes_within(zero) {
        // Tangent along the whole turn: one loop, the two roots as one.
        return push(out, Piece::Curve(base));
    }
    let roots = disc.roots(zero);
    if roots.is_empty() {
        if disc.value(0.0) < 0.0 {
            return Err(TransFail::Empty);
        }
        for upper in [false, true] {
            push(
                out,
                Piece::Curve(Curve {
                    run: Run::Turn { upper },
                    ..base
                }),
            )?;
        }
        return Ok(());
    }
    let start = out.len();
    let n = roots.len();
    for (i, (lo, hi, positive)) in disc.arcs(&roots).enumerate() {
        if positive {
            let run = Run::Arc {
                lo,
                hi,
                ends: (base.discriminant(lo), base.discriminant(hi)),
            };
            push(out, Piece::Curve(Curve { run, ..base }))?;
        } else {
            // Where the ruling at `lo` only touches the quadric and the cut
            // is empty on both sides: a point.
            let before = if i > 0 {
                roots[i - 1]
            } else {
                roots[n - 1] - TAU
            };
            if n == 1 || disc.value(0.5 * (before + lo)) <= 0.0 {
                let o = base.ruling(lo);
                let (_, b, _) = q.on_line(&o, &d);
                push(out, Piece::Point(o - d * (b / (2.0 * alpha))))?;
            }
        }
    }
    found_since(out, start, TransFail::Empty)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fundamental::Locus;
    use crate::translation::intersect_into;
    use rand::{Rng, SeedableRng};

    fn unit(rng: &mut impl Rng) -> V {
        loop {
            let v = V::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            );
            if v.norm() > 0.1 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }

    fn residual(l: &Locus, t: &V) -> f64 {
        match l {
            Locus::Sphere { c, r } => (t - c).norm() - r,
            Locus::Cylinder { a, d, r } => (t - a).cross(d).norm() - r,
            _ => unreachable!("quadrics only"),
        }
    }

    /// A cylinder through `x` and a sphere or a second cylinder through it.
    fn pair_through(x: &V, rng: &mut impl Rng) -> [Locus; 2] {
        let d = unit(rng);
        let r = rng.gen_range(0.05..1.5);
        // The axis passes at distance r from x.
        let off = unit(rng).cross(&d).normalize();
        let a = x - off * r + d * rng.gen_range(-1.0..1.0);
        let other = if rng.gen_bool(0.5) {
            let c = x + unit(rng) * rng.gen_range(0.1..2.0);
            Locus::Sphere {
                c,
                r: (x - c).norm(),
            }
        } else {
            let d2 = unit(rng);
            let r2 = rng.gen_range(0.05..1.5);
            let off2 = unit(rng).cross(&d2).normalize();
            Locus::Cylinder {
                a: x - off2 * r2 + d2 * rng.gen_range(-1.0..1.0),
                d: d2,
                r: r2,
            }
        };
        [Locus::Cylinder { a, d, r }, other]
    }

    fn distance_to_pieces(pieces: &Pieces, t: &V) -> f64 {
        pieces
            .iter()
            .map(|p| (p.project(t).1 - t).norm())
            .fold(f64::INFINITY, f64::min)
    }

    /// Every loop's points lie on both surfaces, the loops are closed and
    /// continuous, the sampled point is on one of them, and so is every
    /// point where a ruling of the cylinder meets the other surface (found
    /// here independently, by the quadratic along random rulings).
    #[test]
    fn the_loops_hold_the_whole_cut_and_nothing_else() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(27);
        let mut checked = 0;
        for case in 0..1500 {
            let x = V::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            );
            let loci = pair_through(&x, &mut rng);
            let mut pieces = Pieces::new();
            intersect_into(loci.iter().copied(), &mut pieces)
                .unwrap_or_else(|e| panic!("case {case}: {e:?} for {loci:?}"));
            assert!(
                pieces.len() <= MOST_LOOPS,
                "case {case}: {} loops",
                pieces.len()
            );
            assert!(
                distance_to_pieces(&pieces, &x) < 1e-9,
                "case {case}: the sampled point is off the loops"
            );
            for piece in &pieces {
                let n = 2048;
                let pts: Vec<V> = (0..=n)
                    .map(|i| piece.at(&[-PI + TAU * i as f64 / n as f64]))
                    .collect();
                for t in &pts {
                    for l in &loci {
                        assert!(
                            residual(l, t).abs() < 1e-9,
                            "case {case}: a loop point is off a surface"
                        );
                    }
                }
                let steps: Vec<f64> = pts.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
                let mean = steps.iter().sum::<f64>() / n as f64;
                let widest = steps.iter().copied().fold(0.0, f64::max);
                assert!(
                    widest < 40.0 * mean.max(1e-12),
                    "case {case}: a loop jumps ({widest} against {mean})"
                );
                assert!(
                    (pts[0] - pts[n]).norm() < 1e-9,
                    "case {case}: a loop is not closed: {piece:?} {} {}",
                    pts[0],
                    pts[n]
                );
            }
            let Locus::Cylinder { a, d, r } = loci[0] else {
                unreachable!()
            };
            let (e1, e2) = plane_basis(&Unit::new_unchecked(d));
            let q = match loci[1] {
                Locus::Sphere { c, r } => Quadric::Sphere { c, r },
                Locus::Cylinder { a, d, r } => Quadric::Cylinder { a, d, r },
                _ => unreachable!(),
            };
            for _ in 0..50 {
                let phi: f64 = rng.gen_range(-PI..PI);
                let o = a + (e1 * phi.cos() + e2 * phi.sin()) * r;
                let (qa, qb, qc) = q.on_line(&o, &d);
                let disc = qb * qb - 4.0 * qa * qc;
                if disc < 0.0 {
                    continue;
                }
                for s in [
                    (-qb - disc.sqrt()) / (2.0 * qa),
                    (-qb + disc.sqrt()) / (2.0 * qa),
                ] {
                    let t = o + d * s;
                    // Near a fold the root itself is only as precise as
                    // the square root of rounding.
                    let tol = if disc > 1e-6 { 1e-8 } else { 1e-5 };
                    assert!(
                        distance_to_pieces(&pieces, &t) < tol,
                        "case {case}: a point of the cut is missing: {t} at {phi} s {s} disc {disc}, {} away, {pieces:?}",
                        distance_to_pieces(&pieces, &t)
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 20_000, "only {checked} points of cuts checked");
    }

    /// Special positions: a sphere centred on the axis cuts two circles,
    /// or one where its radius is the cylinder's; a sphere touching the
    /// cylinder from outside meets it at one point; one that misses it
    /// does not meet it.
    #[test]
    fn special_positions_give_circles_one_point_or_nothing() {
        let cyl = Locus::Cylinder {
            a: V::zeros(),
            d: V::z(),
            r: 1.0,
        };
        let mut pieces = Pieces::new();
        let sphere = |c: V, r: f64| Locus::Sphere { c, r };
        intersect_into(
            [cyl, sphere(V::new(0.0, 0.0, 0.3), 2.0)].into_iter(),
            &mut pieces,
        )
        .unwrap();
        assert_eq!(pieces.len(), 2);
        for p in &pieces {
            for k in 0..16 {
                let t = p.at(&[k as f64]);
                assert!(((t.z - 0.3).abs() - 3.0f64.sqrt()).abs() < 1e-9, "{t}");
            }
        }
        intersect_into(
            [cyl, sphere(V::new(0.0, 0.0, 0.3), 1.0)].into_iter(),
            &mut pieces,
        )
        .unwrap();
        assert_eq!(pieces.len(), 1, "{pieces:?}");
        assert!((pieces[0].at(&[1.0]).z - 0.3).abs() < 1e-6);
        intersect_into(
            [cyl, sphere(V::new(3.0, 0.0, 0.3), 2.0)].into_iter(),
            &mut pieces,
        )
        .unwrap();
        let [Piece::Point(p)] = pieces.as_slice() else {
            panic!("not one point: {pieces:?}");
        };
        assert!((p - V::new(1.0, 0.0, 0.3)).norm() < 1e-6, "{p}");
        assert_eq!(
            intersect_into(
                [cyl, sphere(V::new(3.5, 0.0, 0.3), 2.0)].into_iter(),
                &mut pieces
            ),
            Err(TransFail::Empty)
        );
    }

    /// A third quadric crossing the loops: the points where it does, each
    /// on all three surfaces, the sampled one among them.
    #[test]
    fn a_third_quadric_crossing_the_loops_gives_points() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(72);
        for case in 0..300 {
            let x = V::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            );
            let [first, second] = pair_through(&x, &mut rng);
            let c = x + unit(&mut rng) * rng.gen_range(0.1..2.0);
            let third = match second {
                Locus::Sphere { .. } => {
                    let [other, _] = pair_through(&x, &mut rng);
                    other
                }
                _ => Locus::Sphere {
                    c,
                    r: (x - c).norm(),
                },
            };
            let loci = [first, second, third];
            let mut pieces = Pieces::new();
            if intersect_into(loci.iter().copied(), &mut pieces).is_err() {
                panic!("case {case}: no intersection for {loci:?}");
            }
            assert!(
                pieces.iter().all(|p| matches!(p, Piece::Point(_))),
                "case {case}: {pieces:?}"
            );
            assert!(
                distance_to_pieces(&pieces, &x) < 1e-8,
                "case {case}: the sampled point is missing"
            );
            for p in &pieces {
                for l in &loci {
                    assert!(
                        residual(l, &p.at(&[])).abs() < 1e-9,
                        "case {case}: a point is off a surface"
                    );
                }
            }
        }
    }

    /// Runs `check` on the loops where two random loci through a random
    /// point `x` meet, in `n` cases: `(case, x, loop, rng)`.
    fn each_loop(
        seed: u64,
        n: usize,
        mut check: impl FnMut(usize, &V, &Curve, &mut rand_chacha::ChaCha8Rng),
    ) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for case in 0..n {
            let x = unit(&mut rng) * rng.gen_range(0.0..1.0);
            let loci = pair_through(&x, &mut rng);
            let mut pieces = Pieces::new();
            intersect_into(loci.iter().copied(), &mut pieces)
                .unwrap_or_else(|e| panic!("case {case}: {e:?} for {loci:?}"));
            for piece in &pieces {
                if let Piece::Curve(curve) = piece {
                    check(case, &x, curve, &mut rng);
                }
            }
        }
    }

    /// A loop's analytic tangent is the derivative of its points
    /// (a central difference), and its point is [`Curve::at`]'s.
    #[test]
    fn the_tangent_is_the_derivative_of_the_loop() {
        let mut checked = 0;
        each_loop(43, 200, |case, _, curve, _| {
            let forms = curve.ruling_forms();
            for i in 0..100 {
                let psi = -3.1 + 0.062 * i as f64;
                let Some((p, v)) = curve.at_rate(&forms, psi) else {
                    continue;
                };
                assert!((p - curve.at(psi)).norm() < 1e-12, "case {case}");
                let h = 1e-5;
                let want = (curve.at(psi + h) - curve.at(psi - h)) / (2.0 * h);
                assert!(
                    (v - want).norm() < 1e-5 * (1.0 + want.norm()),
                    "case {case} ψ {psi}: {v:?} against {want:?}"
                );
                checked += 1;
            }
        });
        assert!(checked > 5000, "{checked}");
    }

    /// The loop's samples from the ruling forms (every index once, on an
    /// arc half of them mirrored) are its points at their angles, less the
    /// origin: to rounding, or where the root's square root nearly
    /// vanishes (an arc's ends) to the square root of rounding over α
    /// (which is small where the two axes are near parallel): samples only
    /// pick the basins and sides the refinements start from.
    #[test]
    fn the_ruling_forms_give_the_loops_points() {
        let (mut checked, mut to_rounding) = (0, 0);
        each_loop(47, 200, |case, x, curve, rng| {
            let t = x + unit(rng) * rng.gen_range(0.0..2.0);
            let mut seen = [false; 64];
            curve.sampled(64, &t, |i, p| {
                assert!(!seen[i], "case {case}: sample {i} twice");
                seen[i] = true;
                let psi = -PI + TAU * i as f64 / 64.0;
                let want = curve.at(psi) - t;
                let miss = (p - want).norm();
                assert!(miss < 1e-5, "case {case} ψ {psi}: {p:?} against {want:?}");
                checked += 1;
                to_rounding += usize::from(miss < 1e-13 * (1.0 + want.norm()));
            });
            assert!(seen.iter().all(|&s| s), "case {case}: {seen:?}");
        });
        assert!(checked > 10_000, "{checked}");
        assert!(
            to_rounding > checked * 95 / 100,
            "{to_rounding} of {checked}"
        );
    }

    /// The nearest point of a loop to a point anywhere is at least as near
    /// as the best of a dense sweep of the loop, and a point on the loop
    /// is its own nearest.
    #[test]
    fn the_nearest_point_of_a_loop_beats_a_dense_sweep() {
        let mut loops = 0;
        each_loop(41, 400, |case, x, curve, rng| {
            loops += 1;
            let n = 20_000;
            let sweep: Vec<V> = (0..=n)
                .map(|i| curve.at(-PI + TAU * i as f64 / n as f64))
                .collect();
            let on = sweep[rng.gen_range(0..n)];
            let miss = (curve.at(curve.nearest(&on)) - on).norm();
            assert!(miss < 1e-9, "case {case}: a loop point {miss} from itself");
            for _ in 0..4 {
                let t = x + unit(rng) * rng.gen_range(0.0..2.0);
                let got = (curve.at(curve.nearest(&t)) - t).norm();
                let best = sweep
                    .iter()
                    .map(|p| (p - t).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    got <= best + 1e-12,
                    "case {case}: {got} against the sweep's {best}"
                );
            }
        });
        assert!(loops > 200, "{loops}");
    }
}
