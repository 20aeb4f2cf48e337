//! The nearest rotation of a [`RotFamily::TwoAngle`] family to a target,
//! computed in unit quaternions.
//!
//! The family is `q(φ) = a(φ) ⊗ qα ⊗ b(ψ(φ))`, with
//! `a = cos φ/2 + sin φ/2·v₁` and `b = cos ψ/2 + sin ψ/2·u₁`. This is
//! bilinear in the half-angles' cosines and sines `(α₀, α₁)` and
//! `(β₀, β₁)`:
//! - `q = Σ αᵢ βⱼ eᵢ ⊗ qα ⊗ fⱼ`, where `e = (1, v₁)` and `f = (1, u₁)`;
//! - its dot product with the target quaternion is a weighted sum of four
//!   products, and the trace score is `4 (q·q_T)² − 1`.
//!
//! The walk needs no half-angle: `(q·q_T)² = αᵀW ββᵀ Wᵀα` with `ααᵀ =
//! ½ (I + cos φ E₁ + sin φ E₂)` (and so for β), so the score is a bilinear
//! form `uᵀGv − 1` in `u = (1, cos φ, sin φ)` and `v = (1, cos ψ, sin ψ)`.
//! Two samples' rotations are apart by a chord that follows from the
//! half-angle differences `δ` (of φ) and `ε` (of ψ) alone:
//! `cos θ/2 = |cos δ cos ε − k sin δ sin ε|` with `k = v₁·(Rα u₁)`, so
//! `sin² θ/2 = (sin δ cos ε + k cos δ sin ε)² + (1 − k²) sin² ε`, whose
//! squares and products `sin δ cos δ = ½ sin 2δ` follow from the samples'
//! full angles, with no cancellation when they are close. The walk's
//! steps are a turn's 64th halved or doubled, whose cosines and sines
//! follow from each other, and it turns φ by them: a sample costs one
//! square root and one division (ψ's), and no sine, cosine or half-angle.

use arrayvec::ArrayVec;
use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};
use std::f64::consts::TAU;

use super::{doubled, Intervals, RotFamily, TwoAngle, FULL_TURN_SLACK};
use crate::numeric::{bisect, refine_max_in, BestSample, Params};

/// Central-difference step of the projection polish (radians).
const PROJECTION_DIFF_STEP: f64 = 1e-7;

/// Gauss–Newton steps of the projection polish (quadratic convergence from
/// the 1e-8 rad the score leaves: two suffice, three bound it).
const PROJECTION_POLISH_STEPS: usize = 3;

/// Below this `sin(θ/2)` from the target a climbed peak is polished too:
/// near a fold, where ψ turns fast, the slope's rounding leaves 1e-9 of
/// it, which the polish's residual (zero on the family) removes; farther,
/// the polish's differenced Jacobian would cost the climb's precision.
const POLISH_BELOW: f64 = 1e-4;

/// Samples per turn a two-angle projection's walk starts from (at least
/// one step an interval), before it shortens its step where the rotation
/// turns fast.
const PROJECTION_SAMPLES: usize = 64;

/// The share of the allowed gap a two-angle walk's next step aims at.
const WALK_AIM: f64 = 0.8;

/// Golden-section iterations of a two-angle projection's refinement
/// before its Newton steps and polish: 0.618²⁴ ≈ 1e-5 of the bracket.
const PROJECTION_GOLDEN: usize = 24;

/// Golden-section iterations of a refinement whose bracket stays off the
/// interval's ends, where the score is smooth and Newton steps converge
/// from 0.618¹² ≈ 3e-3 of the bracket.
const PROJECTION_GOLDEN_SMOOTH: usize = 12;

/// Largest chord `2 sin(θ/2)` between the rotations of neighbouring
/// samples of a two-angle projection's walk: where ψ turns fast with φ
/// (its second constraint's turn coefficients nearly vanish) a uniform
/// grid of 64 steps over a turn can step over the nearest rotation's
/// narrow peak of the trace score.
const PROJECTION_MAX_GAP: f64 = 0.2;

/// Smallest step (radians of φ) of that walk: below it the family turns
/// faster than the walk follows, and it steps on.
const PROJECTION_MIN_STEP: f64 = 1e-7;

/// Samples a two-angle projection's walk takes on one interval at its
/// finest: beyond them (a family that turns fast all along, ψ spinning
/// where its second constraint nearly degenerates) the smallest step
/// grows to what is left of the interval over this many.
const PROJECTION_WALK_BUDGET: usize = 2048;

/// The local maxima of the walk's score that a projection refines (the
/// best after refinement is kept).
const PROJECTION_CANDIDATES: usize = 3;

/// A warm-start parameter this far outside its interval (radians) still
/// belongs to it (intervals ends are bisected to [`crate::tol::ROOT_WIDTH`]).
const HINT_SLACK: f64 = 1e-9;

/// At an interval end the discriminant may round below zero: the warm
/// start steps inside by [`INSET_FIRST`], ten times more each try, up to
/// [`INSET_LAST`] (radians).
const INSET_FIRST: f64 = 1e-12;
/// See [`INSET_FIRST`].
const INSET_LAST: f64 = 1e-4;
/// Bisections of the last inset step toward the end (a thousandth of it).
const INSET_BISECTIONS: usize = 10;

/// Half-width (radians) of the bracket around a warm start: wide enough to
/// follow a master moving 0.2 rad between ticks, narrow enough to stay on
/// the tracked local optimum.
const WARM_START_HALF_WIDTH: f64 = 0.2;

/// The first probe (radians) uphill from a warm start: a master moves
/// less than that between most ticks, so the slope changes sign there and
/// the root is bracketed at once.
const TRACK_FIRST: f64 = 1e-3;

/// How far inside an interval's end (radians) the slope is probed: there
/// the discriminant is 1e-9 of its scale, far above its rounding, and the
/// slope's sign is the score's.
const FOLD_PROBE: f64 = 1e-9;

/// How much farther each next probe uphill goes (1e-3, 8e-3, 6.4e-2, then
/// the bracket's end).
const TRACK_GROWTH: f64 = 8.0;

/// The cosines and sines of φ/2 and ψ/2 at one sample (the second pair's
/// sign is either: a quaternion and its negation are one rotation).
type Halves = [[f64; 2]; 2];

/// A sample of a two-angle family's walk.
#[derive(Debug, Clone, Copy)]
struct Sample {
    /// The parameter φ.
    phi: f64,
    /// Its cosine and sine.
    phi_cs: [f64; 2],
    /// The cosine and sine of ψ, or `None` in a gap of the family.
    psi_cs: Option<[f64; 2]>,
    /// The trace score `trace(R⁻¹·target)` (3 at the target, 1 + 2 cos θ
    /// at an angle θ from it), −∞ in a gap.
    score: f64,
}

/// A step of the walk with its cosine and sine, and what the chord
/// between two samples a step apart takes from it ([`PhiChord`]).
#[derive(Debug, Clone, Copy)]
struct Step {
    h: f64,
    cs: [f64; 2],
    phi: PhiChord,
}

/// What the chord between two samples takes from the difference `2δ` of
/// their φ, of cosine and sine `(c, s)`: `sin δ cos δ`, `cos² δ`, `sin² δ`
/// (the last a division: worked out once a step, not once a sample).
#[derive(Debug, Clone, Copy)]
struct PhiChord {
    sdcd: f64,
    cd2: f64,
    sd2: f64,
}

impl PhiChord {
    fn of([c, s]: [f64; 2]) -> Self {
        let (sdcd, cd2) = (0.5 * s, 0.5 * (1.0 + c));
        PhiChord {
            sdcd,
            cd2,
            sd2: sdcd * sdcd / cd2,
        }
    }

    /// Between samples of cosines and sines `x` and `y` of φ.
    fn between(x: [f64; 2], y: [f64; 2]) -> Self {
        PhiChord::of(difference(x, y))
    }
}

/// The cosine and sine of `b − a` from those of `a` and `b`.
fn difference([c, s]: [f64; 2], [c2, s2]: [f64; 2]) -> [f64; 2] {
    [c * c2 + s * s2, c * s2 - s * c2]
}

impl Step {
    fn new(h: f64) -> Self {
        let (s, c) = h.sin_cos();
        Step::of(h, [c, s])
    }

    fn of(h: f64, cs: [f64; 2]) -> Self {
        Step {
            h,
            cs,
            phi: PhiChord::of(cs),
        }
    }

    /// Half this step (`cos h/2 = √((1 + cos h)/2)`, `sin h/2 = sin h /
    /// (2 cos h/2)`: steps stay below a quarter turn).
    fn halved(&self) -> Self {
        let [c, s] = self.cs;
        let ch = (0.5 * (1.0 + c)).sqrt();
        Step::of(0.5 * self.h, [ch, 0.5 * s / ch])
    }

    fn doubled(&self) -> Self {
        let [c, s] = self.cs;
        let (c2, s2) = doubled(c, s);
        Step::of(2.0 * self.h, [c2, s2])
    }

    /// The cosine and sine of φ + h from those of φ.
    fn turn(&self, [c, s]: [f64; 2]) -> [f64; 2] {
        let [ch, sh] = self.cs;
        [c * ch - s * sh, s * ch + c * sh]
    }
}

/// A two-angle family seen from one target rotation (see the module's
/// documentation).
struct Seen<'a> {
    two: &'a TwoAngle,
    /// `eᵢ ⊗ qα ⊗ fⱼ`.
    basis: [[Quaternion<f64>; 2]; 2],
    /// Their dot products with the target quaternion.
    towards: [[f64; 2]; 2],
    /// The target quaternion.
    target: Quaternion<f64>,
    /// The score's bilinear form `G` (see the module's documentation).
    form: [[f64; 3]; 3],
    /// `k = v₁·(Rα u₁)`.
    k: f64,
    /// `1 − k² = |v₁ × Rα u₁|²`.
    off: f64,
}

impl<'a> Seen<'a> {
    fn new(two: &'a TwoAngle, target: &Rotation3<f64>) -> Self {
        let target = *UnitQuaternion::from_rotation_matrix(target).quaternion();
        let qa = *UnitQuaternion::from_rotation_matrix(&two.ralpha).quaternion();
        let e = [
            Quaternion::identity(),
            Quaternion::from_imag(two.first.uf.into_inner()),
        ];
        let f = [
            Quaternion::identity(),
            Quaternion::from_imag(two.first.um.into_inner()),
        ];
        let basis = e.map(|ei| f.map(|fj| ei * qa * fj));
        let towards = basis.map(|row| row.map(|b| b.dot(&target)));
        let turned = two.ralpha * two.first.um.into_inner();
        let uf = two.first.uf.into_inner();
        // G_ab = ⟨E_a, W E_b Wᵀ⟩ with E₀ = I, E₁ = diag(1, −1), E₂ the swap.
        let w = &towards;
        let webw = |i: usize, k: usize| {
            let (a, b) = (w[i][0] * w[k][0], w[i][1] * w[k][1]);
            [a + b, a - b, w[i][0] * w[k][1] + w[i][1] * w[k][0]]
        };
        let (m00, m11, m01, m10) = (webw(0, 0), webw(1, 1), webw(0, 1), webw(1, 0));
        let form = [
            [0, 1, 2].map(|b| m00[b] + m11[b]),
            [0, 1, 2].map(|b| m00[b] - m11[b]),
            [0, 1, 2].map(|b| m01[b] + m10[b]),
        ];
        Seen {
            two,
            basis,
            towards,
            form,
            target,
            k: uf.dot(&turned),
            off: uf.cross(&turned).norm_squared(),
        }
    }

    /// The half-angles at φ, or `None` where the family has no rotation.
    /// Valid exactly where [`RotFamily::instance`] is (the same cosine and
    /// sine of φ decide).
    fn halves(&self, phi: f64) -> Option<Halves> {
        let (sh, ch) = (0.5 * phi).sin_cos();
        let (cp, sp) = doubled(ch, sh);
        let (c, s) = self.two.psi_cs(cp, sp)?;
        Some([[ch, sh], half(c, s)])
    }

    /// The sample at φ (its cosine and sine from φ/2's, as
    /// [`RotFamily::instance`] takes them).
    fn sample(&self, phi: f64) -> Sample {
        let (sh, ch) = (0.5 * phi).sin_cos();
        let (c, s) = doubled(ch, sh);
        self.sample_cs(phi, [c, s])
    }

    /// The sample at φ of cosine and sine `phi_cs`.
    fn sample_cs(&self, phi: f64, phi_cs: [f64; 2]) -> Sample {
        let psi_cs = self.two.psi_cs(phi_cs[0], phi_cs[1]).map(|(c, s)| [c, s]);
        let score = psi_cs.map_or(f64::NEG_INFINITY, |[c, s]| {
            let g = &self.form;
            let gv = g.map(|row| row[0] + row[1] * c + row[2] * s);
            gv[0] + gv[1] * phi_cs[0] + gv[2] * phi_cs[1] - 1.0
        });
        Sample {
            phi,
            phi_cs,
            psi_cs,
            score,
        }
    }

    fn score(&self, phi: f64) -> f64 {
        self.sample(phi).score
    }

    /// `d·d′`, an eighth of the trace score's derivative along φ, with
    /// `d = αᵀWβ` (see the module's documentation), `α′ = ½ α⊥` and
    /// `β′ = ½ ψ′ β⊥`: unchanged by the sign of `β`; NaN in a gap.
    fn slope(&self, phi: f64) -> f64 {
        let (sh, ch) = (0.5 * phi).sin_cos();
        let (cp, sp) = doubled(ch, sh);
        let Some((c, s, rate)) = self.two.psi_cs_rate(cp, sp) else {
            return f64::NAN;
        };
        let b = half(c, s);
        let w = &self.towards;
        let wb = [
            w[0][0] * b[0] + w[0][1] * b[1],
            w[1][0] * b[0] + w[1][1] * b[1],
        ];
        let wt = [
            w[0][1] * b[0] - w[0][0] * b[1],
            w[1][1] * b[0] - w[1][0] * b[1],
        ];
        let d = ch * wb[0] + sh * wb[1];
        let along = ch * wb[1] - sh * wb[0] + rate * (ch * wt[0] + sh * wt[1]);
        0.5 * d * along
    }

    /// The nearest local maximum of the trace score uphill from `x0`
    /// (the way its slope points) within `reach` of it on `(lo, hi)`:
    /// probes a step `first` away, then ×[`TRACK_GROWTH`] farther (a root
    /// next to `x0` is not stepped over to one beyond), and takes the root
    /// of the [`Self::slope`] between the last probe where the score rose
    /// and the first where it falls, by Illinois steps to rounding (the
    /// slope is linear in the error where the score is flat).
    /// [`Uphill::End`] where it still rises at `lo` or `hi` (a fold's
    /// square-root edge, where the slope is infinite).
    fn uphill(&self, x0: f64, (first, reach): (f64, f64), (lo, hi): (f64, f64)) -> Uphill {
        let x0 = off_the_ends(x0, (lo, hi));
        let g0 = self.slope(x0);
        if g0 == 0.0 {
            return Uphill::Root(x0);
        }
        if g0.is_nan() {
            return Uphill::Lost;
        }
        let dir = if g0 > 0.0 { 1.0 } else { -1.0 };
        let limit = if dir > 0.0 {
            (x0 + reach).min(hi)
        } else {
            (x0 - reach).max(lo)
        };
        // The last probe where the score rose.
        let (mut rising, mut d) = (x0, first);
        loop {
            let x = if (limit - x0).abs() <= d {
                limit
            } else {
                x0 + dir * d
            };
            let end = x == limit && (x == lo || x == hi);
            // At an interval's end (a fold) the slope is infinite, of
            // either sign as the discriminant rounds: it is taken
            // [`FOLD_PROBE`] inside, where its sign is the score's.
            let x = if end {
                match self.inside(x - dir * FOLD_PROBE, (lo, hi)) {
                    Some(x) if (x - rising) * dir > 0.0 => x,
                    _ => return Uphill::End(limit),
                }
            } else {
                x
            };
            let g = dir * self.slope(x);
            if g.is_nan() {
                return Uphill::Lost;
            }
            if g == 0.0 {
                return Uphill::Root(x);
            }
            if g < 0.0 {
                return Uphill::Root(bisect(&|x| self.slope(x), rising, x));
            }
            if end {
                return Uphill::End(limit);
            }
            if x == limit {
                return Uphill::Lost;
            }
            (rising, d) = (x, d * TRACK_GROWTH);
        }
    }

    /// `x` on `[lo, hi]` where the family has a rotation: at an interval
    /// end the discriminant may round below zero, so it steps inside by
    /// [`INSET_FIRST`], ten times more each try, up to [`INSET_LAST`].
    /// Then the last of those steps is bisected [`INSET_BISECTIONS`]
    /// times toward the end: at a fold the score falls like the square
    /// root of the distance to it.
    fn inside(&self, x: f64, (lo, hi): (f64, f64)) -> Option<f64> {
        let valid = |x: f64| self.score(x).is_finite();
        let (mut x, mut outer) = (x.clamp(lo, hi), None);
        let mut inset = INSET_FIRST;
        while !valid(x) && inset < INSET_LAST {
            outer = Some(x);
            x = x.clamp(lo + inset, hi - inset);
            inset *= 10.0;
        }
        if !valid(x) {
            return None;
        }
        if let Some(mut out) = outer {
            for _ in 0..INSET_BISECTIONS {
                let mid = 0.5 * (x + out);
                if valid(mid) {
                    x = mid;
                } else {
                    out = mid;
                }
            }
        }
        Some(x)
    }

    /// `phi`, polished where the family passes within [`POLISH_BELOW`] of
    /// the target.
    fn finish(&self, phi: f64) -> f64 {
        match self.residual(phi) {
            Some(e) if e.norm() <= POLISH_BELOW => self.polish(phi),
            _ => phi,
        }
    }

    /// The squared chord `4 sin²(θ/2)` between two samples' rotations
    /// (their matrices' squared Frobenius distance over 2), for samples
    /// less than half a turn of φ apart: 0 between two gaps, ∞ into or out
    /// of one.
    fn gap2(&self, x: &Sample, y: &Sample) -> f64 {
        self.gap2_by(x, y, || PhiChord::between(x.phi_cs, y.phi_cs))
    }

    /// [`Self::gap2`], with what φ's difference gives to it (`phi`).
    fn gap2_by(&self, x: &Sample, y: &Sample, phi: impl Fn() -> PhiChord) -> f64 {
        match (x.psi_cs, y.psi_cs) {
            (Some(p), Some(q)) => {
                // 2δ and 2ε are the differences of φ and of ψ.
                let PhiChord { sdcd, cd2, sd2 } = phi();
                let [c2e, s2e] = difference(p, q);
                let se2 = if c2e >= 0.0 {
                    0.5 * s2e * s2e / (1.0 + c2e)
                } else {
                    0.5 * (1.0 - c2e)
                };
                let (ce2, sece) = (1.0 - se2, 0.5 * s2e);
                let k = self.k;
                let along2 = sd2 * ce2 + 2.0 * k * sdcd * sece + k * k * cd2 * se2;
                4.0 * (along2 + self.off * se2).max(0.0)
            }
            (None, None) => 0.0,
            _ => f64::INFINITY,
        }
    }

    /// The vector part of `q⁻¹ ⊗ q_T` on its positive side: `sin(θ/2)`
    /// times the axis from the family's rotation at φ to the target.
    fn residual(&self, phi: f64) -> Option<Vector3<f64>> {
        let [a, b] = self.halves(phi)?;
        let bs = &self.basis;
        let q =
            (bs[0][0] * b[0] + bs[0][1] * b[1]) * a[0] + (bs[1][0] * b[0] + bs[1][1] * b[1]) * a[1];
        let r = q.conjugate() * self.target;
        Some(if r.w < 0.0 { -r.imag() } else { r.imag() })
    }

    /// Gauss–Newton on [`Self::residual`] from `phi`: the trace score's
    /// optimum is flat (an error δφ costs only δφ²), so it fixes φ to about
    /// 1e-8 rad; this residual is linear in δφ and fixes it to rounding.
    /// Keeps `phi` if a step does not bring the family closer.
    fn polish(&self, mut phi: f64) -> f64 {
        let h = PROJECTION_DIFF_STEP;
        for _ in 0..PROJECTION_POLISH_STEPS {
            let (Some(e0), Some(ep), Some(em)) = (
                self.residual(phi),
                self.residual(phi + h),
                self.residual(phi - h),
            ) else {
                break;
            };
            let j = (ep - em) / (2.0 * h);
            let jj = j.norm_squared();
            if jj < crate::tol::UNDERFLOW_GUARD {
                break;
            }
            let step = j.dot(&e0) / jj;
            if !step.is_finite() {
                break;
            }
            match self.residual(phi - step) {
                Some(e1) if e1.norm() < e0.norm() => phi -= step,
                _ => break,
            }
        }
        phi
    }

    /// The best [`PROJECTION_CANDIDATES`] local maxima of the trace score
    /// on `interval`, each with the half-width of the bracket around it: a
    /// walk from the interval's start whose step (at most
    /// 1/[`PROJECTION_SAMPLES`] of a turn) halves until neighbouring
    /// rotations are within [`PROJECTION_MAX_GAP`] and within
    /// `sin(θ/2) ≤ θ/2` of the nearer one's angle θ to the target (near
    /// it, where ψ turns fast, the family can loop past it between two
    /// samples that are both close).
    ///
    /// With them, the largest chord between neighbouring samples (∞ into
    /// or out of a gap): the trace score's `cos(θ/2)` is ½-Lipschitz in
    /// the arc, so between any two neighbours it exceeds the better one by
    /// at most a quarter of their arc.
    fn peaks(&self, (lo, hi): (f64, f64)) -> (ArrayVec<BestSample, PROJECTION_CANDIDATES>, f64) {
        let mut peaks: ArrayVec<BestSample, PROJECTION_CANDIDATES> = ArrayVec::new();
        let mut keep = |x: f64, score: f64, step: f64| {
            let c = BestSample {
                x,
                score,
                step,
                interval: (lo, hi),
            };
            keep_peak(&mut peaks, c);
        };
        let coarse = Step::new((hi - lo).min(TAU / PROJECTION_SAMPLES as f64));
        // (φ, score) of the sample before `cur`.
        let mut prev: Option<(f64, f64)> = None;
        let mut cur = self.sample(lo);
        let mut step = coarse;
        let (mut taken, mut widest2) = (0usize, 0.0f64);
        while cur.phi < hi {
            taken += 1;
            let min_step = if taken < PROJECTION_WALK_BUDGET {
                PROJECTION_MIN_STEP
            } else {
                PROJECTION_MIN_STEP.max((hi - cur.phi) / PROJECTION_WALK_BUDGET as f64)
            };
            let (next, gap2, grow, used) = self.walk_step(&cur, step, min_step, hi);
            widest2 = widest2.max(gap2);
            let h = next.phi - cur.phi;
            // `cur` is a local maximum between its neighbours.
            let before = prev.map_or(f64::NEG_INFINITY, |(_, s)| s);
            if cur.score >= before && cur.score >= next.score {
                let back = prev.map_or(h, |(x, _)| cur.phi - x);
                keep(cur.phi, cur.score, back.max(h));
            }
            prev = Some((cur.phi, cur.score));
            cur = next;
            // The step grows where the last one had room ([`Self::walk_step`]);
            // else it stays: most steps then take one evaluation.
            step = if !grow {
                used
            } else if 2.0 * used.h >= coarse.h {
                coarse
            } else {
                used.doubled()
            };
            if h <= 0.0 {
                break;
            }
        }
        if prev.is_none_or(|(_, s)| cur.score >= s) {
            let back = prev.map_or(coarse.h, |(x, _)| cur.phi - x);
            keep(cur.phi, cur.score, back);
        }
        (peaks, widest2.sqrt())
    }

    /// The next sample of the walk after `cur`, a step of at most
    /// `step`, halved until neighbouring rotations are within
    /// [`PROJECTION_MAX_GAP`] and within the nearer one's `sin(θ/2)` of the
    /// target, or down to `min_step`; never a sliver before `hi`. With it,
    /// the squared gap taken, whether the next step may grow, and the step
    /// taken.
    fn walk_step(
        &self,
        cur: &Sample,
        mut step: Step,
        min_step: f64,
        hi: f64,
    ) -> (Sample, f64, bool, Step) {
        let left = hi - cur.phi;
        if step.h > left {
            step = Step::new(left);
        }
        loop {
            // No sliver of a step left before the end (a sample there
            // would bracket nothing).
            let (next, gap2) = if step.h >= 0.75 * left {
                let next = self.sample(hi);
                (next, self.gap2(cur, &next))
            } else {
                let next = self.sample_cs(cur.phi + step.h, step.turn(cur.phi_cs));
                (next, self.gap2_by(cur, &next, || step.phi))
            };
            // sin²(θ/2) = 1 − (q·q_T)² = (3 − score)/4 of the nearer one
            // (∞ from a gap's −∞ score).
            let near2 = (0.25 * (3.0 - cur.score.max(next.score))).max(0.0);
            let allowed2 = (PROJECTION_MAX_GAP * PROJECTION_MAX_GAP).min(near2);
            if gap2 <= allowed2 || step.h <= min_step {
                // The next step doubles when this one took less than
                // [`WALK_AIM`] of half the allowed gap (the gap grows
                // about linearly with the step), or was taken at the
                // smallest step over a larger gap (a fast turn, a gap's
                // edge): the squared ratio of allowed gap to gap below 1
                // or at least 4/AIM², compared without dividing.
                let grow = allowed2 < gap2 || allowed2 * WALK_AIM * WALK_AIM >= 4.0 * gap2;
                return (next, gap2, grow, step);
            }
            step = step.halved();
        }
    }
}

/// `x`, or [`FOLD_PROBE`] inside `(lo, hi)` where it is closer to an end
/// (where the slope's sign is not to be trusted).
fn off_the_ends(x: f64, (lo, hi): (f64, f64)) -> f64 {
    if x - lo < FOLD_PROBE {
        lo + FOLD_PROBE
    } else if hi - x < FOLD_PROBE {
        hi - FOLD_PROBE
    } else {
        x
    }
}

/// Where [`Seen::uphill`] ends.
enum Uphill {
    /// At a root of the slope: a local maximum of the score.
    Root(f64),
    /// At the end of the interval it rose to.
    End(f64),
    /// Nowhere within its reach.
    Lost,
}

/// The cosine and sine of half the angle of cosine `c` and sine `s`, up
/// to sign: `(1 + c, s)` and `(s, 1 − c)` both point along them, and the
/// longer one is well rounded.
fn half(c: f64, s: f64) -> [f64; 2] {
    let v = if c >= 0.0 { [1.0 + c, s] } else { [s, 1.0 - c] };
    let inv = 1.0 / (v[0] * v[0] + v[1] * v[1]).sqrt();
    [v[0] * inv, v[1] * inv]
}

impl RotFamily {
    /// [`Self::project`] on the two-angle family `two`: the best of a walk
    /// along the trace score, refined; or, with a hint, the local optimum
    /// tracked from it.
    pub(super) fn project_two_angle(
        &self,
        two: &TwoAngle,
        target: &Rotation3<f64>,
        hint: Option<&[f64]>,
    ) -> Option<(Params, Rotation3<f64>)> {
        let intervals: &Intervals = &two.intervals;
        let seen = Seen::new(two, target);
        let score = |phi: f64| seen.score(phi);
        let full = intervals.len() == 1 && intervals[0].1 - intervals[0].0 >= TAU - FULL_TURN_SLACK;
        if let Some(&h) = hint.and_then(|h| h.first()) {
            // Warm start: track the local optimum from the previous
            // parameter (continuous, no jump to another local
            // optimum), within the interval that holds it.
            if let Some(&(lo, hi)) = intervals
                .iter()
                .find(|(lo, hi)| *lo - HINT_SLACK <= h && h <= *hi + HINT_SLACK)
            {
                if let Some(h) = seen.inside(h, (lo, hi)) {
                    let interval = (lo, hi);
                    let (lo, hi) = if full {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (lo, hi)
                    };
                    // The tracked optimum: the slope's root uphill, or the
                    // interval's end it rises to.
                    let tracked =
                        match seen.uphill(h, (TRACK_FIRST, WARM_START_HALF_WIDTH), (lo, hi)) {
                            Uphill::Root(x) => Some(seen.finish(x)),
                            Uphill::End(x) => seen.inside(x, interval),
                            Uphill::Lost => None,
                        };
                    let phi = match tracked {
                        Some(x) => x,
                        None => seen.polish(refine_max_in(
                            &score,
                            (h, WARM_START_HALF_WIDTH),
                            lo,
                            hi,
                            PROJECTION_GOLDEN,
                        )),
                    };
                    return self
                        .two_angle_at(phi)
                        .map(|r| (Params::from_iter([phi]), r));
                }
            }
        }
        let mut found: Option<(f64, f64)> = None;
        // The nearest by sin(θ/2), which still tells rotations 1e-9 rad
        // from the target apart, where the trace has rounded to 3.
        let mut consider = |phi: f64| {
            if let Some(e) = seen.residual(phi).map(|e| e.norm()) {
                if found.is_none_or(|(_, b)| e < b) {
                    found = Some((phi, e));
                }
            }
        };
        let walked: ArrayVec<_, { super::INTERVALS }> =
            intervals.iter().map(|&iv| (iv, seen.peaks(iv))).collect();
        // A peak whose cos(θ/2) plus half the widest chord (twice what
        // the Lipschitz bound allows: a chord is shorter than its arc)
        // stays below the best sample's cannot hold the nearest rotation:
        // it is not refined.
        let cos_half = |score: f64| (0.25 * (score + 1.0)).max(0.0).sqrt();
        let best_seen = walked
            .iter()
            .flat_map(|(_, (peaks, _))| peaks.iter().map(|c| c.score))
            .fold(f64::NEG_INFINITY, f64::max);
        for (interval, (peaks, widest)) in walked {
            if !full {
                // At a fold the score falls like √(end − φ): a refinement
                // that stops an ulp inside loses 1e-7 of it.
                consider(interval.0);
                consider(interval.1);
            }
            let worth = |c: &BestSample| cos_half(c.score) + 0.5 * widest >= cos_half(best_seen);
            for c in peaks.iter().filter(|c| worth(c)) {
                let (lo, hi) = if full {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    interval
                };
                // Where the slope does not cross toward the neighbour (a
                // fold's square-root edge, where it is infinite), golden
                // section and Newton steps do the work.
                let fold = !full && (c.x - c.step <= interval.0 || c.x + c.step >= interval.1);
                let golden = if fold {
                    PROJECTION_GOLDEN
                } else {
                    PROJECTION_GOLDEN_SMOOTH
                };
                let first = c.step / (TRACK_GROWTH * TRACK_GROWTH);
                let refined = || seen.polish(refine_max_in(&score, (c.x, c.step), lo, hi, golden));
                let mut phi = match seen.uphill(c.x, (first, c.step), (lo, hi)) {
                    Uphill::Root(x) => seen.finish(x),
                    // Rising to the interval's end (a fold): the end, or
                    // a higher maximum between the probes before it.
                    Uphill::End(x) => {
                        if let Some(end) = seen.inside(x, interval) {
                            consider(end);
                        }
                        refined()
                    }
                    Uphill::Lost => refined(),
                };
                if full {
                    // Refined across the turn's seam: back into its range.
                    phi = interval.0 + (phi - interval.0).rem_euclid(TAU);
                }
                consider(phi);
            }
        }
        let (phi, _) = found?;
        self.two_angle_at(phi)
            .map(|r| (Params::from_iter([phi]), r))
    }
}

/// Keeps `c` among the best `peaks` by score: in a free place, or instead
/// of the worst when it is better (a non-finite score is never kept).
fn keep_peak(peaks: &mut ArrayVec<BestSample, PROJECTION_CANDIDATES>, c: BestSample) {
    if !c.score.is_finite() {
        return;
    }
    if peaks.is_full() {
        let (k, worst) = peaks
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.score.total_cmp(&b.1.score))
            .map(|(k, w)| (k, w.score))
            .unwrap_or((0, f64::INFINITY));
        if c.score > worst {
            peaks[k] = c;
        }
    } else {
        peaks.push(c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fundamental::{Rotational, Sources, Tagged};
    use crate::geometry::{angle_between, Dir};
    use crate::rotation::{synthesize_into, Candidates, SynthBuffers};
    use nalgebra::Unit;
    use rand::{Rng, SeedableRng};
    use std::sync::Arc;

    type Rng8 = rand_chacha::ChaCha8Rng;

    fn unit(g: &mut Rng8) -> Dir {
        Unit::new_normalize(Vector3::new(
            g.gen_range(-1.0..1.0),
            g.gen_range(-1.0..1.0),
            g.gen_range(-1.0..1.0),
        ))
    }

    fn rotation(g: &mut Rng8) -> Rotation3<f64> {
        Rotation3::new(unit(g).into_inner() * g.gen_range(0.0..3.1))
    }

    /// The two-angle families through rotation `x` of two angle
    /// constraints; `near` tilts the second's vectors to within that
    /// angle of the first's (ψ then turns fast with φ where the second's
    /// turn coefficients nearly vanish).
    fn families(g: &mut Rng8, x: &Rotation3<f64>, near: Option<f64>) -> Vec<Arc<TwoAngle>> {
        let (u1, v1) = (unit(g), unit(g));
        let (u2, v2) = match near {
            None => (unit(g), unit(g)),
            Some(w) => {
                let tilt = |d: &Dir, g: &mut Rng8| {
                    Unit::new_normalize(d.into_inner() + unit(g).into_inner() * w)
                };
                (tilt(&u1, g), tilt(&v1, g))
            }
        };
        let angle = |u: &Dir, v: &Dir| angle_between(&(x * u.into_inner()), v);
        let tag = |c| Tagged {
            c,
            src: Sources::one(0),
        };
        let cs = [
            tag(Rotational::new(u1, v1, angle(&u1, &v1))),
            tag(Rotational::new(u2, v2, angle(&u2, &v2))),
        ];
        let mut out = Candidates::new();
        let _ = synthesize_into(&cs, &mut out, &mut SynthBuffers::default());
        out.iter()
            .filter_map(|c| match &c.family {
                RotFamily::TwoAngle(t) => Some(t.clone()),
                _ => None,
            })
            .collect()
    }

    /// Runs `check` on the families of `n` random cases (a third of them
    /// near-degenerate, 1e-3), with a random target each: `(case, family,
    /// as a RotFamily, target)`.
    fn each_family(
        seed: u64,
        n: usize,
        mut check: impl FnMut(usize, &TwoAngle, &RotFamily, &Rotation3<f64>),
    ) {
        let mut g = Rng8::seed_from_u64(seed);
        for case in 0..n {
            let x = rotation(&mut g);
            let near = (case % 3 == 0).then_some(1e-3);
            for two in families(&mut g, &x, near) {
                let fam = RotFamily::TwoAngle(two.clone());
                let target = rotation(&mut g);
                check(case, &two, &fam, &target);
            }
        }
    }

    fn chord(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
        (a.matrix() - b.matrix()).norm() / std::f64::consts::SQRT_2
    }

    #[test]
    fn the_quaternion_view_agrees_with_the_rotation_matrices() {
        let mut checked = 0;
        each_family(3, 300, |_, two, fam, target| {
            let seen = Seen::new(two, target);
            for i in 0..200 {
                let phi = -3.1 + 0.031 * i as f64;
                let (s, r) = (seen.sample(phi), fam.instance(&[phi]));
                assert_eq!(s.psi_cs.is_some(), r.is_some(), "φ {phi}");
                let Some(r) = r else { continue };
                let trace = (r.inverse() * target).matrix().trace();
                assert!((s.score - trace).abs() < 1e-12, "{} {trace}", s.score);
                let half = (r.inverse() * target).angle() / 2.0;
                let e = seen.residual(phi).unwrap().norm();
                assert!((e - half.sin()).abs() < 1e-12, "{e} {half}");
                for dphi in [1e-9, 1e-5, 0.01, 0.3] {
                    let (t, rt) = (seen.sample(phi + dphi), fam.instance(&[phi + dphi]));
                    let Some(rt) = rt else { continue };
                    let (got, want) = (seen.gap2(&s, &t).sqrt(), chord(&r, &rt));
                    assert!(
                        (got - want).abs() < 1e-11 + 1e-9 * want,
                        "gap {got} against {want} at δφ {dphi}"
                    );
                    checked += 1;
                }
            }
        });
        assert!(checked > 100_000, "{checked}");
    }

    /// A warm start near the nearest rotation's parameter tracks back to
    /// it: from a parameter 1e-4 or 1e-2 rad off (inside its interval),
    /// the projection is as near as the cold one.
    #[test]
    fn a_warm_start_tracks_back_to_the_nearest_rotation() {
        let mut checked = 0;
        each_family(11, 300, |case, _, fam, target| {
            let Some((p, r)) = fam.project(target, None) else {
                return;
            };
            let score = |r: &Rotation3<f64>| (r.inverse() * target).matrix().trace();
            for d in [1e-4, -1e-4, 1e-2, -1e-2] {
                let h = p[0] + d;
                if fam.instance(&[h]).is_none() {
                    continue;
                }
                let (_, r2) = fam.project(target, Some(&[h])).expect("a warm start");
                assert!(
                    score(&r2) >= score(&r) - 1e-7,
                    "case {case}: from {h} (the nearest at {}) {} < {}",
                    p[0],
                    score(&r2),
                    score(&r)
                );
                checked += 1;
            }
        });
        assert!(checked > 1500, "{checked}");
    }

    /// The walk's steps, halved, doubled and turned by, keep their
    /// cosines and sines to about an ulp a step.
    #[test]
    fn a_walk_turns_by_its_steps_exactly() {
        let coarse = Step::new(TAU / PROJECTION_SAMPLES as f64);
        let mut step = coarse;
        let (mut phi, mut cs) = (-3.0f64, [(-3.0f64).cos(), (-3.0f64).sin()]);
        for i in 0..3000 {
            step = match i % 7 {
                0 | 3 if step.h > 1e-7 => step.halved(),
                5 if step.h < coarse.h => step.doubled(),
                _ => step,
            };
            let (s, c) = step.h.sin_cos();
            assert!((step.cs[0] - c).abs() < 1e-15 && (step.cs[1] - s).abs() < 1e-15);
            cs = step.turn(cs);
            phi += step.h;
            let e = (cs[0] - phi.cos()).hypot(cs[1] - phi.sin());
            // About an ulp a step, as φ itself rounds.
            assert!(
                e < 1e-15 + 4e-16 * i as f64,
                "{e} after {i} steps at φ {phi}"
            );
        }
        assert!(phi > -2.9, "{phi}");
    }

    /// The slope the refinement climbs is an eighth of the trace score's
    /// derivative, differenced here from the rotation matrices (five-point
    /// differences at two steps, compared where they agree: away from
    /// folds and fast turns, where a difference can follow).
    #[test]
    fn the_slope_is_the_derivative_of_the_trace_score() {
        let mut checked = 0;
        each_family(5, 200, |_, two, fam, target| {
            let seen = Seen::new(two, target);
            let trace = |phi: f64| {
                fam.instance(&[phi])
                    .map(|r| (r.inverse() * target).matrix().trace())
            };
            let diff = |phi: f64, h: f64| {
                let [tp, tm, tpp, tmm] = [h, -h, 2.0 * h, -2.0 * h].map(|e| trace(phi + e));
                Some((8.0 * (tp? - tm?) - (tpp? - tmm?)) / (12.0 * h) / 8.0)
            };
            for i in 0..200 {
                let phi = -3.1 + 0.031 * i as f64;
                let got = seen.slope(phi);
                let (Some(coarse), Some(want)) = (diff(phi, 2e-3), diff(phi, 1e-3)) else {
                    continue;
                };
                assert!(got.is_finite(), "slope {got} at φ {phi}");
                if (coarse - want).abs() > 1e-9 + 1e-7 * want.abs() {
                    continue;
                }
                assert!(
                    (got - want).abs() < 1e-8 + 1e-6 * want.abs(),
                    "slope {got} against {want} at φ {phi}"
                );
                checked += 1;
            }
        });
        assert!(checked > 20_000, "{checked}");
    }

    /// The best trace score of a sweep of `n` samples over each interval,
    /// and where.
    fn swept(fam: &RotFamily, two: &TwoAngle, target: &Rotation3<f64>, n: usize) -> (f64, f64) {
        let mut best = (f64::NEG_INFINITY, f64::NAN);
        for &(lo, hi) in &two.intervals {
            for i in 0..=n {
                let phi = (lo + (hi - lo) * i as f64 / n as f64).min(hi);
                if let Some(r) = fam.instance(&[phi]) {
                    let t = (r.inverse() * target).matrix().trace();
                    if t > best.0 {
                        best = (t, phi);
                    }
                }
            }
        }
        best
    }

    /// [`RotFamily::surely_farther`] never says so of a rotation within
    /// the tolerance of one of the family (its promise), and says so of
    /// most rotations a tenth of a radian off one (what `dedupe` uses it
    /// for): two-angle, axis and cone families.
    #[test]
    fn a_rotation_surely_farther_is_beyond_the_tolerance_from_the_family() {
        let tol = 1e-6;
        let mut g = Rng8::seed_from_u64(41);
        let (mut asked, mut told) = (0usize, 0usize);
        for case in 0..300 {
            let x = rotation(&mut g);
            let mut fams: Vec<(RotFamily, Rotation3<f64>)> = Vec::new();
            for two in families(&mut g, &x, (case % 3 == 0).then_some(1e-3)) {
                for &(lo, hi) in two.intervals.iter() {
                    let fam = RotFamily::TwoAngle(two.clone());
                    let phi = g.gen_range(lo..=hi);
                    if let Some(on) = fam.instance(&[phi]) {
                        fams.push((fam, on));
                    }
                }
            }
            let axis = RotFamily::Axis {
                r0: rotation(&mut g),
                axis: unit(&mut g),
            };
            let cone = RotFamily::Cone {
                u: unit(&mut g),
                v: unit(&mut g),
                ralpha: rotation(&mut g),
            };
            let (th, ps) = (g.gen_range(-3.0..3.0), g.gen_range(-3.0..3.0));
            fams.push((axis.clone(), axis.instance(&[th]).unwrap()));
            fams.push((cone.clone(), cone.instance(&[th, ps]).unwrap()));
            for (fam, on) in &fams {
                let near = Rotation3::new(unit(&mut g).into_inner() * 0.9 * tol) * on;
                assert!(!fam.surely_farther(&near, tol), "case {case}: {fam:?}");
                let far = Rotation3::new(unit(&mut g).into_inner() * 0.1) * on;
                asked += 1;
                told += usize::from(fam.surely_farther(&far, tol));
            }
        }
        assert!(10 * told >= 9 * asked, "told {told} of {asked}");
    }

    #[test]
    fn the_projection_is_the_nearest_rotation_of_the_family() {
        let mut g = Rng8::seed_from_u64(7);
        let (mut far, mut on) = (0, 0);
        for case in 0..600 {
            let x = rotation(&mut g);
            let near = match case % 4 {
                0 => Some(1e-2),
                1 => Some(1e-4),
                _ => None,
            };
            for two in families(&mut g, &x, near) {
                let fam = RotFamily::TwoAngle(two.clone());
                // X on its own family (its side of the sibling test), and
                // a target anywhere.
                if two.sibling_side(&x) <= 1e-12 {
                    on += 1;
                    let (_, r) = fam.project(&x, None).expect("X on the family");
                    let miss = chord(&r, &x);
                    assert!(
                        miss < 1e-9,
                        "case {case} {near:?}: {miss} {}",
                        fam.describe()
                    );
                }
                let target = rotation(&mut g);
                let Some((p, r)) = fam.project(&target, None) else {
                    panic!("case {case} {near:?}: no projection on {}", fam.describe());
                };
                let got = (r.inverse() * target).matrix().trace();
                let (best, at) = swept(&fam, &two, &target, 20_000);
                // At a fold (an interval's end) the rotation moves like
                // √(end − φ): one ulp of φ there moves it by 1e-8.
                assert!(
                    got >= best - 1e-7,
                    "case {case} {near:?}: score {got} at {p:?} < {best} at {at} on {}",
                    fam.describe()
                );
                let again = fam.instance(&p).unwrap();
                assert!(chord(&again, &r) < 1e-12);
                far += 1;
            }
        }
        assert!(far > 1000 && on > 500, "{far} {on}");
    }
}
