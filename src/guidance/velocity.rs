//! The master's velocity from its samples (master base frame): over the
//! time between samples, zero at the first one and after a gap, the last
//! one again for a repeated sample.

use nalgebra::Isometry3;

use super::{since, Since, Twist};

/// The master's last sample and its velocity.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct MasterVelocity {
    last: Option<(Isometry3<f64>, f64)>,
    velocity: Twist,
}

impl MasterVelocity {
    /// The velocity now.
    pub(super) fn velocity(&self) -> Twist {
        self.velocity
    }

    /// The master at `x` at sample time `time`: when it is a new sample
    /// after an earlier one, the displacement since that one (translation,
    /// rotation vector), and the velocity over the interval (zero after a
    /// gap); `None` for the first sample and a repeated one.
    pub(super) fn sample(&mut self, x: &Isometry3<f64>, time: f64) -> Option<Twist> {
        match self.last.map(|(last, t0)| (last, since(t0, time))) {
            Some((_, Since::Same)) => None,
            Some((last, after)) => {
                let d = Twist {
                    linear: x.translation.vector - last.translation.vector,
                    angular: (x.rotation * last.rotation.inverse()).scaled_axis(),
                };
                self.velocity = match after {
                    Since::Interval(h) => Twist {
                        linear: d.linear / h,
                        angular: d.angular / h,
                    },
                    _ => Twist::default(),
                };
                self.last = Some((*x, time));
                Some(d)
            }
            None => {
                self.velocity = Twist::default();
                self.last = Some((*x, time));
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn velocity_over_the_sample_interval_zero_after_a_gap() {
        let at = |x: f64| Isometry3::new(Vector3::new(x, 0.0, 0.0), Vector3::z() * x);
        let mut m = MasterVelocity::default();
        assert!(m.sample(&at(0.0), 1.0).is_none(), "the first sample");
        assert_eq!(m.velocity().linear, Vector3::zeros());
        let d = m.sample(&at(0.002), 1.002).unwrap();
        assert!((d.linear.x - 0.002).abs() < 1e-15);
        assert!((m.velocity().linear.x - 1.0).abs() < 1e-9);
        assert!((m.velocity().angular.z - 1.0).abs() < 1e-9);
        assert!(m.sample(&at(0.5), 1.002).is_none(), "a repeated sample");
        assert!((m.velocity().linear.x - 1.0).abs() < 1e-9, "kept");
        assert!(m.sample(&at(0.004), 2.0).is_some());
        assert_eq!(m.velocity().linear, Vector3::zeros(), "after a gap");
    }
}
