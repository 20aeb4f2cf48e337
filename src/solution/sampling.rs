//! Spread samples over a solution's subspace (Roberts' R_d sequence over
//! its parameters' valid ranges).

use nalgebra::Isometry3;

use super::{Params, Solution};

impl Solution {
    /// Up to `n` poses spread evenly over the subspace, for display or
    /// planning: the points of a low-discrepancy sequence (Roberts' R_d)
    /// mapped onto the parameters' valid ranges, those outside the valid
    /// region skipped (at most [`SAMPLE_TRIES`] · `n` points are tried). A
    /// translational parameter without bounds is spread within ±`span` (m)
    /// of the representative's. A single pose gives itself once.
    pub fn samples(&self, n: usize, span: f64) -> Vec<Isometry3<f64>> {
        let params = self.params();
        if params.is_empty() {
            return vec![self.representative; n.min(1)];
        }
        let windows: Vec<Vec<(f64, f64)>> = params
            .iter()
            .zip(&self.representative_params)
            .map(|(p, &rep)| {
                if p.ranges.iter().all(|r| r.0.is_finite() && r.1.is_finite()) {
                    p.ranges.clone()
                } else {
                    vec![(rep - span, rep + span)]
                }
            })
            .collect();
        let alpha = sequence_strides(windows.len());
        let mut out = Vec::with_capacity(n);
        let mut p = Params::new();
        for k in 1..=SAMPLE_TRIES * n {
            if out.len() == n {
                break;
            }
            p.clear();
            for (w, a) in windows.iter().zip(&alpha) {
                p.push(on_ranges(w, (0.5 + k as f64 * a).fract()));
            }
            out.extend(self.instance(&p));
        }
        out
    }
}

/// How many sequence points [`Solution::samples`] tries for each pose it
/// returns (the rest fall outside the valid region).
pub const SAMPLE_TRIES: usize = 4;

/// The strides of Roberts' R_d sequence in `d` dimensions: 1/φ_d, 1/φ_d², …
/// where φ_d is the positive root of x^(d+1) = x + 1 (the golden ratio for
/// d = 1). Unlike one stride per coordinate with integer ratios, no
/// coordinate is a multiple of another, so the points fill the box.
fn sequence_strides(d: usize) -> Params {
    let mut phi: f64 = 2.0;
    for _ in 0..64 {
        phi = (1.0 + phi).powf(1.0 / (d as f64 + 1.0));
    }
    (1..=d.min(6)).map(|j| phi.powi(-(j as i32))).collect()
}

/// The point at fraction `u` ∈ [0, 1) of the total length of `ranges`.
fn on_ranges(ranges: &[(f64, f64)], u: f64) -> f64 {
    let total: f64 = ranges.iter().map(|r| r.1 - r.0).sum();
    let mut left = u * total;
    for &(lo, hi) in ranges {
        if left <= hi - lo {
            return lo + left;
        }
        left -= hi - lo;
    }
    ranges.last().map_or(0.0, |r| r.1)
}
