//! The pose error's rate, for the damping: differenced between master
//! samples (not ticks, so irregular arrival does not spike it) and
//! low-passed.

use nalgebra::Vector3;

use super::{since, Since, Twist};

/// The pose error at one master sample (task frame).
#[derive(Debug, Clone, Copy)]
pub(super) struct ErrorSample {
    /// Translational error (m).
    pub(super) linear: Vector3<f64>,
    /// Rotational error, a rotation vector (rad).
    pub(super) angular: Vector3<f64>,
    /// Sample time (s).
    pub(super) time: f64,
}

/// The last error sample and the filtered rate.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ErrorFilter {
    last: Option<ErrorSample>,
    rate: Twist,
}

impl ErrorFilter {
    /// No history and no rate.
    pub(super) fn reset(&mut self) {
        self.last = None;
        self.rate = Twist::default();
    }

    /// No history: the next sample's rate starts from zero.
    pub(super) fn restart(&mut self) {
        self.last = None;
    }

    /// The error rate, low-passed at `cutoff` Hz: taken over the time
    /// between master samples, the last rate again for a repeated (or too
    /// close) sample, and zero at the first sample or after a gap longer
    /// than [`super::MAX_SAMPLE_INTERVAL`]. Remembers `e` when it is a new
    /// sample.
    pub(super) fn rate(&mut self, e: &ErrorSample, cutoff: f64) -> Twist {
        let after = self.last.map(|last| (last, since(last.time, e.time)));
        let rate = match after {
            Some((last, Since::Interval(h))) => {
                // First-order low-pass: a = h / (τ + h), τ = 1 / (2π f_c).
                let a = if cutoff > 0.0 {
                    h / (1.0 / (std::f64::consts::TAU * cutoff) + h)
                } else {
                    1.0
                };
                let raw_linear = (e.linear - last.linear) / h;
                let raw_angular = (e.angular - last.angular) / h;
                Twist {
                    linear: self.rate.linear + (raw_linear - self.rate.linear) * a,
                    angular: self.rate.angular + (raw_angular - self.rate.angular) * a,
                }
            }
            Some((_, Since::Same)) => self.rate,
            // The first sample, or one after a gap.
            _ => Twist::default(),
        };
        if !matches!(after, Some((_, Since::Same))) {
            self.last = Some(*e);
        }
        self.rate = rate;
        rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(x: f64, time: f64) -> ErrorSample {
        ErrorSample {
            linear: Vector3::new(x, 0.0, 0.0),
            angular: Vector3::zeros(),
            time,
        }
    }

    #[test]
    fn the_rate_is_differenced_between_samples_and_low_passed() {
        let mut f = ErrorFilter::default();
        assert_eq!(f.rate(&e(0.0, 0.0), 0.0).linear.x, 0.0, "first sample");
        // No filter: the raw rate, 1 m/s.
        assert!((f.rate(&e(0.001, 0.001), 0.0).linear.x - 1.0).abs() < 1e-9);
        // The same sample again: the same rate.
        assert!((f.rate(&e(0.5, 0.001), 0.0).linear.x - 1.0).abs() < 1e-9);
        // Filtered at 10 Hz over 1 ms: a = h / (τ + h) of the way there.
        let a = 1e-3 / (1.0 / (std::f64::consts::TAU * 10.0) + 1e-3);
        let r = f.rate(&e(0.001, 0.002), 10.0).linear.x;
        assert!((r - (1.0 - a)).abs() < 1e-9, "{r}");
        // After a gap: zero again.
        assert_eq!(f.rate(&e(0.2, 1.0), 10.0).linear.x, 0.0);
        f.restart();
        assert_eq!(f.rate(&e(0.3, 1.001), 10.0).linear.x, 0.0);
    }
}
