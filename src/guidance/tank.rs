//! The energy tank (passivity): the work the wrench does on the master is
//! drawn from a tank of `tank_capacity` joules (negative work fills it, up
//! to the capacity), and a wrench that would inject more power than the
//! tank and `tank_power_limit` allow is scaled down. A capacity of 0 turns
//! it off.

use super::Twist;

/// Energy in the tank (J); `None`: full.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Tank {
    energy: Option<f64>,
}

impl Tank {
    /// The energy left, out of `capacity` (J).
    pub(super) fn energy(&self, capacity: f64) -> f64 {
        self.energy.unwrap_or(capacity)
    }

    /// The wrench did `work` (J) on the device: drawn from the tank
    /// (negative work fills it, up to `capacity`).
    pub(super) fn charge(&mut self, work: f64, capacity: f64) {
        let energy = self.energy.get_or_insert(capacity);
        *energy = (*energy - work).min(capacity);
    }

    /// The tank's limit on the wrench `w` at the master's velocity `v`: the
    /// power `w · v` it would inject is kept within `power_limit` and
    /// within what the tank holds over `dt` (none when it is empty); the
    /// wrench is scaled down to fit. Wrenches that take energy from the
    /// device pass, and every wrench passes without a tank (`capacity` 0).
    pub(super) fn limit(
        &self,
        w: Twist,
        v: &Twist,
        dt: f64,
        capacity: f64,
        power_limit: f64,
    ) -> Twist {
        if capacity <= 0.0 {
            return w;
        }
        let energy = self.energy(capacity).max(0.0);
        let power = w.linear.dot(&v.linear) + w.angular.dot(&v.angular);
        if power <= 0.0 {
            return w;
        }
        let by_energy = if dt > 0.0 { energy / dt } else { f64::INFINITY };
        let allowed = power_limit.max(0.0).min(by_energy);
        let scale = if energy <= 0.0 {
            0.0
        } else if power > allowed {
            allowed / power
        } else {
            1.0
        };
        Twist {
            linear: w.linear * scale,
            angular: w.angular * scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn along_x(f: f64) -> Twist {
        Twist {
            linear: Vector3::new(f, 0.0, 0.0),
            angular: Vector3::zeros(),
        }
    }

    #[test]
    fn work_drains_the_tank_and_negative_work_fills_it_to_capacity() {
        let mut t = Tank::default();
        assert_eq!(t.energy(2.0), 2.0);
        t.charge(0.5, 2.0);
        assert_eq!(t.energy(2.0), 1.5);
        t.charge(-10.0, 2.0);
        assert_eq!(t.energy(2.0), 2.0, "never above capacity");
    }

    #[test]
    fn injected_power_is_scaled_to_the_limits_and_cut_when_empty() {
        let mut t = Tank::default();
        let v = along_x(1.0);
        // 10 W wanted, 4 W allowed: scaled by 0.4.
        let w = t.limit(along_x(10.0), &v, 1e-3, 2.0, 4.0);
        assert!((w.linear.x - 4.0).abs() < 1e-12);
        // Taking energy passes whole.
        assert_eq!(t.limit(along_x(-10.0), &v, 1e-3, 2.0, 4.0).linear.x, -10.0);
        // Energy-bound: 1 mJ over 1 ms allows 1 W.
        t.charge(2.0 - 1e-3, 2.0);
        let w = t.limit(along_x(10.0), &v, 1e-3, 2.0, 100.0);
        assert!((w.linear.x - 1.0).abs() < 1e-9);
        t.charge(1.0, 2.0);
        assert_eq!(t.limit(along_x(10.0), &v, 1e-3, 2.0, 100.0).linear.x, 0.0);
        // No tank: no limit.
        assert_eq!(t.limit(along_x(10.0), &v, 1e-3, 0.0, 4.0).linear.x, 10.0);
    }
}
