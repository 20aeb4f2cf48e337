//! The guidance loop's ROS side: the master and fixed-object pose
//! subscribers, the fixed-period loop thread that calls
//! [`pmf::guidance::step`], and what it publishes (target pose, wrench,
//! status, diagnostics, markers, the target as a TF frame).

use futures::StreamExt;
use nalgebra::Isometry3;
use ros2_client::{MessageTypeName, Name, Node, Publisher, Subscription};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::convert::{check_name, master_from_wire, pose_from_wire, pose_to_wire, vector_to_wire};
use super::params::NodeParams;
use super::ros::{loop_reliable_qos, reliable_qos, stream_qos, topic, Logger};
use super::status::{now_stamp, PeriodStats, StatusView};
use super::tf_io::{target_transform, tf_loop_qos, tf_qos, TF_TOPIC};
use super::{lock, wire, MasterSample, Shared};
use pmf::guidance::{step, GuidanceParams, Input, Memory, Output, State};
use pmf::session::with_object_pose;
use pmf::solution::Solution;

/// Publishers and subscribers of the guidance.
pub struct GuidanceIo {
    pubs: LoopPubs,
    master_sub: Subscription<wire::PoseStamped>,
    fixed_sub: Subscription<wire::PoseStamped>,
    present_sub: Subscription<wire::Bool>,
    rates: Rates,
    frame_id: String,
    /// `publish_on_input`: a new master sample wakes the loop at once.
    on_input: bool,
}

/// The loop's publishers.
struct LoopPubs {
    target: Publisher<wire::PoseStamped>,
    wrench: Publisher<wire::WrenchStamped>,
    status: Publisher<wire::GuidanceStatus>,
    diagnostics: Publisher<wire::DiagnosticArray>,
    markers: Publisher<wire::MarkerArray>,
    /// The target on `/tf`, when `target_frame_id` is set.
    target_frame: Option<TargetFrame>,
}

/// The target broadcast as a TF frame, every `every`th published target.
struct TargetFrame {
    publisher: Publisher<wire::TFMessage>,
    child: String,
    every: u64,
    /// Targets published so far.
    count: std::cell::Cell<u64>,
}

/// Loop and status rates (Hz).
#[derive(Debug, Clone, Copy)]
struct Rates {
    loop_hz: f64,
    status_hz: f64,
}

impl GuidanceIo {
    /// Creates the topics, publishers and subscribers named by `p`.
    pub fn create(node: &mut Node, p: &NodeParams) -> Result<Self, String> {
        let pose = ("geometry_msgs", "PoseStamped");
        let sq = stream_qos(p.sensor_data_qos);
        let (rq, lq) = (reliable_qos(), loop_reliable_qos());
        let t_master = topic(node, "master_pose_topic", &p.master_pose_topic, pose, &sq)?;
        let t_target = topic(node, "target_pose_topic", &p.target_pose_topic, pose, &sq)?;
        let wrench = ("geometry_msgs", "WrenchStamped");
        let t_wrench = topic(node, "wrench_topic", &p.wrench_topic, wrench, &sq)?;
        let status = ("pmf_msgs", "GuidanceStatus");
        let t_status = topic(node, "status_topic", &p.status_topic, status, &rq)?;
        let markers = ("visualization_msgs", "MarkerArray");
        let t_markers = topic(node, "marker_topic", &p.marker_topic, markers, &rq)?;
        let t_fixed = topic(node, "fixed_pose_topic", &p.fixed_pose_topic, pose, &rq)?;
        let present = ("std_msgs", "Bool");
        let t_present = topic(
            node,
            "operator_present_topic",
            &p.operator_present_topic,
            present,
            &rq,
        )?;
        let t_diag = node
            .create_topic(
                &Name::parse("/diagnostics").map_err(|e| format!("{e:?}"))?,
                MessageTypeName::new("diagnostic_msgs", "DiagnosticArray"),
                &rq,
            )
            .map_err(|e| format!("diagnostics: {e:?}"))?;
        let e = |what: &'static str| move |e| format!("{what}: {e:?}");
        let target_frame = if p.target_frame_id.is_empty() {
            None
        } else {
            let tf = ("tf2_msgs", "TFMessage");
            let t_tf = topic(node, "target_frame_id", TF_TOPIC, tf, &tf_qos())?;
            Some(TargetFrame {
                publisher: node
                    .create_publisher(&t_tf, Some(tf_loop_qos()))
                    .map_err(e("/tf publisher"))?,
                child: p.target_frame_id.clone(),
                every: p.target_frame_decimation.max(1) as u64,
                count: std::cell::Cell::new(0),
            })
        };
        let pubs = LoopPubs {
            target: node
                .create_publisher(&t_target, Some(sq.clone()))
                .map_err(e("target publisher"))?,
            wrench: node
                .create_publisher(&t_wrench, Some(sq.clone()))
                .map_err(e("wrench publisher"))?,
            status: node
                .create_publisher(&t_status, Some(lq.clone()))
                .map_err(e("status publisher"))?,
            diagnostics: node
                .create_publisher(&t_diag, Some(lq.clone()))
                .map_err(e("diagnostics publisher"))?,
            markers: node
                .create_publisher(&t_markers, Some(lq))
                .map_err(e("marker publisher"))?,
            target_frame,
        };
        Ok(GuidanceIo {
            pubs,
            master_sub: node
                .create_subscription(&t_master, Some(sq))
                .map_err(e("master subscription"))?,
            fixed_sub: node
                .create_subscription(&t_fixed, Some(rq.clone()))
                .map_err(e("fixed pose subscription"))?,
            present_sub: node
                .create_subscription(&t_present, Some(rq))
                .map_err(e("operator present subscription"))?,
            rates: Rates {
                loop_hz: p.loop_rate_hz,
                status_hz: p.status_rate_hz,
            },
            frame_id: p.frame_id.clone(),
            on_input: p.publish_on_input,
        })
    }

    /// Starts the subscriber tasks and the loop thread (which ends when
    /// `stop` is set).
    pub fn start(
        self,
        shared: Arc<Mutex<Shared>>,
        log: Arc<Logger>,
        stop: Arc<AtomicBool>,
    ) -> (
        Vec<tokio::task::JoinHandle<()>>,
        Option<std::thread::JoinHandle<()>>,
    ) {
        let GuidanceIo {
            pubs,
            master_sub,
            fixed_sub,
            present_sub,
            rates,
            frame_id,
            on_input,
        } = self;
        // A new master sample wakes the loop (a full channel means it is
        // already awake).
        let (wake_tx, wake_rx) = std::sync::mpsc::sync_channel::<()>(1);
        let wake_rx = on_input.then_some(wake_rx);
        let tasks = vec![
            tokio::spawn(store_master_poses(
                master_sub,
                shared.clone(),
                log.clone(),
                wake_tx,
            )),
            tokio::spawn(follow_fixed_poses(fixed_sub, shared.clone(), log.clone())),
            tokio::spawn(follow_operator_present(
                present_sub,
                shared.clone(),
                log.clone(),
            )),
        ];
        let spawned = std::thread::Builder::new()
            .name("pmf_guidance".into())
            .spawn(move || {
                guidance_loop(&shared, &pubs, rates, &frame_id, wake_rx.as_ref(), &stop)
            });
        match spawned {
            Ok(t) => (tasks, Some(t)),
            Err(e) => {
                log.warn(&format!("guidance loop thread not started: {e}"));
                (tasks, None)
            }
        }
    }
}

/// The master subscriber: stores the latest valid pose and its arrival;
/// invalid ones are dropped and counted (a warning at most once a second).
async fn store_master_poses(
    sub: Subscription<wire::PoseStamped>,
    shared: Arc<Mutex<Shared>>,
    log: Arc<Logger>,
    wake: std::sync::mpsc::SyncSender<()>,
) {
    let mut s = Box::pin(sub.async_stream());
    let mut warned = Instant::now() - Duration::from_secs(10);
    while let Some(r) = s.next().await {
        let Ok((msg, _)) = r else { continue };
        let mut st = lock(&shared);
        match master_from_wire(&st.params.master_frame_id, &msg) {
            Ok(pose) => {
                st.master = Some(MasterSample {
                    pose,
                    arrived: Instant::now(),
                    stamp: msg.header.stamp,
                });
                drop(st);
                let _ = wake.try_send(());
            }
            Err(e) => {
                st.dropped_inputs += 1;
                if warned.elapsed() > Duration::from_secs(1) {
                    warned = Instant::now();
                    drop(st);
                    log.warn(&format!("master pose dropped: {e}"));
                }
            }
        }
    }
}

/// The clutch topic: stores whether the operator is present (logged when
/// it changes).
async fn follow_operator_present(
    sub: Subscription<wire::Bool>,
    shared: Arc<Mutex<Shared>>,
    log: Arc<Logger>,
) {
    let mut s = Box::pin(sub.async_stream());
    while let Some(r) = s.next().await {
        let Ok((msg, _)) = r else { continue };
        if let Some(line) = set_operator_present(&shared, msg.data) {
            log.info(&line);
        }
    }
}

/// Sets the clutch: the log line when it changed.
pub fn set_operator_present(shared: &Mutex<Shared>, present: bool) -> Option<String> {
    let mut st = lock(shared);
    let changed = st.operator_present != present;
    st.operator_present = present;
    changed.then(|| {
        format!(
            "clutch {}",
            if present {
                "engaged (operator present): re-indexed from the held target"
            } else {
                "released (operator not present): zero wrench, target held"
            }
        )
    })
}

/// The fixed-object pose subscriber: each new pose re-solves the task.
async fn follow_fixed_poses(
    sub: Subscription<wire::PoseStamped>,
    shared: Arc<Mutex<Shared>>,
    log: Arc<Logger>,
) {
    let mut s = Box::pin(sub.async_stream());
    while let Some(r) = s.next().await {
        let Ok((msg, _)) = r else { continue };
        match move_fixed_object(&shared, &msg) {
            Ok(Some(text)) => log.info(&text),
            Ok(None) => {}
            Err(text) => log.warn(&text),
        }
    }
}

/// Applies a fixed-object pose: re-solves the active task (outside the
/// lock), keeping the solution nearest to the current one, and swaps it in
/// unless the task changed meanwhile.
pub fn move_fixed_object(
    shared: &Mutex<Shared>,
    msg: &wire::PoseStamped,
) -> Result<Option<String>, String> {
    let object = msg.header.frame_id.as_str();
    check_name("fixed_object_poses.header.frame_id", object).map_err(|e| {
        lock(shared).dropped_inputs += 1;
        format!("fixed object pose dropped: {e}")
    })?;
    let pose = pose_from_wire("fixed_object_poses.pose", &msg.pose).map_err(|e| {
        lock(shared).dropped_inputs += 1;
        format!("fixed object pose dropped: {e}")
    })?;
    let (task, previous, generation) = {
        let st = lock(shared);
        let Some(a) = st.session.active.as_ref() else {
            return Ok(None);
        };
        let previous = a.selected().map(|s| s.representative);
        (a.task.clone(), previous, st.session.generation)
    };
    let moved = with_object_pose(&task, previous, object, &pose).map_err(|e| match e {
        pmf::session::SessionError::UnknownObject { .. } => {
            lock(shared).dropped_inputs += 1;
            format!("fixed object pose for unknown object '{object}' (header.frame_id) ignored")
        }
        other => other.to_string(),
    })?;
    let Some(active) = moved else {
        return Ok(None);
    };
    let status = active.report.status;
    let count = active.report.solutions.len();
    let reason = format!("after '{object}' moved the task is {status}");
    if !lock(shared)
        .session
        .install_if_current(generation, active, reason)
    {
        return Ok(None);
    }
    Ok(Some(if count == 0 {
        format!("fixed object '{object}' moved: task now {status}; guidance stopped")
    } else {
        format!("fixed object '{object}' moved: task re-solved, {count} solution(s)")
    }))
}

/// The master pose as the loop last read it.
#[derive(Debug, Clone, Copy)]
struct MasterRead {
    pose: Isometry3<f64>,
    arrived: Instant,
    stamp: (i32, u32),
    /// Sample time (s): its header stamp when set, else its arrival.
    sample_time: f64,
}

impl MasterRead {
    /// Its header stamp.
    fn stamp(&self) -> wire::Time {
        wire::Time {
            sec: self.stamp.0,
            nanosec: self.stamp.1,
        }
    }
}

/// What the loop last read of the shared state.
#[derive(Default)]
struct Snapshot {
    master: Option<MasterRead>,
    enabled: bool,
    present: bool,
    gp: GuidanceParams,
    reason: String,
    dropped: u64,
    /// Frame of the published wrench: `master_frame_id`, or "master".
    wrench_frame: String,
    /// The first master stamp's second: sample times count from it.
    stamp_base: Option<i32>,
    /// Mapped fixed objects whose TF frame cannot be found.
    tf_problems: Vec<String>,
    /// How many fixed objects are mapped to TF frames.
    tf_mapped: usize,
}

/// What the loop keeps of the active task, refreshed when it changes.
#[derive(Default)]
struct ActiveCopy {
    generation: u64,
    subspace: Option<Solution>,
    incompatible: bool,
    task_name: String,
    solution: u32,
    fixed: Vec<pmf::geometry::Element>,
    /// The selected solution's parameter names.
    parameter_names: Vec<String>,
}

impl Snapshot {
    /// Refreshes from the shared state without ever waiting for the lock (a
    /// preempted holder must not stall a real-time tick): when it is busy,
    /// this tick uses the previous snapshot. Copies the subspace only when
    /// the task changed (then `mem` engages anew: the wrench blends from
    /// its last value): returns whether it did.
    fn refresh(
        &mut self,
        shared: &Mutex<Shared>,
        act: &mut ActiveCopy,
        mem: &mut Memory,
        epoch: Instant,
        status_tick: bool,
    ) -> bool {
        let Ok(st) = shared.try_lock() else {
            return false;
        };
        let changed = st.session.generation != act.generation;
        if changed {
            if st.session.joinable {
                mem.engage_joinable();
            } else {
                mem.engage();
            }
            *act = ActiveCopy::of(&st);
            self.reason = st.session.inactive_reason.clone();
        }
        let base = &mut self.stamp_base;
        self.master = st.master.as_ref().map(|m| {
            let (sec, nanosec) = (m.stamp.sec, m.stamp.nanosec);
            let sample_time = if sec != 0 || nanosec != 0 {
                // From the first stamp's second: the step differences the
                // times, and seconds since 1970 as f64 keep only 0.2 µs.
                let b = *base.get_or_insert(sec);
                (i64::from(sec) - i64::from(b)) as f64 + 1e-9 * nanosec as f64
            } else {
                m.arrived.saturating_duration_since(epoch).as_secs_f64()
            };
            MasterRead {
                pose: m.pose,
                arrived: m.arrived,
                stamp: (sec, nanosec),
                sample_time,
            }
        });
        self.enabled = st.params.guidance_enabled;
        self.present = st.operator_present;
        self.dropped = st.dropped_inputs;
        if status_tick {
            self.gp = GuidanceParams::from(&st.params);
            let frame = match st.params.master_frame_id.as_str() {
                "" => "master",
                f => f,
            };
            if self.wrench_frame != frame {
                self.wrench_frame = frame.to_string();
            }
            if self.reason != st.session.inactive_reason {
                self.reason = st.session.inactive_reason.clone();
            }
            if self.tf_problems != st.tf_problems {
                self.tf_problems = st.tf_problems.clone();
            }
            self.tf_mapped = st.params.fixed_object_frames.0.len();
        }
        changed
    }
}

impl ActiveCopy {
    /// The loop's copy of the session's active task.
    fn of(st: &Shared) -> Self {
        let generation = st.session.generation;
        match &st.session.active {
            Some(a) => ActiveCopy {
                generation,
                subspace: a.selected().cloned(),
                incompatible: a.report.solutions.is_empty(),
                task_name: a.task.name.clone(),
                solution: a.solution as u32,
                fixed: a.compiled.problem.fixed.clone(),
                parameter_names: a.selected().map_or_else(Vec::new, |s| {
                    s.params().iter().map(|p| p.name.to_string()).collect()
                }),
            },
            None => ActiveCopy {
                generation,
                ..Default::default()
            },
        }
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

/// With `publish_on_input`, a guiding tick publishes only when no master
/// sample was answered for this long: the stream stays alive (≥ 200 Hz)
/// without doubling every sample at high loop rates.
const KEEP_ALIVE: Duration = Duration::from_millis(5);

/// Fixed-period timing: sleeps to the next tick, counts ticks and overruns
/// (a tick later than one period re-bases the schedule).
struct Ticker {
    period: Duration,
    next: Instant,
    last: Instant,
    ticks: u64,
    overruns: u64,
}

impl Ticker {
    fn new(rate_hz: f64) -> Self {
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
    fn wait(&mut self, input: Option<&std::sync::mpsc::Receiver<()>>) -> Option<(Instant, f64)> {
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

fn guidance_loop(
    shared: &Mutex<Shared>,
    pubs: &LoopPubs,
    rates: Rates,
    frame_id: &str,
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
    let status_every = ((rates.loop_hz / rates.status_hz).round() as u64).max(1);
    let marker_every = (rates.loop_hz.round() as u64).max(1);
    let report_every = ((rates.loop_hz / REPORT_HZ).round() as u64).max(1);
    let mut mem = Memory::default();
    let mut act = ActiveCopy {
        generation: u64::MAX,
        ..Default::default()
    };
    let mut stats = PeriodStats::new();
    let mut was_guiding = false;
    let mut last_state = State::Idle;
    let mut snap = Snapshot {
        gp: GuidanceParams::from(&lock(shared).params),
        wrench_frame: "master".into(),
        present: true,
        ..Default::default()
    };
    let mut ticker = Ticker::new(rates.loop_hz);
    let mut last_stamp = wire::Time::default();
    let epoch = Instant::now();
    // The time of the last step, ticked or woken by input, and of the last
    // answered master sample (ticks then only keep status and the
    // watchdog, and publish again after KEEP_ALIVE without input).
    let mut last_step = Instant::now();
    let mut answered: Option<Instant> = None;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        let (woke, ticked) = match ticker.wait(input) {
            Some((woke, tick_dt)) => {
                stats.record(tick_dt);
                (woke, true)
            }
            None => (Instant::now(), false),
        };
        let dt = woke.duration_since(last_step).as_secs_f64();
        last_step = woke;
        let status_tick = ticked && ticker.ticks.is_multiple_of(status_every);
        let changed = snap.refresh(shared, &mut act, &mut mem, epoch, status_tick);
        let (master, age, sample_time) = match snap.master {
            Some(m) => {
                last_stamp = m.stamp();
                let age = woke.saturating_duration_since(m.arrived).as_secs_f64();
                (Some(m.pose), age, m.sample_time)
            }
            None => (None, f64::INFINITY, 0.0),
        };
        let input = Input {
            master: master.as_ref(),
            age,
            subspace: act.subspace.as_ref(),
            incompatible: act.incompatible,
            enabled: snap.enabled,
            present: snap.present,
            dt,
            sample_time,
        };
        let out = step(&input, &snap.gp, &mut mem);
        if out.state != last_state {
            log_transition(last_state, &out);
            last_state = out.state;
        }
        // Period statistics cover the current guiding stretch.
        if out.state == State::Guiding && !was_guiding {
            stats = PeriodStats::new();
            ticker.overruns = 0;
        }
        was_guiding = out.state == State::Guiding;
        let frames = (frame_id, snap.wrench_frame.as_str());
        // While samples are answered as they come, a tick has nothing new
        // to send unless the state moved on (stale ramp, clutch, disable).
        let recent = answered.is_some_and(|t| woke.duration_since(t) < KEEP_ALIVE);
        // A target held between samples (samples paused while it moved:
        // it stops within the limits, stamped after the last sample) is
        // new: it goes out, or the stream would skip a step.
        let following = matches!(out.state, State::Guiding | State::Joining);
        if !(ticked && recent && following && out.target_delay == 0.0) {
            publish_streams(pubs, &out, &last_stamp, frames, status_tick);
        }
        if !ticked {
            answered = Some(woke);
        }
        if ticked && ticker.ticks.is_multiple_of(report_every) {
            report(shared, &act, &out, &snap.gp);
        }
        if changed || (ticked && ticker.ticks.is_multiple_of(marker_every)) {
            publish_markers(pubs, &act, out.target.as_ref(), frame_id);
        }
        if status_tick {
            let view = StatusView {
                out: &out,
                task_name: &act.task_name,
                solution: act.solution,
                dof: act.subspace.as_ref().map_or(0, |s| s.dof() as u32),
                reason: &snap.reason,
                dropped: snap.dropped,
                ticks: ticker.ticks,
                overruns: ticker.overruns,
                tf_problems: &snap.tf_problems,
                tf_mapped: snap.tf_mapped,
                parameter_names: &act.parameter_names,
                parameters: mem.parameters(),
            };
            let (status, diagnostics) = view.messages(&mut stats, frame_id);
            let _ = pubs.status.publish(status);
            let _ = pubs.diagnostics.publish(diagnostics);
        }
    }
}

/// How often the loop reports to the sequence follower (Hz).
const REPORT_HZ: f64 = 100.0;

/// Leaves this tick's state for the sequence follower, without waiting for
/// the lock (a busy lock skips one report).
fn report(shared: &Mutex<Shared>, act: &ActiveCopy, out: &Output, gp: &GuidanceParams) {
    if let Ok(mut st) = shared.try_lock() {
        st.loop_report = Some(super::LoopReport {
            generation: act.generation,
            state: out.state,
            distance: out.distance,
            angle: out.angle,
            mobile: out.target.map(|t| t * gp.tool_to_mobile),
        });
    }
}

/// `stamp` plus `delay` seconds (a zero stamp stays zero: the master sends
/// none).
fn delayed(stamp: &wire::Time, delay: f64) -> wire::Time {
    if (stamp.sec == 0 && stamp.nanosec == 0) || delay == 0.0 || !delay.is_finite() {
        return stamp.clone();
    }
    let ns = i64::from(stamp.sec) * 1_000_000_000
        + i64::from(stamp.nanosec)
        + (delay * 1e9).round() as i64;
    wire::Time {
        sec: ns.div_euclid(1_000_000_000) as i32,
        nanosec: ns.rem_euclid(1_000_000_000) as u32,
    }
}

/// The RViz view of the active subspace, the target and the fixed elements.
fn publish_markers(
    pubs: &LoopPubs,
    act: &ActiveCopy,
    target: Option<&Isometry3<f64>>,
    frame_id: &str,
) {
    let h = wire::Header {
        stamp: now_stamp(),
        frame_id: frame_id.to_string(),
    };
    let m = super::markers::subspace_markers(&h, act.subspace.as_ref(), target, &act.fixed);
    let _ = pubs.markers.publish(m);
}

/// The high-rate outputs of one tick: the target whenever there is one
/// (guiding, joining, or held and stopping: stale, clutch released,
/// aligning, disabled, disconnected), stamped with the master sample's
/// stamp plus the target's delay after it (0 while it follows samples), and
/// the wrench (every tick unless idle, then at the status rate), stamped
/// with the master sample's stamp; `(task frame, wrench frame)`.
fn publish_streams(
    pubs: &LoopPubs,
    out: &Output,
    stamp: &wire::Time,
    (frame_id, wrench_frame): (&str, &str),
    status_tick: bool,
) {
    if let Some(t) = out.target {
        let stamp = delayed(stamp, out.target_delay);
        if let Some(f) = &pubs.target_frame {
            let n = f.count.get();
            f.count.set(n + 1);
            if n.is_multiple_of(f.every) {
                // A frame needs a time: the wall clock when the master
                // sends no stamp.
                let at = match stamp {
                    wire::Time { sec: 0, nanosec: 0 } => now_stamp(),
                    ref s => s.clone(),
                };
                let _ = f
                    .publisher
                    .publish(target_transform(&t, frame_id, &f.child, at));
            }
        }
        let _ = pubs.target.publish(wire::PoseStamped {
            header: wire::Header {
                stamp,
                frame_id: frame_id.to_string(),
            },
            pose: pose_to_wire(&t),
        });
    }
    if out.state != State::Idle || status_tick {
        let _ = pubs.wrench.publish(wire::WrenchStamped {
            header: wire::Header {
                stamp: stamp.clone(),
                frame_id: wrench_frame.to_string(),
            },
            wrench: wire::Wrench {
                force: vector_to_wire(&out.force),
                torque: vector_to_wire(&out.torque),
            },
        });
    }
}
