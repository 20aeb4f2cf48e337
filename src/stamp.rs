//! Time stamps as ROS carries them (seconds and nanoseconds since the
//! epoch, `builtin_interfaces/Time`), and the arithmetic the guidance loop
//! does on them, apart from any wire type.

/// A time stamp: `sec` seconds and `nanosec` nanoseconds (< 10⁹) since the
/// epoch; zero means "none" (a source that stamps nothing).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stamp {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Stamp {
    /// The stamp `ns` nanoseconds after the epoch.
    ///
    /// ```
    /// use pmf::stamp::Stamp;
    /// assert_eq!(Stamp::from_nanos(1_000_500_000_000), Stamp { sec: 1000, nanosec: 500_000_000 });
    /// ```
    pub fn from_nanos(ns: u64) -> Stamp {
        Stamp {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since the epoch (a negative stamp counts as 0).
    pub fn nanos(&self) -> u64 {
        u64::try_from(self.sec).map_or(0, |s| s * 1_000_000_000 + u64::from(self.nanosec))
    }

    /// The wall clock now.
    pub fn wall_now() -> Stamp {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Stamp {
            sec: d.as_secs() as i32,
            nanosec: d.subsec_nanos(),
        }
    }

    /// No stamp (all zero).
    pub fn is_zero(&self) -> bool {
        self.sec == 0 && self.nanosec == 0
    }

    /// This stamp plus `delay` seconds, to the nanosecond; a zero stamp
    /// stays zero (the source sends none), and a zero or non-finite delay
    /// changes nothing.
    ///
    /// ```
    /// use pmf::stamp::Stamp;
    /// let s = Stamp { sec: 10, nanosec: 999_000_000 };
    /// assert_eq!(s.delayed(0.002), Stamp { sec: 11, nanosec: 1_000_000 });
    /// assert_eq!(s.delayed(-0.999), Stamp { sec: 10, nanosec: 0 });
    /// assert_eq!(Stamp::default().delayed(1.0), Stamp::default());
    /// ```
    pub fn delayed(&self, delay: f64) -> Stamp {
        if self.is_zero() || delay == 0.0 || !delay.is_finite() {
            return *self;
        }
        let ns = i64::from(self.sec) * 1_000_000_000
            + i64::from(self.nanosec)
            + (delay * 1e9).round() as i64;
        Stamp {
            sec: ns.div_euclid(1_000_000_000) as i32,
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }
}

/// Sample times (s) from stamps, counted from the first stamp's second:
/// the guidance differences them, and seconds since 1970 as `f64` would
/// keep only 0.2 µs.
#[derive(Debug, Clone, Copy, Default)]
pub struct SampleClock {
    base: Option<i32>,
}

impl SampleClock {
    /// The time of `stamp` (s from the first stamp's second); `None` for a
    /// zero stamp.
    ///
    /// ```
    /// use pmf::stamp::{SampleClock, Stamp};
    /// let mut c = SampleClock::default();
    /// assert_eq!(c.time(&Stamp { sec: 1_700_000_000, nanosec: 500_000_000 }), Some(0.5));
    /// assert_eq!(c.time(&Stamp { sec: 1_700_000_002, nanosec: 0 }), Some(2.0));
    /// assert_eq!(c.time(&Stamp::default()), None);
    /// ```
    pub fn time(&mut self, stamp: &Stamp) -> Option<f64> {
        if stamp.is_zero() {
            return None;
        }
        let b = *self.base.get_or_insert(stamp.sec);
        Some((i64::from(stamp.sec) - i64::from(b)) as f64 + 1e-9 * stamp.nanosec as f64)
    }
}
