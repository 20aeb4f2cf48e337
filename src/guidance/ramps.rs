//! The two ramps of the wrench: in, over `engage_ramp` when guidance
//! (re-)engages (from the wrench output last, so the pull never kicks), and
//! out, over `watchdog_ramp` when the master goes stale or the target is
//! disconnected (to zero).

use super::{smoothstep, Twist};

/// The engage ramp: the wrench it starts from and the time guided since it
/// began (`None`: the next guiding tick engages).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct EngageRamp {
    from: Twist,
    engaged_for: Option<f64>,
}

impl EngageRamp {
    /// One guiding tick of `dt`: a ramp not yet begun begins from `last`
    /// (then true: a new engagement), a running one advances.
    pub(super) fn advance(&mut self, dt: f64, last: Twist) -> bool {
        match self.engaged_for {
            Some(t) => {
                self.engaged_for = Some(t + dt);
                false
            }
            None => {
                self.from = last;
                self.engaged_for = Some(0.0);
                true
            }
        }
    }

    /// `w` blended in from the ramp's start over `ramp` seconds (a
    /// smoothstep; at once when `ramp` is 0).
    pub(super) fn blend(&self, w: Twist, ramp: f64) -> Twist {
        let k = if ramp > 0.0 {
            smoothstep(self.engaged_for.unwrap_or(0.0) / ramp)
        } else {
            1.0
        };
        let from = self.from;
        Twist {
            linear: from.linear + (w.linear - from.linear) * k,
            angular: from.angular + (w.angular - from.angular) * k,
        }
    }

    /// The next guiding tick engages anew (from the wrench then).
    pub(super) fn restart(&mut self) {
        self.engaged_for = None;
    }

    /// The next engagement starts from `from`.
    pub(super) fn start_from(&mut self, from: Twist) {
        self.from = from;
        self.engaged_for = None;
    }
}

/// The stale ramp: how long it has run and the wrench it ramps out from.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct StaleRamp {
    stale_for: f64,
    from: Twist,
}

impl StaleRamp {
    /// One tick of `dt` of the ramp out over `ramp` seconds: the wrench,
    /// falling linearly from the one at its first tick (`last` then) to
    /// zero.
    pub(super) fn step(&mut self, dt: f64, ramp: f64, last: Twist) -> Twist {
        self.stale_for += dt;
        let k = if ramp > 0.0 {
            (1.0 - self.stale_for / ramp).clamp(0.0, 1.0)
        } else {
            0.0
        };
        if self.stale_for <= dt {
            self.from = last;
        }
        Twist {
            linear: self.from.linear * k,
            angular: self.from.angular * k,
        }
    }

    /// Guiding again: the next stale stretch starts afresh.
    pub(super) fn reset(&mut self) {
        self.stale_for = 0.0;
    }

    /// A ramp that resumes (its stretch not reset in between) continues
    /// from `from`: the wrench an engagement started from.
    pub(super) fn rebase(&mut self, from: Twist) {
        self.from = from;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn w(x: f64) -> Twist {
        Twist {
            linear: Vector3::new(x, 0.0, 0.0),
            angular: Vector3::new(0.0, 0.0, -x),
        }
    }

    #[test]
    fn the_engage_ramp_blends_from_the_last_wrench_without_a_step() {
        let mut r = EngageRamp::default();
        assert!(r.advance(0.01, w(2.0)), "the first tick begins the ramp");
        assert_eq!(r.blend(w(10.0), 0.3).linear.x, 2.0, "no kick at its start");
        let mut last = 2.0;
        for _ in 0..40 {
            assert!(!r.advance(0.01, w(0.0)));
            let x = r.blend(w(10.0), 0.3).linear.x;
            assert!(x >= last && x - last <= 8.0 * 1.5 * 0.01 / 0.3 + 1e-12);
            last = x;
        }
        assert_eq!(last, 10.0, "fully in after the ramp");
        assert_eq!(r.blend(w(10.0), 0.0).linear.x, 10.0, "no ramp: at once");
        r.restart();
        assert!(r.advance(0.01, w(4.0)));
        assert_eq!(r.blend(w(10.0), 0.3).linear.x, 4.0);
    }

    #[test]
    fn the_stale_ramp_falls_linearly_to_zero_from_its_first_tick() {
        let mut r = StaleRamp::default();
        let first = r.step(0.01, 0.1, w(5.0));
        assert!((first.linear.x - 4.5).abs() < 1e-12);
        // Later ticks ramp from the first one's wrench, whatever `last` is.
        let second = r.step(0.01, 0.1, w(100.0));
        assert!((second.linear.x - 4.0).abs() < 1e-12);
        for _ in 0..20 {
            r.step(0.01, 0.1, w(100.0));
        }
        assert_eq!(r.step(0.01, 0.1, w(100.0)).linear.x, 0.0);
        r.reset();
        assert!((r.step(0.01, 0.1, w(1.0)).linear.x - 0.9).abs() < 1e-12);
        assert_eq!(StaleRamp::default().step(0.01, 0.0, w(1.0)).linear.x, 0.0);
    }
}
