//! The guidance loop's ROS side: publishers of target pose, wrench, status
//! and diagnostics, the fixed-object pose subscriber, and the fixed-period
//! loop thread that calls [`crate::guidance::step`].

use futures::StreamExt;
use ros2_client::{MessageTypeName, Name, Node, Publisher, Subscription};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::convert::{pose_from_wire, pose_to_wire};
use super::{
    guidance_params, lock, loop_reliable_qos, params, reliable_qos, stream_qos, wire, Logger,
    Shared,
};
use crate::guidance::{step, Input, Memory, State};
use crate::solution::Solution;
use crate::solver::{solve_with, SolveOptions};

/// Publishers and subscribers of the guidance.
pub struct GuidanceIo {
    target: Publisher<wire::PoseStamped>,
    wrench: Publisher<wire::WrenchStamped>,
    status: Publisher<wire::GuidanceStatus>,
    diagnostics: Publisher<wire::DiagnosticArray>,
    markers: Publisher<wire::MarkerArray>,
    fixed_sub: Subscription<wire::PoseStamped>,
    loop_rate: f64,
    status_rate: f64,
    frame_id: String,
}

fn now_stamp() -> wire::Time {
    let d = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    wire::Time {
        sec: d.as_secs() as i32,
        nanosec: d.subsec_nanos(),
    }
}

impl GuidanceIo {
    /// Creates the topics.
    pub fn create(node: &mut Node, values: &params::Values, sensor: bool) -> Result<Self, String> {
        let mk = |node: &mut Node, key: &str, pkg: &str, ty: &str, q: &ros2_client::QosProfile| {
            super::topic_from_param(node, values, key, pkg, ty, q)
        };
        let sq = stream_qos(sensor);
        let rq = reliable_qos();
        let lq = loop_reliable_qos();
        let t_target = mk(
            node,
            "target_pose_topic",
            "geometry_msgs",
            "PoseStamped",
            &sq,
        )?;
        let t_wrench = mk(node, "wrench_topic", "geometry_msgs", "WrenchStamped", &sq)?;
        let t_status = mk(node, "status_topic", "pmf_msgs", "GuidanceStatus", &rq)?;
        let t_markers = mk(
            node,
            "marker_topic",
            "visualization_msgs",
            "MarkerArray",
            &rq,
        )?;
        let t_fixed = mk(
            node,
            "fixed_pose_topic",
            "geometry_msgs",
            "PoseStamped",
            &rq,
        )?;
        let t_diag = node
            .create_topic(
                &Name::parse("/diagnostics").map_err(|e| format!("{e:?}"))?,
                MessageTypeName::new("diagnostic_msgs", "DiagnosticArray"),
                &rq,
            )
            .map_err(|e| format!("diagnostics: {e:?}"))?;
        Ok(GuidanceIo {
            target: node
                .create_publisher(&t_target, Some(sq.clone()))
                .map_err(|e| format!("target publisher: {e:?}"))?,
            wrench: node
                .create_publisher(&t_wrench, Some(sq))
                .map_err(|e| format!("wrench publisher: {e:?}"))?,
            status: node
                .create_publisher(&t_status, Some(lq.clone()))
                .map_err(|e| format!("status publisher: {e:?}"))?,
            diagnostics: node
                .create_publisher(&t_diag, Some(lq.clone()))
                .map_err(|e| format!("diagnostics publisher: {e:?}"))?,
            markers: node
                .create_publisher(&t_markers, Some(lq.clone()))
                .map_err(|e| format!("marker publisher: {e:?}"))?,
            fixed_sub: node
                .create_subscription(&t_fixed, Some(rq))
                .map_err(|e| format!("fixed pose subscription: {e:?}"))?,
            loop_rate: params::f64_of(values, "loop_rate_hz"),
            status_rate: params::f64_of(values, "status_rate_hz"),
            frame_id: params::str_of(values, "frame_id"),
        })
    }

    /// Starts the fixed-pose task and the loop thread. Returns the
    /// fixed-pose task and the loop thread, which ends when
    /// `stop` is set.
    pub fn start(
        self,
        shared: Arc<Mutex<Shared>>,
        log: Arc<Logger>,
        stop: Arc<std::sync::atomic::AtomicBool>,
    ) -> (
        Option<tokio::task::JoinHandle<()>>,
        Option<std::thread::JoinHandle<()>>,
    ) {
        let GuidanceIo {
            target,
            wrench,
            status,
            diagnostics,
            markers,
            fixed_sub,
            loop_rate,
            status_rate,
            frame_id,
        } = self;
        let pubs = LoopPubs {
            target,
            wrench,
            status,
            diagnostics,
            markers,
        };
        let fixed_task;
        {
            let shared = shared.clone();
            let log = log.clone();
            fixed_task = Some(tokio::spawn(async move {
                let mut s = Box::pin(fixed_sub.async_stream());
                while let Some(r) = s.next().await {
                    let Ok((msg, _)) = r else { continue };
                    let m = move_fixed_object(&shared, &msg);
                    match m {
                        Ok(Some(text)) => log.info(&text),
                        Ok(None) => {}
                        Err(text) => log.warn(&text),
                    }
                }
            }));
        }
        let spawned = std::thread::Builder::new()
            .name("pmf_guidance".into())
            .spawn(move || guidance_loop(&shared, &pubs, loop_rate, status_rate, &frame_id, &stop));
        match spawned {
            Ok(t) => (fixed_task, Some(t)),
            Err(e) => {
                log.warn(&format!("guidance loop thread not started: {e}"));
                (fixed_task, None)
            }
        }
    }
}

/// Applies a fixed-object pose: re-solves the active task, keeping the
/// branch nearest to the current target.
pub fn move_fixed_object(
    shared: &Mutex<Shared>,
    msg: &wire::PoseStamped,
) -> Result<Option<String>, String> {
    let object = msg.header.frame_id.clone();
    let pose = pose_from_wire("fixed_object_poses.pose", &msg.pose).map_err(|e| {
        lock(shared).dropped_inputs += 1;
        format!("fixed object pose dropped: {e}")
    })?;
    let snapshot = {
        let st = lock(shared);
        let Some(a) = st.active.as_ref() else {
            return Ok(None);
        };
        (
            a.task.clone(),
            a.report.solutions.get(a.branch).map(|s| s.representative),
            a.branch,
            a.generation,
        )
    };
    let (mut task, previous, _branch, generation) = snapshot;
    let Some(k) = task.fixed.iter().position(|o| o.name == object) else {
        lock(shared).dropped_inputs += 1;
        return Err(format!(
            "fixed object pose for unknown object '{object}' (header.frame_id) ignored"
        ));
    };
    let new_pose = crate::task::PoseSpec::from_isometry(&pose);
    if task.fixed[k].pose == new_pose {
        return Ok(None);
    }
    task.fixed[k].pose = new_pose;
    let compiled = task
        .compile("fixed pose update")
        .map_err(|e| e.to_string())?;
    let report = solve_with(
        &compiled.problem,
        &SolveOptions {
            reference: compiled.reference,
        },
    )
    .map_err(|e| e.to_string())?;
    let mut st = lock(shared);
    // The task may have been replaced meanwhile.
    if st.active.as_ref().map(|a| a.generation) != Some(generation) {
        return Ok(None);
    }
    st.generation += 1;
    let generation = st.generation;
    let msg = if report.solutions.is_empty() {
        st.inactive_reason = format!("after '{object}' moved the task is {}", report.status);
        format!(
            "fixed object '{object}' moved: task now {}; guidance stopped",
            report.status
        )
    } else {
        st.inactive_reason.clear();
        format!(
            "fixed object '{object}' moved: task re-solved, {} solution(s)",
            report.solutions.len()
        )
    };
    let branch = previous
        .map(|p| super::nearest_branch(&report, &p))
        .unwrap_or(0);
    st.active = Some(super::Active {
        task,
        compiled,
        report,
        branch,
        generation,
    });
    Ok(Some(msg))
}

/// The loop's publishers.
struct LoopPubs {
    target: Publisher<wire::PoseStamped>,
    wrench: Publisher<wire::WrenchStamped>,
    status: Publisher<wire::GuidanceStatus>,
    diagnostics: Publisher<wire::DiagnosticArray>,
    markers: Publisher<wire::MarkerArray>,
}

/// Loop period statistics: a fixed histogram (10 µs bins up to 50 ms), so
/// recording allocates nothing.
pub struct PeriodStats {
    bins: Box<[u32; PeriodStats::BINS]>,
    count: u64,
    /// Since the last window reset: sum, max, count.
    window: (f64, f64, u64),
}

impl PeriodStats {
    const BINS: usize = 5000;
    const WIDTH: f64 = 10e-6;

    /// Empty.
    pub fn new() -> Self {
        PeriodStats {
            bins: Box::new([0; Self::BINS]),
            count: 0,
            window: (0.0, 0.0, 0),
        }
    }

    /// Records one period (s).
    pub fn record(&mut self, dt: f64) {
        let i = ((dt / Self::WIDTH) as usize).min(Self::BINS - 1);
        self.bins[i] += 1;
        self.count += 1;
        self.window.0 += dt;
        self.window.1 = self.window.1.max(dt);
        self.window.2 += 1;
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
        let (sum, max, n) = self.window;
        self.window = (0.0, 0.0, 0);
        (if n > 0 { sum / n as f64 } else { 0.0 }, max)
    }
}

impl Default for PeriodStats {
    fn default() -> Self {
        Self::new()
    }
}

/// What the loop last read of the shared state.
#[derive(Default)]
struct Snapshot {
    /// Master pose, arrival, stamp (sec, nanosec) and sample time.
    master: Option<(nalgebra::Isometry3<f64>, Instant, i32, u32, f64)>,
    enabled: bool,
    gp: crate::guidance::GuidanceParams,
    reason: String,
    dropped: u64,
}

/// What the loop keeps of the active task, refreshed when it changes.
#[derive(Default)]
struct ActiveCopy {
    generation: u64,
    subspace: Option<Solution>,
    incompatible: bool,
    task_name: String,
    branch: u32,
    fixed: Vec<crate::geometry::Element>,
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

fn guidance_loop(
    shared: &Mutex<Shared>,
    pubs: &LoopPubs,
    loop_rate: f64,
    status_rate: f64,
    frame_id: &str,
    stop: &std::sync::atomic::AtomicBool,
) {
    match realtime_priority() {
        Ok(()) => log::info!("guidance loop at {loop_rate} Hz with SCHED_FIFO priority 50"),
        Err(e) => log::warn!("guidance loop at {loop_rate} Hz: {e}"),
    }
    let period = Duration::from_secs_f64(1.0 / loop_rate);
    let status_every = ((loop_rate / status_rate).round() as u64).max(1);
    let marker_every = (loop_rate.round() as u64).max(1);
    let mut mem = Memory::default();
    let mut act = ActiveCopy {
        generation: u64::MAX,
        ..Default::default()
    };
    let mut stats = PeriodStats::new();
    let mut was_guiding = false;
    let mut snap = Snapshot {
        gp: guidance_params(&lock(shared).params),
        ..Default::default()
    };
    let mut next = Instant::now() + period;
    let mut last = Instant::now();
    let (mut ticks, mut overruns) = (0u64, 0u64);
    let mut last_stamp = wire::Time::default();
    let epoch = Instant::now();
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
        let woke = Instant::now();
        let dt = woke.duration_since(last).as_secs_f64();
        last = woke;
        if woke > next + period {
            overruns += 1;
            next = woke + period;
        } else {
            next += period;
        }
        ticks += 1;
        stats.record(dt);
        // Copy what the step needs under the lock; clone the subspace only
        // when the task changed.
        // Refresh the snapshot of the shared state without ever waiting for
        // the lock (a preempted holder must not stall a real-time tick):
        // when it is busy, this tick uses the previous snapshot.
        let mut changed = false;
        if let Ok(st) = shared.try_lock() {
            if st.generation != act.generation {
                changed = true;
                mem.reset();
                act = match &st.active {
                    Some(a) => ActiveCopy {
                        generation: st.generation,
                        subspace: a.report.solutions.get(a.branch).cloned(),
                        incompatible: a.report.solutions.is_empty(),
                        task_name: a.task.name.clone(),
                        branch: a.branch as u32,
                        fixed: a.compiled.problem.fixed.clone(),
                    },
                    None => ActiveCopy {
                        generation: st.generation,
                        ..Default::default()
                    },
                };
                snap.reason = st.inactive_reason.clone();
            }
            snap.master = st.master.as_ref().map(|(x, t, stamp)| {
                // The sample time: its header stamp when set, else its arrival.
                let sample = if stamp.sec != 0 || stamp.nanosec != 0 {
                    stamp.sec as f64 + 1e-9 * stamp.nanosec as f64
                } else {
                    t.saturating_duration_since(epoch).as_secs_f64()
                };
                (*x, *t, stamp.sec, stamp.nanosec, sample)
            });
            snap.enabled = st.guidance_enabled;
            snap.dropped = st.dropped_inputs;
            if ticks % status_every == 0 {
                snap.gp = guidance_params(&st.params);
                if snap.reason != st.inactive_reason {
                    snap.reason = st.inactive_reason.clone();
                }
            }
        }
        let (master, age, sample_time) = match snap.master {
            Some((x, arrived, sec, nanosec, sample)) => {
                last_stamp = wire::Time { sec, nanosec };
                (
                    Some(x),
                    woke.saturating_duration_since(arrived).as_secs_f64(),
                    sample,
                )
            }
            None => (None, f64::INFINITY, 0.0),
        };
        let (enabled, gp, dropped) = (snap.enabled, snap.gp, snap.dropped);
        let reason = &snap.reason;
        let out = step(
            &Input {
                master: master.as_ref(),
                age,
                subspace: act.subspace.as_ref(),
                incompatible: act.incompatible,
                enabled,
                dt,
                sample_time,
            },
            &gp,
            &mut mem,
        );
        // Period statistics cover the current guiding stretch.
        if out.state == State::Guiding && !was_guiding {
            stats = PeriodStats::new();
            overruns = 0;
        }
        was_guiding = out.state == State::Guiding;
        let header = wire::Header {
            stamp: last_stamp.clone(),
            frame_id: frame_id.to_string(),
        };
        if let (Some(t), State::Guiding | State::StaleInput) = (out.target, out.state) {
            let _ = pubs.target.publish(wire::PoseStamped {
                header: header.clone(),
                pose: pose_to_wire(&t),
            });
        }
        if out.state != State::Idle || ticks % status_every == 0 {
            let v = |x: nalgebra::Vector3<f64>| wire::Vector3 {
                x: x.x,
                y: x.y,
                z: x.z,
            };
            let _ = pubs.wrench.publish(wire::WrenchStamped {
                header: wire::Header {
                    stamp: last_stamp.clone(),
                    frame_id: "master".into(),
                },
                wrench: wire::Wrench {
                    force: v(out.force),
                    torque: v(out.torque),
                },
            });
        }
        if changed || ticks % marker_every == 0 {
            let h = wire::Header {
                stamp: now_stamp(),
                frame_id: frame_id.to_string(),
            };
            let _ = pubs.markers.publish(super::markers::subspace_markers(
                &h,
                act.subspace.as_ref(),
                out.target.as_ref(),
                &act.fixed,
            ));
        }
        if ticks % status_every == 0 {
            let (mean, max) = stats.take_window();
            let (p50, p99) = (stats.quantile(0.5), stats.quantile(0.99));
            let text = if reason.is_empty() || out.state == State::Guiding {
                out.state.text().to_string()
            } else {
                format!("{}: {reason}", out.state.text())
            };
            let dof = act.subspace.as_ref().map(|s| s.dof() as u32).unwrap_or(0);
            let _ = pubs.status.publish(wire::GuidanceStatus {
                header: wire::Header {
                    stamp: now_stamp(),
                    frame_id: frame_id.to_string(),
                },
                state: out.state.code(),
                state_text: text.clone(),
                task_name: act.task_name.clone(),
                branch: act.branch,
                dof,
                distance: out.distance,
                angle: out.angle,
                period_mean: mean,
                period_max: max,
                period_p50: p50,
                period_p99: p99,
                overruns,
                ticks,
                dropped_inputs: dropped,
            });
            let level = match out.state {
                State::Guiding | State::Idle | State::Disabled => 0u8,
                State::StaleInput => 1,
                State::Incompatible => 2,
            };
            let kv = |k: &str, v: String| wire::KeyValue {
                key: k.into(),
                value: v,
            };
            let _ = pubs.diagnostics.publish(wire::DiagnosticArray {
                header: wire::Header {
                    stamp: now_stamp(),
                    frame_id: String::new(),
                },
                status: vec![wire::DiagnosticStatus {
                    level,
                    name: "pmf_node: guidance".into(),
                    message: text,
                    hardware_id: "pmf".into(),
                    values: vec![
                        kv("task", act.task_name.clone()),
                        kv("dof", dof.to_string()),
                        kv("period_mean_s", format!("{mean:.6}")),
                        kv("period_max_s", format!("{max:.6}")),
                        kv("period_p99_s", format!("{p99:.6}")),
                        kv("overruns", overruns.to_string()),
                        kv("ticks", ticks.to_string()),
                        kv("dropped_inputs", dropped.to_string()),
                    ],
                }],
            });
        }
    }
}
