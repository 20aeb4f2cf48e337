//! One-variable numerics shared by the rotational and translational
//! synthesis and by projection: bisection, golden-section search, root
//! finding on an interval, and "sample, keep the best, refine".
//!
//! Nothing here knows about geometry; every function works on a plain
//! `Fn(f64) -> f64` and allocates nothing.

use arrayvec::ArrayVec;
use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

use crate::tol::{ROOT_SAMPLES, ROOT_WIDTH};

/// Free parameters of a solution (rotational first, then translational):
/// at most six, stored inline.
pub type Params = ArrayVec<f64, 6>;

/// The golden ratio's conjugate (√5 − 1)/2: the shrink factor of golden
/// section, and the stride of the low-discrepancy sample sequences.
pub const GOLDEN: f64 = 0.618_033_988_749_894_9;

/// Coordinate `j` (in [0, 1)) of point `k` of the golden-ratio sequence
/// the deterministic spread samples and starts are drawn from.
pub fn golden(k: usize, j: usize) -> f64 {
    ((k * (2 * j + 1)) as f64 * GOLDEN).fract()
}

/// The cosines and sines of the [`ROOT_SAMPLES`] angles −π + 2πi/n at
/// which closed curves are sampled for their roots, computed once: each
/// as [`f64::sin_cos`] gives it at its angle, so that a sample taken from
/// the table is the one evaluated there.
pub fn turn_samples() -> &'static [(f64, f64); ROOT_SAMPLES] {
    static TABLE: OnceLock<[(f64, f64); ROOT_SAMPLES]> = OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let (s, c) = (-PI + TAU * i as f64 / ROOT_SAMPLES as f64).sin_cos();
            (c, s)
        })
    })
}

/// Golden-section iterations: 60 shrink a bracket by 0.618⁶⁰ ≈ 3e-13 of
/// its width, below the angular resolution the callers need before their
/// Newton polish.
const GOLDEN_ITERATIONS: usize = 60;

/// Bisection iterations: a safety bound, [`ROOT_WIDTH`] stops it first.
const BISECTION_ITERATIONS: usize = 200;

/// Step of the central differences in [`refine_max`]: near the cube root
/// of the machine epsilon, where truncation and rounding errors of a
/// second difference balance for O(1) functions.
const NEWTON_STEP: f64 = 1e-5;

/// Newton steps of [`refine_max`] after the golden section (quadratic
/// convergence: four take it to full precision).
const NEWTON_ITERATIONS: usize = 4;

/// Two roots closer than this (radians or metres) are one root.
pub const SAME_ROOT: f64 = 1e-9;

/// The bracket `[a, b]` narrowed onto a maximum of `f` by golden section
/// (one evaluation an iteration: the interior point kept is the next
/// bracket's other one, as `GOLDEN² = 1 − GOLDEN`).
pub fn golden_section(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    golden_section_n(f, a, b, GOLDEN_ITERATIONS)
}

/// [`golden_section`] for `iterations`.
fn golden_section_n(
    f: &impl Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    iterations: usize,
) -> (f64, f64) {
    let g = GOLDEN;
    let (mut m1, mut m2) = (b - g * (b - a), a + g * (b - a));
    let (mut f1, mut f2) = (f(m1), f(m2));
    for _ in 0..iterations {
        if f1 > f2 {
            (b, m2, f2) = (m2, m1, f1);
            m1 = b - g * (b - a);
            f1 = f(m1);
        } else {
            (a, m1, f1) = (m1, m2, f2);
            m2 = a + g * (b - a);
            f2 = f(m2);
        }
    }
    (a, b)
}

/// Refines a maximum of `f` near `x0` (bracket `x0 ± half`, clamped to
/// `[lo, hi]`): golden section, then Newton steps on the numerical
/// derivative for full precision. Returns the best point seen.
///
/// ```
/// let f = |x: f64| -(x - 0.3) * (x - 0.3);
/// let x = pmf::numeric::refine_max(&f, 0.0, 1.0, -1.0, 1.0);
/// assert!((x - 0.3).abs() < 1e-9);
/// ```
pub fn refine_max(f: &impl Fn(f64) -> f64, x0: f64, half: f64, lo: f64, hi: f64) -> f64 {
    refine_max_in(f, (x0, half), lo, hi, GOLDEN_ITERATIONS)
}

/// [`refine_max`] with `iterations` of golden section (fewer when a
/// polish of the caller's own follows: its Newton steps start within
/// `2·half·GOLDEN^iterations` of the maximum).
pub fn refine_max_in(
    f: &impl Fn(f64) -> f64,
    (x0, half): (f64, f64),
    lo: f64,
    hi: f64,
    iterations: usize,
) -> f64 {
    let (a, b) = golden_section_n(f, (x0 - half).max(lo), (x0 + half).min(hi), iterations);
    let mut x = 0.5 * (a + b);
    let h = NEWTON_STEP;
    for _ in 0..NEWTON_ITERATIONS {
        let (fp, f0, fm) = (f(x + h), f(x), f(x - h));
        let d1 = (fp - fm) / (2.0 * h);
        let d2 = (fp - 2.0 * f0 + fm) / (h * h);
        if d2.is_nan() || d2 >= 0.0 || !d1.is_finite() {
            break;
        }
        let nx = (x - d1 / d2).clamp(lo, hi);
        if f(nx) < f0 {
            break;
        }
        x = nx;
    }
    if f(x) >= f(x0) {
        x
    } else {
        x0
    }
}

/// A root of `f` in `[a, b]` where `f(a)` and `f(b)` have opposite signs,
/// to a bracket narrower than [`ROOT_WIDTH`]: Illinois steps (regula
/// falsi that halves the value kept twice on one side), with a bisection
/// step whenever three steps have not halved the bracket, and bisection
/// alone once a value is not finite. Near a simple root it converges as
/// fast as the secant; at worst it takes three steps per halving.
///
/// ```
/// let x = pmf::numeric::bisect(&|x: f64| x.cos() - x, 0.0, 1.0);
/// assert!((x.cos() - x).abs() < 1e-14);
/// ```
pub fn bisect(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    bisect_from(f, (a, f(a)), (b, f(b)))
}

/// [`bisect`] from ends whose values `f(a)`, `f(b)` are known.
pub fn bisect_from(
    f: &impl Fn(f64) -> f64,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
) -> f64 {
    let neg = fa < 0.0;
    let mut secant = fa.is_finite() && fb.is_finite() && (fb < 0.0) != neg;
    // The bracket's width three steps ago, the steps since, and which
    // side the last Illinois step moved (0 after a bisection).
    let (mut checkpoint, mut steps, mut side) = ((b - a).abs(), 0, 0);
    for _ in 0..BISECTION_ITERATIONS {
        let width = (b - a).abs();
        if width < ROOT_WIDTH {
            break;
        }
        let mut halve = !secant;
        if steps == 3 {
            halve |= width > 0.5 * checkpoint;
            (checkpoint, steps) = (width, 0);
        }
        let mid = 0.5 * (a + b);
        let m = if halve {
            mid
        } else {
            let x = (a * fb - b * fa) / (fb - fa);
            if x.is_finite() && (x - a) * (x - b) < 0.0 {
                x
            } else {
                halve = true;
                mid
            }
        };
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        secant &= fm.is_finite();
        let moved = if (fm < 0.0) == neg {
            (a, fa) = (m, fm);
            -1
        } else {
            (b, fb) = (m, fm);
            1
        };
        if !halve && side == moved {
            // The same side twice: halve the other's value, so the next
            // step lands beyond the root.
            if moved == -1 {
                fb *= 0.5;
            } else {
                fa *= 0.5;
            }
        }
        side = if halve { 0 } else { moved };
        steps += 1;
    }
    0.5 * (a + b)
}

/// A function of one variable, searched by [`bracket_up`], [`illinois`],
/// [`golden_min`] and [`bisect_below`], whose evaluations may keep what they
/// saw (the best candidate of a search, say).
pub trait Probe {
    /// The value at `x` (`None` where it is not defined).
    fn at(&mut self, x: f64) -> Option<f64>;
    /// Whether what the search looks for has been seen, so that it may
    /// stop ([`illinois`] asks before each step).
    fn satisfied(&self) -> bool {
        false
    }
}

/// The bracket of a zero of `p`, increasing from `lo` (where it is
/// `f_lo < 0`): `hi` is doubled until `p(hi) ≥ 0`, and halved back toward
/// `lo` where `p` is undefined, at most `doublings` times. The bracket's
/// lower end with its value, and its upper end with its value (`None` when
/// undefined there at the last try).
///
/// ```
/// use pmf::numeric::{bracket_up, Probe};
/// struct Cube;
/// impl Probe for Cube {
///     fn at(&mut self, x: f64) -> Option<f64> {
///         Some(x * x * x - 20.0)
///     }
/// }
/// let ((lo, _), (hi, f_hi)) = bracket_up(&mut Cube, (0.0, -20.0), 1.0, 10);
/// assert_eq!((lo, hi), (2.0, 4.0));
/// assert!(f_hi.unwrap() >= 0.0);
/// ```
pub fn bracket_up(
    p: &mut impl Probe,
    (mut lo, mut f_lo): (f64, f64),
    mut hi: f64,
    doublings: usize,
) -> ((f64, f64), (f64, Option<f64>)) {
    let mut f_hi = p.at(hi);
    for _ in 0..doublings {
        match f_hi {
            Some(f) if f >= 0.0 => break,
            Some(f) => {
                (lo, f_lo) = (hi, f);
                hi *= 2.0;
            }
            None => hi = 0.5 * (lo + hi),
        }
        f_hi = p.at(hi);
    }
    ((lo, f_lo), (hi, f_hi))
}

/// Regula falsi with the Illinois modification on a bracket of a zero of
/// `p` (`f_lo < 0 ≤ f_hi`), until `p` is satisfied, undefined at a step,
/// or after `iterations` steps: the bracket then.
///
/// ```
/// use pmf::numeric::{illinois, Probe};
/// struct Square;
/// impl Probe for Square {
///     fn at(&mut self, x: f64) -> Option<f64> {
///         Some(x * x - 2.0)
///     }
/// }
/// let (lo, hi) = illinois(&mut Square, (0.0, -2.0), (2.0, 2.0), 60);
/// assert!((lo - 2f64.sqrt()).abs() < 1e-12 || (hi - 2f64.sqrt()).abs() < 1e-12);
/// ```
pub fn illinois(
    p: &mut impl Probe,
    (mut lo, mut f_lo): (f64, f64),
    (mut hi, mut f_hi): (f64, f64),
    iterations: usize,
) -> (f64, f64) {
    let mut side = 0;
    for _ in 0..iterations {
        if p.satisfied() {
            break;
        }
        let mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        let Some(f) = p.at(mid) else { break };
        if f < 0.0 {
            (lo, f_lo) = (mid, f);
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            (hi, f_hi) = (mid, f);
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
    }
    (lo, hi)
}

/// A minimum of `p` on `[a, b]` by golden section, one evaluation a step
/// (undefined counts as +∞), stopping as soon as a value at most `enough`
/// is seen, or after `iterations` steps: the better of the two inner
/// points, and the smaller of their values.
///
/// ```
/// use pmf::numeric::{golden_min, Probe};
/// struct Bowl;
/// impl Probe for Bowl {
///     fn at(&mut self, x: f64) -> Option<f64> {
///         Some((x - 0.7).abs())
///     }
/// }
/// let (x, v) = golden_min(&mut Bowl, 0.0, 2.0, f64::NEG_INFINITY, 60);
/// assert!((x - 0.7).abs() < 1e-9 && v < 1e-9);
/// ```
pub fn golden_min(
    p: &mut impl Probe,
    mut a: f64,
    mut b: f64,
    enough: f64,
    iterations: usize,
) -> (f64, f64) {
    let g = GOLDEN;
    let mut f = |x: f64| p.at(x).unwrap_or(f64::INFINITY);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iterations {
        if fc <= enough || fd <= enough {
            break;
        }
        if fc <= fd {
            (b, d, fd) = (d, c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    (if fc <= fd { c } else { d }, fc.min(fd))
}

/// The last point of `[lo, up]` where `p` is at most `level`, by
/// `iterations` bisections (`p(lo) ≤ level < p(up)`; undefined counts as
/// above).
///
/// ```
/// use pmf::numeric::{bisect_below, Probe};
/// struct Ramp;
/// impl Probe for Ramp {
///     fn at(&mut self, x: f64) -> Option<f64> {
///         Some(x)
///     }
/// }
/// assert!((bisect_below(&mut Ramp, 0.0, 4.0, 1.0, 60) - 1.0).abs() < 1e-12);
/// ```
pub fn bisect_below(
    p: &mut impl Probe,
    mut lo: f64,
    mut up: f64,
    level: f64,
    iterations: usize,
) -> f64 {
    for _ in 0..iterations {
        let mid = 0.5 * (lo + up);
        if p.at(mid).is_some_and(|v| v <= level) {
            lo = mid;
        } else {
            up = mid;
        }
    }
    lo
}

/// Most roots [`roots_on`] reports.
pub const MAX_ROOTS: usize = 16;

/// Roots of `f` on `[lo, hi]`: sign changes between samples (bisection),
/// and local minima of `|f|` that reach zero (touching or close pairs of
/// roots, refined by golden section then Newton). No heap allocation.
///
/// ```
/// let roots = pmf::numeric::roots_on(&|x: f64| x * x - 0.25, -1.0, 1.0, 64);
/// assert_eq!(roots.len(), 2);
/// assert!(roots.iter().all(|r| (r.abs() - 0.5).abs() < 1e-12));
/// ```
pub fn roots_on(
    f: &impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    samples: usize,
) -> ArrayVec<f64, MAX_ROOTS> {
    let step = (hi - lo) / samples as f64;
    roots_from(f, lo, hi, samples, |i| f(lo + step * i as f64))
}

/// [`roots_on`] from the samples' values `at(i)` (`f` at
/// `lo + i (hi − lo)/samples`, `i` from 0 to `samples`, each asked once),
/// however they were computed: `f` refines.
pub fn roots_from(
    f: &impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    samples: usize,
    at: impl Fn(usize) -> f64,
) -> ArrayVec<f64, MAX_ROOTS> {
    let mut out: ArrayVec<f64, MAX_ROOTS> = ArrayVec::new();
    let step = (hi - lo) / samples as f64;
    let x = |i: usize| lo + step * i as f64;
    let push = |v: f64, out: &mut ArrayVec<f64, MAX_ROOTS>| {
        if !out.iter().any(|o| (o - v).abs() < SAME_ROOT) {
            let _ = out.try_push(v);
        }
    };
    let (mut fp, mut fc) = (f64::NAN, at(0));
    for i in 0..=samples {
        let fnx = if i < samples { at(i + 1) } else { f64::NAN };
        if fc == 0.0 {
            push(x(i), &mut out);
        } else if fc.is_finite() && fnx.is_finite() && (fc < 0.0) != (fnx < 0.0) && fnx != 0.0 {
            push(bisect(f, x(i), x(i + 1)), &mut out);
        }
        // A local minimum of |f| without a sign change around it.
        if i > 0 && i < samples && fp.is_finite() && fc.is_finite() && fnx.is_finite() {
            let (a, m, b) = (fp.abs(), fc.abs(), fnx.abs());
            if m <= a
                && m <= b
                && (fp < 0.0) == (fnx < 0.0)
                && (fp < 0.0) == (fc < 0.0)
                && !dips_short(f, (x(i), step), (a, m, b), fc < 0.0)
            {
                // Extremum of f towards zero: above zero means two close
                // roots, at zero a touching one.
                let sgn = if fc < 0.0 { -1.0 } else { 1.0 };
                let h = |t: f64| -sgn * f(t);
                let t = refine_max(&h, x(i), step, lo.max(x(i) - step), hi.min(x(i) + step));
                let ht = h(t);
                if ht > 0.0 {
                    push(bisect(f, x(i - 1).max(lo), t), &mut out);
                    push(bisect(f, t, x(i + 1).min(hi)), &mut out);
                } else if ht > -TOUCHING_ROOT_EPS {
                    push(t, &mut out);
                }
            }
        }
        fp = fc;
        fc = fnx;
    }
    out
}

/// Whether `|f|`, sampled `(a, m, b)` at `x − step`, `x`, `x + step`
/// (one sign, negative or not, `m` the least), stays well away from zero
/// there: a shallow hump (its neighbours within [`SHALLOW`] times `m`) at
/// whose parabola's vertex `f` keeps its sign, at least half of `m` and
/// well above a touching root's [`TOUCHING_ROOT_EPS`]. A close pair of
/// roots or a touching one between the samples pulls the vertex through
/// or to zero, or makes the dip deep beside `m` (a sharp one, which the
/// parabola does not follow, is searched); a hump that only turns back
/// stays near `m`. One evaluation instead of a golden-section search.
fn dips_short(
    f: &impl Fn(f64) -> f64,
    (x, step): (f64, f64),
    (a, m, b): (f64, f64, f64),
    negative: bool,
) -> bool {
    let curvature = a - 2.0 * m + b;
    if a.max(b) > SHALLOW * m || curvature <= 0.0 || !curvature.is_finite() {
        return false;
    }
    let vertex = x + 0.5 * step * (a - b) / curvature;
    let fv = if negative { -f(vertex) } else { f(vertex) };
    fv >= 0.5 * m && fv > 2.0 * TOUCHING_ROOT_EPS
}

/// How far above its least sample `m` a hump's neighbours may be for
/// [`dips_short`] to read it from its parabola.
const SHALLOW: f64 = 4.0;

/// A minimum of `|f|` this close to zero counts as a touching (double)
/// root in [`roots_on`]: a fifth of the verification tolerance
/// ([`crate::tol::VERIFY_TOL`]), so a touching root kept at one rotation
/// still verifies at nearby ones, where the minimum moves by rounding.
const TOUCHING_ROOT_EPS: f64 = 0.2 * crate::tol::VERIFY_TOL;

/// The best sample of `score` over `intervals`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BestSample {
    /// Where.
    pub x: f64,
    /// Its score.
    pub score: f64,
    /// The sample spacing in its interval (a bracket half-width for
    /// [`refine_max`]).
    pub step: f64,
    /// The interval that holds it.
    pub interval: (f64, f64),
}

/// Samples `score` at `samples + 1` evenly spaced points of each interval
/// and keeps the best (the first of equals): `None` when no sample has a
/// finite score. The first half of "sample, keep the best, refine"; the
/// caller refines with [`refine_max`] within the bounds it needs.
pub fn best_on_intervals(
    score: &impl Fn(f64) -> f64,
    intervals: &[(f64, f64)],
    samples: usize,
) -> Option<BestSample> {
    let mut best = BestSample {
        x: 0.0,
        score: f64::NEG_INFINITY,
        step: 0.0,
        interval: (0.0, 0.0),
    };
    for &(lo, hi) in intervals {
        let step = (hi - lo) / samples as f64;
        for i in 0..=samples {
            let x = lo + step * i as f64;
            let s = score(x);
            if s > best.score {
                best = BestSample {
                    x,
                    score: s,
                    step,
                    interval: (lo, hi),
                };
            }
        }
    }
    best.score.is_finite().then_some(best)
}

/// [`best_on_intervals`] of `score` where `valid` holds (−∞ elsewhere),
/// asking `valid`, the costly part, in order of decreasing score until it
/// holds: the same sample (the first of equals), after as few of its calls
/// as the scores allow. At most `N` samples are held; beyond them every
/// sample is asked in turn, as [`best_on_intervals`] does.
pub fn best_valid_on_intervals<const N: usize>(
    score: &impl Fn(f64) -> f64,
    valid: &impl Fn(f64) -> bool,
    intervals: &[(f64, f64)],
    samples: usize,
) -> Option<BestSample> {
    let at = |k: u32, i: u32| {
        let (lo, hi) = intervals[k as usize];
        let step = (hi - lo) / samples as f64;
        (lo + step * i as f64, step, (lo, hi))
    };
    // (score, interval, sample) of every sample with a finite score.
    let mut seen: ArrayVec<(f64, u32, u32), N> = ArrayVec::new();
    for k in 0..intervals.len() as u32 {
        for i in 0..=samples as u32 {
            let s = score(at(k, i).0);
            if s > f64::NEG_INFINITY && seen.try_push((s, k, i)).is_err() {
                let masked = |x: f64| {
                    if valid(x) {
                        score(x)
                    } else {
                        f64::NEG_INFINITY
                    }
                };
                return best_on_intervals(&masked, intervals, samples);
            }
        }
    }
    seen.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    seen.iter().find_map(|&(score, k, i)| {
        let (x, step, interval) = at(k, i);
        valid(x).then_some(BestSample {
            x,
            score,
            step,
            interval,
        })
    })
}

/// The last point where `valid` holds on the way from `good` (where it
/// holds) to `bad` (where it does not), by bisection to `width`.
pub fn edge(mut valid: impl FnMut(f64) -> bool, mut good: f64, mut bad: f64, width: f64) -> f64 {
    while (bad - good).abs() > width {
        let m = 0.5 * (good + bad);
        if m == good || m == bad {
            break;
        }
        if valid(m) {
            good = m;
        } else {
            bad = m;
        }
    }
    good
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisect_finds_the_sign_change() {
        let r = bisect(&|x: f64| x.cos(), 0.0, 3.0);
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 1e-13);
    }

    /// Between samples that keep one sign, a close pair of roots, a
    /// touching root and a sharp dip through zero are each found (the
    /// parabola through the samples does not pass for them), and a hump
    /// that only turns back gives none, from one evaluation at its
    /// parabola's vertex; from given samples as from `f`'s own.
    #[test]
    fn a_hump_is_read_from_its_parabola_and_a_dip_is_searched() {
        let r = 0.3137;
        let pair = |x: f64| (x - r) * (x - r) - 1e-8;
        let touching = |x: f64| 5.0 * (x - r) * (x - r);
        let sharp = |x: f64| ((x - r) * (x - r) + 1e-12).sqrt() * 1e3 - 2e-3;
        let hump = |x: f64| 0.5 + (x - r) * (x - r);
        // A lopsided V just below a sample, whose parabola's vertex lands
        // far up its gentler side (a near-tangent residual's).
        let v_at = 0.2997;
        let lopsided = |x: f64| {
            let d = x - v_at;
            let slope = if d > 0.0 { 3e3 } else { -1e3 };
            slope * d - 1e-4
        };
        let step = 2.0 / 40.0;
        let at = |i: usize| -1.0 + step * i as f64;
        // The nearest sample is off the root, and every sample is of one sign.
        assert!((0..=40).all(|i| pair(at(i)) > 0.0 && sharp(at(i)) > 0.0));
        let found = |f: &dyn Fn(f64) -> f64| roots_on(&|x| f(x), -1.0, 1.0, 40);
        let pair_roots = found(&pair);
        assert_eq!(pair_roots.len(), 2, "{pair_roots:?}");
        assert!(pair_roots.iter().all(|x| pair(*x).abs() < 1e-15));
        let t = found(&touching);
        assert!(t.len() == 1 && (t[0] - r).abs() < 1e-6, "{t:?}");
        let sharp_roots = found(&sharp);
        assert_eq!(sharp_roots.len(), 2, "{sharp_roots:?}");
        assert!(found(&hump).is_empty());
        let v_roots = found(&lopsided);
        assert_eq!(v_roots.len(), 2, "{v_roots:?}");
        assert!(v_roots.iter().all(|x| lopsided(*x).abs() < 1e-12));
        let (a, m, b) = (hump(at(25)), hump(at(26)), hump(at(27)));
        assert!(m < a && m < b && dips_short(&hump, (at(26), step), (a, m, b), false));
        let given = roots_from(&pair, -1.0, 1.0, 40, |i| pair(at(i)));
        assert_eq!(given.as_slice(), pair_roots.as_slice());
    }

    #[test]
    fn roots_on_reports_a_touching_root() {
        let roots = roots_on(&|x: f64| (x - 0.2) * (x - 0.2), -1.0, 1.0, 64);
        assert_eq!(roots.len(), 1);
        assert!((roots[0] - 0.2).abs() < 1e-6);
    }

    /// Asked in order of its scores, `valid` gives the sample the masked
    /// scores' best would, the same way round (the first of equals), and
    /// is asked less; with too little room it asks every sample in turn.
    #[test]
    fn the_best_valid_sample_is_the_best_of_the_masked_scores() {
        use std::cell::Cell;
        let intervals = [(-3.0, -1.0), (-0.5, 2.5)];
        for k in 0..40 {
            let (a, b) = (0.37 * k as f64, 1.3 * k as f64);
            let score = |x: f64| (x - a).cos() + 0.3 * (3.0 * x).sin();
            let holds = |x: f64| (5.0 * x + b).sin() > 0.6 - 0.05 * k as f64;
            let asked = Cell::new(0usize);
            let valid = |x: f64| {
                asked.set(asked.get() + 1);
                holds(x)
            };
            let masked = |x: f64| {
                if holds(x) {
                    score(x)
                } else {
                    f64::NEG_INFINITY
                }
            };
            let want = best_on_intervals(&masked, &intervals, 64);
            let got = best_valid_on_intervals::<130>(&score, &valid, &intervals, 64);
            assert_eq!(got, want, "k {k}");
            assert!(asked.get() < 130, "k {k}: {} asked", asked.get());
            let few = best_valid_on_intervals::<10>(&score, &valid, &intervals, 64);
            assert_eq!(few, want, "k {k}, little room");
        }
        // Equal scores: the first sample, as best_on_intervals keeps.
        let flat = best_valid_on_intervals::<20>(&|_| 1.0, &|x| x > 0.25, &[(0.0, 1.0)], 8);
        assert_eq!(flat.map(|b| b.x), Some(0.375));
        assert!(best_valid_on_intervals::<20>(&|_| 1.0, &|_| false, &[(0.0, 1.0)], 8).is_none());
    }

    #[test]
    fn the_edge_is_the_last_valid_point_within_the_width() {
        for (good, bad) in [(0.0, 1.0), (1.0, 0.0), (0.3, 0.3 + 1e-9)] {
            let valid = |x: f64| (x - 0.3) * (good - 0.3) > 0.0 || x == 0.3;
            let x = edge(valid, good, bad, 1e-12);
            assert!(valid(x) && (x - 0.3).abs() <= 1e-12, "{good} {bad}: {x}");
        }
        // With no width, bisection ends where the bracket no longer halves.
        let x = edge(|x| x <= 1.0, 0.0, 2.0, 0.0);
        assert!(x <= 1.0 && 1.0 - x <= f64::EPSILON, "{x}");
    }

    #[test]
    fn best_on_intervals_keeps_the_best_sample_and_its_interval() {
        let f = |x: f64| -(x - 2.2).abs();
        let b = best_on_intervals(&f, &[(0.0, 1.0), (2.0, 3.0)], 10).unwrap();
        assert!((b.x - 2.2).abs() < 1e-12);
        assert_eq!(b.interval, (2.0, 3.0));
        assert!(best_on_intervals(&|_| f64::NEG_INFINITY, &[(0.0, 1.0)], 4).is_none());
    }
}
