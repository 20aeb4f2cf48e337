//! Trigonometric polynomials of degree 2 in one angle, and their roots
//! over a turn: a discriminant along a family of lines or rotations
//! (`translation::curve`'s rulings, a two-angle family's second
//! constraint) is one.

use arrayvec::ArrayVec;
use std::f64::consts::{PI, TAU};

use crate::numeric::{bisect, SAME_ROOT};
use crate::tol::ROOT_WIDTH;

/// A discriminant within this share of its terms' size is rounding of
/// zero: 64 ulps of the terms leave the cancellation of a difference of
/// squares (`b² − 4ac`, `A² + B² − (cos α − C)²`) room.
pub const DISC_ROUNDING: f64 = 64.0 * f64::EPSILON;

/// A trigonometric polynomial of degree 2,
/// `k0 + k1 cos φ + k2 sin φ + k3 cos 2φ + k4 sin 2φ`, its coefficients
/// exact (to rounding) from eight samples.
pub struct TrigQuadratic {
    k: [f64; 5],
    /// Bound on |p''| over the turn.
    m2: f64,
}

impl TrigQuadratic {
    /// From `f` at the eight angles `−π + jπ/4`, given their cosine and
    /// sine, exact (to rounding) for a polynomial of degree 2; `f` returns
    /// the value and the size of its terms, the largest of which comes
    /// back beside it (for a rounding floor).
    pub fn sampled(f: impl Fn(f64, f64) -> (f64, f64)) -> (TrigQuadratic, f64) {
        let mut k = [0.0; 5];
        let mut terms: f64 = 0.0;
        for (c1, s1) in EIGHTHS {
            let (v, size) = f(c1, s1);
            terms = terms.max(size);
            let (c2, s2) = (c1 * c1 - s1 * s1, 2.0 * s1 * c1);
            k[0] += v / 8.0;
            for (kk, w) in k[1..].iter_mut().zip([c1, s1, c2, s2]) {
                *kk += v * w / 4.0;
            }
        }
        let m2 = k[1].abs() + k[2].abs() + 4.0 * (k[3].abs() + k[4].abs());
        (TrigQuadratic { k, m2 }, terms)
    }

    /// Whether every coefficient is within `zero` of zero.
    pub fn vanishes_within(&self, zero: f64) -> bool {
        self.k.iter().all(|k| k.abs() <= zero)
    }

    /// The root between the ends `lo` and `hi` of a cell, where the value
    /// changes sign and the slope does not vanish, from its middle (of
    /// cosine and sine `mid`): Newton steps, kept inside the bracket by
    /// halving where one would leave it, the cosine and sine turned along
    /// by each small step ([`turned`]).
    fn root_in(&self, lo: &End, mid: (f64, f64), hi: &End) -> f64 {
        let rising = hi.p > lo.p;
        let (mut a, mut b) = (lo.phi, hi.phi);
        let mut x = 0.5 * (a + b);
        let (mut c, mut s) = mid;
        for _ in 0..ROOT_STEPS {
            let (p, dp) = self.at_cs(c, s);
            if p == 0.0 {
                return x;
            }
            if (p > 0.0) == rising {
                b = x;
            } else {
                a = x;
            }
            let next = x - p / dp;
            let next = if next > a && next < b {
                next
            } else {
                0.5 * (a + b)
            };
            if (next - x).abs() <= ROOT_WIDTH {
                return next;
            }
            (c, s) = turned(c, s, next - x, next);
            x = next;
        }
        x
    }

    /// Value and slope at φ.
    pub fn at(&self, phi: f64) -> (f64, f64) {
        let (s, c) = phi.sin_cos();
        self.at_cs(c, s)
    }

    /// Value and slope at the φ of cosine `c` and sine `s`.
    fn at_cs(&self, c: f64, s: f64) -> (f64, f64) {
        let k = &self.k;
        let (s2, c2) = (2.0 * s * c, c * c - s * s);
        (
            k[0] + k[1] * c + k[2] * s + k[3] * c2 + k[4] * s2,
            -k[1] * s + k[2] * c + 2.0 * (k[4] * c2 - k[3] * s2),
        )
    }

    /// The arcs between neighbouring `roots` (sorted, over one turn, as
    /// [`Self::roots`] gives them; the last arc runs across the seam to
    /// the first root plus 2π), each with whether the polynomial is
    /// positive inside (at its middle).
    pub fn arcs<'a>(&'a self, roots: &'a [f64]) -> impl Iterator<Item = (f64, f64, bool)> + 'a {
        let n = roots.len();
        (0..n).map(move |i| {
            let lo = roots[i];
            let hi = if i + 1 < n {
                roots[i + 1]
            } else {
                roots[0] + TAU
            };
            (lo, hi, self.value(0.5 * (lo + hi)) > 0.0)
        })
    }

    /// Value at φ.
    pub fn value(&self, phi: f64) -> f64 {
        self.at(phi).0
    }

    /// Whether it stays farther than `zero` from zero over the whole turn,
    /// on one side: its constant term outweighs the amplitudes of its two
    /// harmonics (`|k1 cos φ + k2 sin φ| ≤ √(k1² + k2²)`), with room for
    /// their rounding.
    fn keeps_its_sign(&self, zero: f64) -> bool {
        let k = &self.k;
        let swing = k[1].hypot(k[2]) + k[3].hypot(k[4]);
        k[0].abs() - swing > zero + 4.0 * f64::EPSILON * (k[0].abs() + swing)
    }

    /// Its roots over one turn, sorted: where it changes sign, and where
    /// it touches zero to within `zero`. Cells of the turn are excluded by
    /// a second-order bound at their middle; a cell where the slope cannot
    /// vanish holds at most one root, found by bisection; others are
    /// halved down to [`TOUCH_WIDTH`], where an extremum within `zero` of
    /// zero is a touching root.
    pub fn roots(&self, zero: f64) -> ArrayVec<f64, 8> {
        let mut out: ArrayVec<f64, 8> = ArrayVec::new();
        if self.keeps_its_sign(zero) {
            return out;
        }
        // The cells' ends carry their cosine, sine and value: a cell's
        // middle is its ends' bisector (no sine or cosine), and is shared
        // by the two halves.
        let end = |phi: f64, c: f64, s: f64| End {
            phi,
            c,
            s,
            p: self.at_cs(c, s).0,
        };
        let ends: [End; 9] = std::array::from_fn(|i| {
            let (c, s) = EIGHTHS[i % 8];
            end(-PI + TAU * i as f64 / 8.0, c, s)
        });
        let mut cells: ArrayVec<(End, End), 64> = ArrayVec::new();
        cells.extend(ends.windows(2).map(|w| (w[0], w[1])));
        let f = |phi: f64| self.value(phi);
        // Roots closer than `apart` are one (touching ones are placed to
        // the width of their cell).
        let push = |x: f64, apart: f64, out: &mut ArrayVec<f64, 8>| {
            if !out.iter().any(|o| (o - x).abs() < apart) {
                let _ = out.try_push(x);
            }
        };
        while let Some((lo, hi)) = cells.pop() {
            let (h, mid) = (hi.phi - lo.phi, 0.5 * (lo.phi + hi.phi));
            let (cm, sm) = if h > BISECTOR_WIDTH {
                let (c, s) = (lo.c + hi.c, lo.s + hi.s);
                let inv = 1.0 / (c * c + s * s).sqrt();
                (c * inv, s * inv)
            } else {
                let (s, c) = mid.sin_cos();
                (c, s)
            };
            let (p, dp) = self.at_cs(cm, sm);
            if p.abs() > dp.abs() * 0.5 * h + self.m2 * h * h / 8.0 + zero {
                continue;
            }
            let crosses = (lo.p < 0.0) != (hi.p < 0.0);
            if dp.abs() > 0.5 * self.m2 * h {
                // Monotone on the cell.
                if crosses {
                    push(self.root_in(&lo, (cm, sm), &hi), SAME_ROOT, &mut out);
                }
            } else if h < TOUCH_WIDTH || cells.is_full() {
                // Within rounding of zero near an extremum, roots a cell
                // apart (a sign change in rounding) are one touching root.
                if p.abs() <= zero {
                    push(mid, 4.0 * TOUCH_WIDTH, &mut out);
                } else if crosses {
                    push(bisect(&f, lo.phi, hi.phi), SAME_ROOT, &mut out);
                }
            } else {
                let m = End {
                    phi: mid,
                    c: cm,
                    s: sm,
                    p,
                };
                cells.push((lo, m));
                cells.push((m, hi));
            }
        }
        out.sort_by(f64::total_cmp);
        out
    }
}

/// Steps shorter than this (radians) turn a cosine and sine by the
/// Taylor series of the step's (to its 7th power: the first term left
/// out is below 1e-21 of one), longer ones take them from the angle.
const TAYLOR_STEP: f64 = 1e-2;

/// The cosine and sine of `phi = φ + h` from `c` and `s`, φ's.
fn turned(c: f64, s: f64, h: f64, phi: f64) -> (f64, f64) {
    if h.abs() >= TAYLOR_STEP {
        let (s, c) = phi.sin_cos();
        return (c, s);
    }
    let h2 = h * h;
    let ch = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0));
    let sh = h * (1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0)));
    (c * ch - s * sh, s * ch + c * sh)
}

/// One end of a cell of [`TrigQuadratic::roots`]: its angle, the angle's
/// cosine and sine, and the value there.
#[derive(Debug, Clone, Copy)]
struct End {
    phi: f64,
    c: f64,
    s: f64,
    p: f64,
}

/// Cosines and sines of `−π + jπ/4`, j = 0…7.
const EIGHTHS: [(f64, f64); 8] = {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    [
        (-1.0, 0.0),
        (-h, -h),
        (0.0, -1.0),
        (h, -h),
        (1.0, 0.0),
        (h, h),
        (0.0, 1.0),
        (-h, h),
    ]
};

/// Cells wider than this (radians) take their middle's cosine and sine
/// from the bisector of their ends' (a rounding of an ulp a level); the
/// narrower ones, where that would have added up over 10 levels, from
/// the angle.
const BISECTOR_WIDTH: f64 = 1e-3;

/// Cells of the turn narrower than this (radians) are not halved further
/// when searching the discriminant's roots: an extremum within rounding of
/// zero there is a touching root, placed to this width (the point it gives
/// is then on both surfaces to the square of it).
const TOUCH_WIDTH: f64 = 1e-7;

/// Newton steps at most for a simple root of the discriminant (each
/// squares the error once near it; halvings where a step would leave the
/// bracket).
const ROOT_STEPS: usize = 60;

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A polynomial said to keep its sign stays on one side of zero,
    /// farther than the floor, over a dense sweep; one that changes sign
    /// is never said to.
    #[test]
    fn one_said_to_keep_its_sign_keeps_it() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut kept, mut crossing) = (0, 0);
        for _ in 0..2000 {
            let mut k = [0.0; 5];
            k.iter_mut().for_each(|x| *x = rng.gen_range(-1.0..1.0));
            k[0] *= 3.0;
            let p = TrigQuadratic { k, m2: 0.0 };
            let zero = 1e-3;
            let values: Vec<f64> = (0..4000)
                .map(|i| p.value(-PI + TAU * i as f64 / 4000.0))
                .collect();
            let changes = values.iter().any(|v| *v > 0.0) && values.iter().any(|v| *v < 0.0);
            if p.keeps_its_sign(zero) {
                kept += 1;
                assert!(values.iter().all(|v| v.abs() > zero) && !changes, "{k:?}");
            }
            crossing += usize::from(changes);
        }
        assert!(
            kept > 200 && crossing > 200,
            "{kept} kept, {crossing} crossing"
        );
    }

    /// A cosine and sine turned by a step are those of the angle plus the
    /// step, to a few ulps, on both sides of the Taylor bound.
    #[test]
    fn a_turned_cosine_and_sine_are_the_sums() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..100_000 {
            let phi = rng.gen_range(-PI..PI);
            let h = rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-12..0));
            let (s, c) = phi.sin_cos();
            let (tc, ts) = turned(c, s, h, phi + h);
            let (ws, wc) = (phi + h).sin_cos();
            assert!(
                (tc - wc).abs() < 4e-16 && (ts - ws).abs() < 4e-16,
                "φ {phi} h {h}: ({tc}, {ts}) against ({wc}, {ws})"
            );
        }
    }
}
