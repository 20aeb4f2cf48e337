//! The fixed-period guidance loop (its own thread, SCHED_FIFO when granted):
//! each tick reads the loop's feed without a lock ([`super::feed`]), calls
//! [`pmf::guidance::step`] ([`LoopCore`]), and publishes the target pose,
//! the wrench, status, diagnostics, markers and the target as a TF frame;
//! its report goes out on a watch channel ([`super::NodeState::reports`]).

use nalgebra::Isometry3;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::feed::{ActiveCopy, Guided, LoopFeed};
use super::loop_out::{wrench_due, LoopPubs, Streams};
use super::status::{now_stamp, Frequency, PeriodStats, StatusView};
use super::{wire, LoopReport, NodeState};
use pmf::guidance::{step, Input, Memory, Output, Pacer, State};
use pmf::stamp::{SampleClock, Stamp};

/// Loop and status rates (Hz), and the diagnostics' period (s).
#[derive(Debug, Clone, Copy)]
pub(super) struct Rates {
    pub(super) loop_hz: f64,
    pub(super) status_hz: f64,
    pub(super) diagnostics_s: f64,
}

/// How often the loop reports to the sequence follower (Hz).
const REPORT_HZ: f64 = 100.0;

/// With `publish_on_input`, a guiding tick publishes only when no master
/// sample was answered for this long: the stream stays alive (≥ 200 Hz)
/// without doubling every sample at high loop rates.
const KEEP_ALIVE: Duration = Duration::from_millis(5);

/// One step of the loop, as [`LoopCore::step`] took it.
#[derive(Debug, Clone)]
pub(super) struct Tick {
    /// What the guidance step returned.
    pub(super) out: Output,
    /// The stamp of the master sample it answered (zero before any).
    pub(super) stamp: Stamp,
    /// The active task changed since the previous step.
    pub(super) changed: bool,
}

/// The loop's intake and guidance step, without publishing: reads the
/// newest snapshot and master sample (never waiting) and steps the
/// guidance memory.
pub(super) struct LoopCore<'a> {
    feed: &'a LoopFeed,
    mem: Memory,
    /// The snapshot the last step used.
    guided: Arc<Guided>,
    /// The session generation the memory is engaged on.
    generation: u64,
    /// Sample times of stamped samples.
    stamps: SampleClock,
    /// Sample times of unstamped samples count from here.
    epoch: Instant,
    last_step: Instant,
    last_stamp: Stamp,
}

impl<'a> LoopCore<'a> {
    /// A loop reading `feed`, engaged on nothing yet.
    pub(super) fn new(feed: &'a LoopFeed) -> Self {
        let now = Instant::now();
        LoopCore {
            feed,
            mem: Memory::default(),
            guided: feed.guided.load_full(),
            generation: u64::MAX,
            stamps: SampleClock::default(),
            epoch: now,
            last_step: now,
            last_stamp: Stamp::default(),
        }
    }

    /// The snapshot the last step used.
    pub(super) fn guided(&self) -> &Guided {
        &self.guided
    }

    /// The active task the last step guided on.
    pub(super) fn active(&self) -> &ActiveCopy {
        &self.guided.active
    }

    /// The guidance memory's projected parameters.
    pub(super) fn parameters(&self) -> &[f64] {
        self.mem.parameters()
    }

    /// Steps at `woke` on the newest snapshot and master sample, the
    /// target stream advancing by one period when `advance`. A new task
    /// engages the memory anew (the wrench blends from its last value).
    pub(super) fn step(&mut self, woke: Instant, advance: bool) -> Tick {
        let dt = woke.duration_since(self.last_step).as_secs_f64();
        self.last_step = woke;
        self.guided = self.feed.guided.load_full();
        let changed = self.guided.active.generation != self.generation;
        if changed {
            self.generation = self.guided.active.generation;
            if self.guided.joinable {
                self.mem.engage_joinable();
            } else {
                self.mem.engage();
            }
        }
        let sample = self.feed.master.load_full();
        let (master, age, sample_time) = match sample.as_deref() {
            Some(m) => {
                self.last_stamp = m.stamp;
                let age = woke.saturating_duration_since(m.arrived).as_secs_f64();
                (Some(m.pose), age, self.sample_time(m))
            }
            None => (None, f64::INFINITY, 0.0),
        };
        let g = &*self.guided;
        let input = Input {
            master: master.as_ref(),
            age,
            subspace: g.active.subspace.as_deref(),
            incompatible: g.active.incompatible,
            enabled: g.enabled,
            present: self.feed.present.load(Ordering::Relaxed),
            dt,
            sample_time,
            advance,
        };
        let out = step(&input, &g.gp, &mut self.mem);
        Tick {
            out,
            stamp: self.last_stamp,
            changed,
        }
    }

    /// A sample's time (s): its header stamp when set ([`SampleClock`]),
    /// else its arrival.
    fn sample_time(&mut self, m: &super::feed::MasterSample) -> f64 {
        self.stamps.time(&m.stamp).unwrap_or_else(|| {
            m.arrived
                .saturating_duration_since(self.epoch)
                .as_secs_f64()
        })
    }
}

/// Asks for real-time scheduling (SCHED_FIFO) for the calling thread, so
/// service work and client load do not starve the loop. Needs CAP_SYS_NICE
/// (root); otherwise the loop runs at normal priority.
fn realtime_priority() -> Result<(), String> {
    let param = libc::sched_param { sched_priority: 50 };
    // SAFETY: plain syscall on the current thread with a valid parameter.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "SCHED_FIFO not granted (error {rc}); the loop runs at normal priority"
        ))
    }
}

/// Fixed-period timing: sleeps to the next tick, counts ticks and overruns
/// (a tick later than one period re-bases the schedule).
pub(super) struct Ticker {
    period: Duration,
    next: Instant,
    last: Instant,
    ticks: u64,
    overruns: u64,
}

impl Ticker {
    pub(super) fn new(rate_hz: f64) -> Self {
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        let now = Instant::now();
        Ticker {
            period,
            next: now + period,
            last: now,
            ticks: 0,
            overruns: 0,
        }
    }

    /// Waits for the next tick, or for a wake-up on `input` before it:
    /// `None` then (no tick, the schedule unchanged); else the tick's time
    /// and the time since the previous tick (s).
    pub(super) fn wait(
        &mut self,
        input: Option<&std::sync::mpsc::Receiver<()>>,
    ) -> Option<(Instant, f64)> {
        let now = Instant::now();
        if let Some(rx) = input.filter(|_| self.next > now) {
            if rx.recv_timeout(self.next - now).is_ok() {
                return None;
            }
        }
        // Without input, or once it timed out or was disconnected (which
        // returns at once): sleep out the rest of the period.
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        }
        let woke = Instant::now();
        let dt = woke.duration_since(self.last).as_secs_f64();
        self.last = woke;
        if woke > self.next + self.period {
            self.overruns += 1;
            self.next = woke + self.period;
        } else {
            self.next += self.period;
        }
        self.ticks += 1;
        Some((woke, dt))
    }
}

/// Logs the target stream's transitions (joining a new subspace, waiting
/// for the operator, joined).
fn log_transition(from: State, out: &Output) {
    let (mm, deg) = (1e3 * out.lag_distance, out.lag_angle.to_degrees());
    match out.state {
        State::Joining => log::info!(
            "target joining the new subspace: {mm:.1} mm and {deg:.2}° away, within the motion limits"
        ),
        State::Disconnected => log::warn!(
            "target held: the new subspace is {mm:.1} mm and {deg:.2}° away (beyond join_distance_m / join_angle_rad); release and engage the clutch, or disable and enable guidance, to join it"
        ),
        State::Guiding if from == State::Joining => log::info!("target joined the new subspace"),
        _ => {}
    }
}

/// Every how many ticks the loop publishes status, markers and its report.
#[derive(Debug, Clone, Copy)]
struct Every {
    status: u64,
    marker: u64,
    report: u64,
}

impl Every {
    fn of(rates: Rates) -> Self {
        Every {
            status: ((rates.loop_hz / rates.status_hz).round() as u64).max(1),
            marker: (rates.loop_hz.round() as u64).max(1),
            report: ((rates.loop_hz / REPORT_HZ).round() as u64).max(1),
        }
    }
}

/// The loop's bookkeeping between ticks: period statistics of the current
/// guiding stretch, the last state (for transition logs), the last
/// answered master sample.
struct Books {
    stats: PeriodStats,
    was_guiding: bool,
    last_state: State,
    answered: Option<Instant>,
    /// Where the diagnostics' rate window began: the time, the ticks and
    /// the master samples then.
    rates_since: (Instant, u64, u64),
}

impl Books {
    /// The loop's and the master input's rates since the last diagnostics,
    /// when the diagnostics are due (`rates.diagnostics_s` after them).
    fn rates_due(
        &mut self,
        ticker: &Ticker,
        feed: &LoopFeed,
        rates: Rates,
    ) -> Option<[Frequency; 2]> {
        let now = Instant::now();
        let (since, ticks, samples) = self.rates_since;
        let window_s = now.duration_since(since).as_secs_f64();
        if window_s < rates.diagnostics_s {
            return None;
        }
        let received = feed.received();
        self.rates_since = (now, ticker.ticks, received);
        Some([
            Frequency {
                what: "loop",
                window_events: ticker.ticks - ticks,
                total_events: ticker.ticks,
                window_s,
                expected_hz: Some(rates.loop_hz),
                required: true,
            },
            Frequency {
                what: "master_pose",
                window_events: received - samples,
                total_events: received,
                window_s,
                expected_hz: None,
                required: false,
            },
        ])
    }

    /// Logs a transition; period statistics restart with each guiding
    /// stretch.
    fn note(&mut self, out: &Output, ticker: &mut Ticker) {
        if out.state != self.last_state {
            log_transition(self.last_state, out);
            self.last_state = out.state;
        }
        if out.state == State::Guiding && !self.was_guiding {
            self.stats = PeriodStats::new();
            ticker.overruns = 0;
        }
        self.was_guiding = out.state == State::Guiding;
    }
}

/// The loop thread's body, until `stop` is set.
pub(super) fn guidance_loop(
    state: &NodeState,
    pubs: &LoopPubs,
    rates: Rates,
    (frame_id, node): (&str, &str),
    input: Option<&std::sync::mpsc::Receiver<()>>,
    stop: &AtomicBool,
) {
    match realtime_priority() {
        Ok(()) => log::info!(
            "guidance loop at {} Hz with SCHED_FIFO priority 50",
            rates.loop_hz
        ),
        Err(e) => log::warn!("guidance loop at {} Hz: {e}", rates.loop_hz),
    }
    let every = Every::of(rates);
    let mut core = LoopCore::new(&state.feed);
    let mut books = Books {
        stats: PeriodStats::new(),
        was_guiding: false,
        last_state: State::Idle,
        answered: None,
        rates_since: (Instant::now(), 0, state.feed.received()),
    };
    let mut ticker = Ticker::new(rates.loop_hz);
    let mut pacer = Pacer::default();
    let mut streams = Streams::new(rates.loop_hz);
    while !stop.load(Ordering::Relaxed) {
        let (woke, ticked) = match ticker.wait(input) {
            Some((woke, tick_dt)) => {
                books.stats.record(tick_dt);
                (woke, true)
            }
            None => (Instant::now(), false),
        };
        // One target per period: at the first sample's wake-up in it, or
        // at the tick that ends it. Without motion limits the target is
        // the projection of each sample, published as it comes.
        let unlimited = core.guided().gp.limits.is_none();
        let paced = if ticked {
            pacer.on_tick()
        } else {
            pacer.on_input()
        };
        let advance = paced || unlimited;
        let status_tick = ticked && ticker.ticks.is_multiple_of(every.status);
        let tick = core.step(woke, advance);
        let out = &tick.out;
        books.note(out, &mut ticker);
        let frames = (frame_id, core.guided().wrench_frame.as_str());
        // While samples are answered as they come, a tick has no wrench to
        // send unless the state moved on (stale ramp, clutch, disable).
        let recent = books
            .answered
            .is_some_and(|t| woke.duration_since(t) < KEEP_ALIVE);
        let wrench = wrench_due(out, ticked, recent, status_tick);
        // Paced: one target per period. Unlimited: each sample's projection
        // as it comes, and the ticks' while no sample is (as the wrench).
        let target = out
            .target
            .filter(|_| if unlimited { wrench } else { advance });
        streams.publish(
            pubs,
            (out, &tick.stamp),
            frames,
            (target, wrench),
            unlimited,
            core.feed,
        );
        if !ticked {
            books.answered = Some(woke);
        }
        if ticked && ticker.ticks.is_multiple_of(every.report) {
            report(state, &core, out);
        }
        if tick.changed || (ticked && ticker.ticks.is_multiple_of(every.marker)) {
            let stamp = now_stamp(core.feed);
            publish_markers(pubs, core.active(), out.target.as_ref(), (frame_id, stamp));
        }
        if status_tick {
            let due = books.rates_due(&ticker, &state.feed, rates);
            let view = (&tick, &ticker, node);
            publish_status(pubs, &core, view, &mut books.stats, frame_id, due);
        }
    }
}

/// The status of a status tick, and the diagnostics when `rates` are due.
fn publish_status(
    pubs: &LoopPubs,
    core: &LoopCore,
    (tick, ticker, node): (&Tick, &Ticker, &str),
    stats: &mut PeriodStats,
    frame_id: &str,
    rates: Option<[Frequency; 2]>,
) {
    let (g, act) = (core.guided(), core.active());
    let now = core.feed.now();
    let view = StatusView {
        out: &tick.out,
        task_name: &act.task_name,
        solution: act.solution,
        dof: act.subspace.as_ref().map_or(0, |s| s.dof() as u32),
        reason: &g.reason,
        dropped: core.feed.dropped.load(Ordering::Relaxed),
        ticks: ticker.ticks,
        overruns: ticker.overruns,
        tf_problems: &g.tf_problems,
        tf_mapped: g.tf_mapped,
        parameter_names: &act.parameter_names,
        parameters: core.parameters(),
        stamp: now.map(|s| wire::Time::from(&s)).unwrap_or_default(),
        // The node's clock is missing only while use_sim_time waits for
        // its first /clock.
        clock_missing: now.is_none(),
        node,
    };
    let (status, diagnostics) = view.messages(stats, frame_id, rates.as_ref().map(|r| &r[..]));
    let _ = pubs.status.publish(status);
    if let Some(d) = diagnostics {
        let _ = pubs.diagnostics.publish(d);
    }
}

/// Sends this tick's report to the sequence follower and the later objects
/// (every report tick: they are paced by it).
fn report(state: &NodeState, core: &LoopCore, out: &Output) {
    let r = LoopReport {
        generation: core.active().generation,
        state: out.state,
        distance: out.distance,
        angle: out.angle,
        mobile: out.target.map(|t| t * core.guided().gp.tool_to_mobile),
    };
    state.reports.send_replace(Some(r));
}

/// The RViz view of the active subspace, the target and the fixed elements.
fn publish_markers(
    pubs: &LoopPubs,
    act: &ActiveCopy,
    target: Option<&Isometry3<f64>>,
    (frame_id, stamp): (&str, wire::Time),
) {
    let h = wire::Header {
        stamp,
        frame_id: frame_id.to_string(),
    };
    let m = super::markers::subspace_markers(&h, act.subspace.as_deref(), target, &act.fixed);
    let _ = pubs.markers.publish(m);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance_io::store_master;
    use crate::params::NodeParams;
    use crate::services::load_task_file;
    use crate::tf_io::insert_transforms;
    use std::sync::mpsc;

    /// Master sample `i`: 1 mm apart along x, stamped 1 ms apart.
    fn master(i: u64) -> wire::PoseStamped {
        let mut m = wire::PoseStamped::default();
        m.header.stamp = wire::Time {
            sec: 1_000 + (i / 1000) as i32,
            nanosec: (i % 1000) as u32 * 1_000_000,
        };
        m.pose.position = wire::Point {
            x: 0.3 + 1e-3 * (i % 200) as f64,
            y: 0.1,
            z: 0.5,
        };
        m.pose.orientation.w = 1.0;
        m
    }

    /// A TF message of `n` frames under `world`.
    fn many_frames(n: usize) -> wire::TFMessage {
        let mut msg = wire::TFMessage::default();
        for k in 0..n {
            let mut t = wire::TransformStamped::default();
            t.header.frame_id = "world".into();
            t.child_frame_id = format!("f{k}");
            t.transform.translation.x = k as f64 * 1e-3;
            t.transform.rotation.w = 1.0;
            msg.transforms.push(t);
        }
        msg
    }

    /// The handoff without DDS: while the state's owner is busy (TF updates
    /// of 5000 frames and installs of re-solved tasks, each a command),
    /// master samples at 1 kHz each reach the loop with their own data.
    #[test]
    fn every_wake_answers_its_own_sample_while_the_state_owner_is_busy() {
        let task = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../config/tasks/painting.yaml"
        );
        let state = Arc::new(NodeState::new(NodeParams::default()));
        load_task_file(&state, task).unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let writer = {
            let (state, stop, tf) = (state.clone(), stop.clone(), many_frames(5000));
            std::thread::spawn(move || {
                let mut busy = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    assert_eq!(insert_transforms(&state, tf.clone(), false), None);
                    if busy.is_multiple_of(4) {
                        load_task_file(&state, task).unwrap();
                    }
                    busy += 1;
                }
                busy
            })
        };
        let (wake_tx, wake_rx) = mpsc::sync_channel::<()>(1);
        let (seen_tx, seen_rx) = mpsc::channel::<Tick>();
        let looping = {
            let (state, stop) = (state.clone(), stop.clone());
            std::thread::spawn(move || {
                let mut core = LoopCore::new(&state.feed);
                let mut ticker = Ticker::new(1000.0);
                while !stop.load(Ordering::Relaxed) {
                    let woken = ticker.wait(Some(&wake_rx)).is_none();
                    let tick = core.step(Instant::now(), true);
                    if woken {
                        let _ = seen_tx.send(tick);
                    }
                }
            })
        };
        // At least 1000 samples, and on until 100 of them arrived while
        // the owner was busy (how often it is depends on the scheduler: 90
        // of the first 1000 once, with other tests on both cores).
        let (n, most, mut while_busy, mut sent) = (1000u64, 10_000u64, 0u64, 0u64);
        let start = Instant::now();
        for i in 1..=most {
            if i > n && while_busy >= n / 10 {
                break;
            }
            sent = i;
            let msg = master(i);
            while_busy += u64::from(state.owner_busy());
            assert_eq!(store_master(&state, &msg), Ok(i));
            wake_tx.send(()).unwrap();
            let tick = seen_rx.recv_timeout(Duration::from_secs(5)).unwrap();
            // Stamps are 1 ms apart: the stamp names the sample answered.
            assert_eq!(
                tick.stamp,
                Stamp::from(&msg.header.stamp),
                "wake {i} answered another sample"
            );
            assert!(
                tick.out.target.is_some(),
                "sample {i}: {:?}",
                tick.out.state
            );
            // 1 kHz: the next sample 1 ms after this one.
            let next = start + Duration::from_millis(i);
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
        stop.store(true, Ordering::Relaxed);
        let busy = writer.join().unwrap();
        looping.join().unwrap();
        eprintln!(
            "{while_busy} of {sent} samples arrived while the state's owner was busy; {busy} updates"
        );
        assert!(busy > 0);
        assert!(
            while_busy >= n / 10,
            "only {while_busy} of {sent} samples arrived while the state's owner was busy"
        );
    }
}
