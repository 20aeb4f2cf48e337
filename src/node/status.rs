//! What the guidance loop reports: loop period statistics (allocation
//! free) and the `GuidanceStatus` and `/diagnostics` messages of a tick,
//! built by pure functions.

use super::feed::LoopFeed;
use super::wire;
use pmf::guidance::{Output, State};

/// The node's time as a ROS stamp ([`LoopFeed::now`]: the wall clock, or
/// `/clock` with `use_sim_time`; zero while no `/clock` has arrived).
pub(super) fn now_stamp(feed: &LoopFeed) -> wire::Time {
    feed.now().map(|s| wire::Time::from(&s)).unwrap_or_default()
}

/// Said in the status while `use_sim_time` waits for its first `/clock`.
const NO_CLOCK: &str = "use_sim_time: no /clock received yet (stamps are zero)";

/// Loop period statistics: a fixed histogram (10 µs bins up to 50 ms), so
/// recording allocates nothing.
pub struct PeriodStats {
    bins: Box<[u32; PeriodStats::BINS]>,
    count: u64,
    window: Window,
}

/// Periods since the last window reset.
#[derive(Debug, Clone, Copy, Default)]
struct Window {
    sum: f64,
    max: f64,
    count: u64,
}

impl PeriodStats {
    const BINS: usize = 5000;
    const WIDTH: f64 = 10e-6;

    /// Empty.
    pub fn new() -> Self {
        PeriodStats {
            bins: Box::new([0; Self::BINS]),
            count: 0,
            window: Window::default(),
        }
    }

    /// Records one period (s).
    pub fn record(&mut self, dt: f64) {
        let i = ((dt / Self::WIDTH) as usize).min(Self::BINS - 1);
        self.bins[i] += 1;
        self.count += 1;
        self.window.sum += dt;
        self.window.max = self.window.max.max(dt);
        self.window.count += 1;
    }

    /// The q-quantile since start (s), to the bin width.
    pub fn quantile(&self, q: f64) -> f64 {
        let want = (q * self.count as f64).ceil() as u64;
        let mut acc = 0u64;
        for (i, &b) in self.bins.iter().enumerate() {
            acc += b as u64;
            if acc >= want.max(1) {
                return (i as f64 + 0.5) * Self::WIDTH;
            }
        }
        0.0
    }

    /// Mean and max of the window, then resets the window.
    pub fn take_window(&mut self) -> (f64, f64) {
        let w = std::mem::take(&mut self.window);
        let mean = if w.count > 0 {
            w.sum / w.count as f64
        } else {
            0.0
        };
        (mean, w.max)
    }
}

impl Default for PeriodStats {
    fn default() -> Self {
        Self::new()
    }
}

/// The loop period's statistics a status reports (s).
#[derive(Debug, Clone, Copy)]
struct Periods {
    mean: f64,
    max: f64,
    p50: f64,
    p99: f64,
}

/// What the status and diagnostics of a tick report.
pub(super) struct StatusView<'a> {
    pub(super) out: &'a Output,
    pub(super) task_name: &'a str,
    pub(super) solution: u32,
    pub(super) dof: u32,
    pub(super) reason: &'a str,
    pub(super) dropped: u64,
    pub(super) ticks: u64,
    pub(super) overruns: u64,
    pub(super) tf_problems: &'a [String],
    /// How many fixed objects are mapped to TF frames.
    pub(super) tf_mapped: usize,
    /// The active solution's parameter names and the projected target's
    /// values (empty when there is none).
    pub(super) parameter_names: &'a [String],
    pub(super) parameters: &'a [f64],
    /// The stamp of the messages (the node's clock).
    pub(super) stamp: wire::Time,
    /// `use_sim_time` is set and no `/clock` has arrived.
    pub(super) clock_missing: bool,
    /// The node's fully qualified name without its leading '/', the prefix
    /// of the diagnostics' names (as diagnostic_updater names them).
    pub(super) node: &'a str,
}

/// An input's or the loop's rate over a window, reported the way
/// diagnostic_updater's `FrequencyStatus` does.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frequency {
    /// What is counted (`loop`, `master_pose`).
    pub(super) what: &'static str,
    /// Events in the window.
    pub(super) window_events: u64,
    /// Events since start-up.
    pub(super) total_events: u64,
    /// The window (s).
    pub(super) window_s: f64,
    /// The rate expected (Hz), if there is one (the loop's).
    pub(super) expected_hz: Option<f64>,
    /// No event in the window is an error (the loop), or a warning (an
    /// input: no operator connected).
    pub(super) required: bool,
}

/// The relative tolerance on an expected rate (diagnostic_updater's
/// default).
const RATE_TOLERANCE: f64 = 0.1;

impl Frequency {
    /// The rate in Hz over the window.
    fn actual_hz(&self) -> f64 {
        if self.window_s > 0.0 {
            self.window_events as f64 / self.window_s
        } else {
            0.0
        }
    }

    /// Its diagnostic status, named `<node>: <what> rate`.
    fn status(&self, node: &str) -> wire::DiagnosticStatus {
        let hz = self.actual_hz();
        let (level, message) = match self.expected_hz {
            _ if self.window_events == 0 => {
                (if self.required { 2 } else { 1 }, "No events recorded.")
            }
            Some(e) if hz < e * (1.0 - RATE_TOLERANCE) => (1, "Frequency too low."),
            Some(e) if hz > e * (1.0 + RATE_TOLERANCE) => (1, "Frequency too high."),
            _ => (0, "Desired frequency met"),
        };
        let kv = |k: &str, v: String| wire::KeyValue {
            key: k.into(),
            value: v,
        };
        let mut values = vec![
            kv("Events in window", self.window_events.to_string()),
            kv("Events since startup", self.total_events.to_string()),
            kv("Duration of window (s)", format!("{:.6}", self.window_s)),
            kv("Actual frequency (Hz)", format!("{hz:.6}")),
        ];
        if let Some(e) = self.expected_hz {
            values.push(kv("Target frequency (Hz)", format!("{e:.6}")));
            values.push(kv(
                "Minimum acceptable frequency (Hz)",
                format!("{:.6}", e * (1.0 - RATE_TOLERANCE)),
            ));
            values.push(kv(
                "Maximum acceptable frequency (Hz)",
                format!("{:.6}", e * (1.0 + RATE_TOLERANCE)),
            ));
        }
        wire::DiagnosticStatus {
            level,
            name: format!("{node}: {} rate", self.what),
            message: message.into(),
            hardware_id: "pmf".into(),
            values,
        }
    }
}

impl StatusView<'_> {
    /// `GuidanceStatus` and, when `rates` are given (a diagnostics tick),
    /// its `/diagnostics` twin with those rates (takes the period window of
    /// `stats`).
    pub(super) fn messages(
        &self,
        stats: &mut PeriodStats,
        frame_id: &str,
        rates: Option<&[Frequency]>,
    ) -> (wire::GuidanceStatus, Option<wire::DiagnosticArray>) {
        let (mean, max) = stats.take_window();
        let (p50, p99) = (stats.quantile(0.5), stats.quantile(0.99));
        let periods = Periods {
            mean,
            max,
            p50,
            p99,
        };
        let mut text = self.state_text();
        if self.clock_missing {
            text = format!("{text}; {NO_CLOCK}");
        }
        let status = self.status(&text, &periods, frame_id);
        let diagnostics = rates.map(|r| self.diagnostics(text, &periods, r));
        (status, diagnostics)
    }

    /// The state as a sentence: why it is not guiding, how far a joining
    /// or disconnected target is.
    fn state_text(&self) -> String {
        let out = self.out;
        match out.state {
            State::Disconnected => format!(
                "{}: the new subspace is {:.1} mm and {:.2}° from the target, beyond join_distance_m / join_angle_rad: release and engage the clutch (or disable and enable guidance) to join it",
                out.state.text(),
                1e3 * out.lag_distance,
                out.lag_angle.to_degrees()
            ),
            State::Joining => format!(
                "{}: {:.1} mm and {:.2}° to the projected target",
                out.state.text(),
                1e3 * out.lag_distance,
                out.lag_angle.to_degrees()
            ),
            State::Guiding => out.state.text().to_string(),
            _ if self.reason.is_empty() => out.state.text().to_string(),
            _ => format!("{}: {}", out.state.text(), self.reason),
        }
    }

    /// The `GuidanceStatus` of this tick.
    fn status(&self, text: &str, periods: &Periods, frame_id: &str) -> wire::GuidanceStatus {
        let (out, dof) = (self.out, self.dof);
        let Periods {
            mean,
            max,
            p50,
            p99,
        } = *periods;
        wire::GuidanceStatus {
            header: wire::Header {
                stamp: self.stamp.clone(),
                frame_id: frame_id.to_string(),
            },
            state: out.state.code(),
            state_text: text.to_string(),
            task_name: self.task_name.to_string(),
            branch: self.solution,
            dof,
            distance: out.distance,
            angle: out.angle,
            lag_distance: out.lag_distance,
            lag_angle: out.lag_angle,
            period_mean: mean,
            period_max: max,
            period_p50: p50,
            period_p99: p99,
            overruns: self.overruns,
            ticks: self.ticks,
            dropped_inputs: self.dropped,
            tank_energy: out.tank_energy,
            stiffness_limit: out.stiffness_limit,
            tf_problems: self.tf_problems.to_vec(),
            parameter_names: self.parameter_names.to_vec(),
            parameters: self.parameters.to_vec(),
        }
    }

    /// The `/diagnostics` twin of the status: the guidance (OK, WARN when
    /// stale or disconnected, ERROR when incompatible) and TF placement.
    fn diagnostics(
        &self,
        text: String,
        periods: &Periods,
        rates: &[Frequency],
    ) -> wire::DiagnosticArray {
        let (out, dof) = (self.out, self.dof);
        let Periods { mean, max, p99, .. } = *periods;
        let level = match out.state {
            State::Guiding
            | State::Idle
            | State::Disabled
            | State::Clutched
            | State::Aligning
            | State::Joining => 0u8,
            State::StaleInput | State::Disconnected => 1,
            State::Incompatible => 2,
        }
        .max(u8::from(self.clock_missing));
        let kv = |k: &str, v: String| wire::KeyValue {
            key: k.into(),
            value: v,
        };
        wire::DiagnosticArray {
            header: wire::Header {
                stamp: self.stamp.clone(),
                frame_id: String::new(),
            },
            status: vec![
                wire::DiagnosticStatus {
                    level,
                    name: format!("{}: guidance", self.node),
                    message: text,
                    hardware_id: "pmf".into(),
                    values: vec![
                        kv("task", self.task_name.to_string()),
                        kv("dof", dof.to_string()),
                        kv("target_lag_m", format!("{:.6}", out.lag_distance)),
                        kv("target_lag_rad", format!("{:.6}", out.lag_angle)),
                        kv("period_mean_s", format!("{mean:.6}")),
                        kv("period_max_s", format!("{max:.6}")),
                        kv("period_p99_s", format!("{p99:.6}")),
                        kv("overruns", self.overruns.to_string()),
                        kv("ticks", self.ticks.to_string()),
                        kv("dropped_inputs", self.dropped.to_string()),
                    ],
                },
                self.tf_diagnostic(),
            ]
            .into_iter()
            .chain(rates.iter().map(|r| r.status(self.node)))
            .collect(),
        }
    }

    /// The TF placement of fixed objects: WARN while a mapped frame of the
    /// active task cannot be found.
    fn tf_diagnostic(&self) -> wire::DiagnosticStatus {
        let problems = self.tf_problems;
        wire::DiagnosticStatus {
            level: u8::from(!problems.is_empty()),
            name: format!("{}: tf", self.node),
            message: match (self.tf_mapped, problems.len()) {
                (0, _) => "no fixed object mapped to a TF frame".into(),
                (n, 0) => {
                    format!("{n} fixed object(s) mapped to TF frames; the active task's are placed")
                }
                _ => problems.join("; "),
            },
            hardware_id: "pmf".into(),
            values: problems
                .iter()
                .enumerate()
                .map(|(i, p)| wire::KeyValue {
                    key: format!("problem_{i}"),
                    value: p.clone(),
                })
                .collect(),
        }
    }
}
