//! The guidance's inputs: the master, clutch and fixed-object pose
//! subscribers, and the set-up of the loop thread
//! ([`super::guidance_loop`]) with its publishers. The master subscriber
//! stores each valid sample in the loop's single slot and then wakes the
//! loop; it never waits for the state's owner.

use super::bus::{Delivery, Node, Subscription};
use futures::StreamExt;
use ros2_client::QosProfile;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::convert::{check_name, master_from_wire, pose_from_wire};
use super::feed::clutch_line;
use super::guidance_loop::{guidance_loop, Rates};
use super::loop_out::{LoopPubs, TargetFrame};
use super::params::NodeParams;
use super::qos_overrides::{QosOverrides, Side};
use super::ros::{
    loop_reliable_qos, loop_stream_qos, publisher, reliable_qos, stream_qos, subscription, Logger,
};
use super::rosargs::{NameKind, Names};
use super::tf_io::{tf_loop_qos, TF_TOPIC};
use super::{wire, NodeState};
use pmf::session::with_object_pose;
use pmf::stamp::Stamp;

/// Publishers and subscribers of the guidance.
pub struct GuidanceIo {
    pubs: LoopPubs,
    master_sub: Subscription<wire::PoseStamped>,
    fixed_sub: Subscription<wire::PoseStamped>,
    present_sub: Subscription<wire::Bool>,
    rates: Rates,
    frame_id: String,
    /// `/clock`, for `use_sim_time`.
    clock_sub: Subscription<wire::Clock>,
    /// The node's fully qualified name without the leading '/' (the
    /// diagnostics' prefix).
    node: String,
    /// `publish_on_input`: a new master sample wakes the loop at once.
    on_input: bool,
}

impl GuidanceIo {
    /// Creates the topics, publishers and subscribers named by `p`, with
    /// the QoS `overrides` for the streams; also the `(topic, side)` of
    /// each entity that takes overrides.
    pub fn create(
        node: &mut Node,
        names: &Names,
        p: &NodeParams,
        overrides: &QosOverrides,
    ) -> Result<(Self, Vec<(String, Side)>), String> {
        let (q, overridable) = StreamQos::of(names, p, overrides);
        let StreamQos {
            master: sq,
            target: tq,
            wrench: wq,
            status: stq,
            fixed: fq,
            present: pq,
        } = q;
        let pose = ("geometry_msgs", "PoseStamped");
        let pubs = loop_pubs(node, names, p, (tq, wq, stq))?;
        let io = GuidanceIo {
            pubs,
            master_sub: subscription(
                node,
                names,
                ("master_pose_topic", &p.master_pose_topic),
                pose,
                sq,
            )?,
            fixed_sub: subscription(
                node,
                names,
                ("fixed_pose_topic", &p.fixed_pose_topic),
                pose,
                fq,
            )?,
            present_sub: subscription(
                node,
                names,
                ("operator_present_topic", &p.operator_present_topic),
                ("std_msgs", "Bool"),
                pq,
            )?,
            clock_sub: subscription(
                node,
                names,
                ("use_sim_time", "/clock"),
                ("rosgraph_msgs", "Clock"),
                clock_qos(),
            )?,
            rates: Rates {
                loop_hz: p.loop_rate_hz,
                status_hz: p.status_rate_hz,
                diagnostics_s: p.diagnostics_period_s,
            },
            node: names.fully_qualified().trim_start_matches('/').to_string(),
            frame_id: p.frame_id.clone(),
            on_input: p.publish_on_input,
        };
        Ok((io, overridable))
    }

    /// Starts the subscriber tasks and the loop thread (which ends when
    /// `stop` is set).
    pub fn start(
        self,
        shared: Arc<NodeState>,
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
            clock_sub,
            node,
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
            tokio::spawn(follow_clock(clock_sub, shared.clone())),
        ];
        let spawned = std::thread::Builder::new()
            .name("pmf_guidance".into())
            .spawn(move || {
                let names = (frame_id.as_str(), node.as_str());
                guidance_loop(&shared, &pubs, rates, names, wake_rx.as_ref(), &stop)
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

/// The loop's publishers: target, wrench and status with their QoS (the
/// overrides applied), diagnostics, markers, the target's TF frame.
fn loop_pubs(
    node: &mut Node,
    names: &Names,
    p: &NodeParams,
    (tq, wq, stq): (QosProfile, QosProfile, QosProfile),
) -> Result<LoopPubs, String> {
    let lq = loop_reliable_qos();
    let pose = ("geometry_msgs", "PoseStamped");
    let target_frame = if p.target_frame_id.is_empty() {
        None
    } else {
        let tf = ("tf2_msgs", "TFMessage");
        Some(TargetFrame {
            publisher: publisher(
                node,
                names,
                ("target_frame_id", TF_TOPIC),
                tf,
                (tf_loop_qos(), Delivery::Lossy),
            )?,
            child: p.target_frame_id.clone(),
            every: p.target_frame_decimation.max(1) as u64,
            count: std::cell::Cell::new(0),
        })
    };
    Ok(LoopPubs {
        target: publisher(
            node,
            names,
            ("target_pose_topic", &p.target_pose_topic),
            pose,
            (tq, Delivery::Stream),
        )?,
        wrench: publisher(
            node,
            names,
            ("wrench_topic", &p.wrench_topic),
            ("geometry_msgs", "WrenchStamped"),
            (wq, Delivery::Stream),
        )?,
        status: publisher(
            node,
            names,
            ("status_topic", &p.status_topic),
            ("pmf_msgs", "GuidanceStatus"),
            (stq, Delivery::Lossy),
        )?,
        diagnostics: publisher(
            node,
            names,
            ("diagnostics", "/diagnostics"),
            ("diagnostic_msgs", "DiagnosticArray"),
            (lq.clone(), Delivery::Lossy),
        )?,
        markers: publisher(
            node,
            names,
            ("marker_topic", &p.marker_topic),
            ("visualization_msgs", "MarkerArray"),
            (lq, Delivery::Lossy),
        )?,
        target_frame,
    })
}

/// The QoS of each stream the overrides may change.
struct StreamQos {
    master: QosProfile,
    target: QosProfile,
    wrench: QosProfile,
    status: QosProfile,
    fixed: QosProfile,
    present: QosProfile,
}

impl StreamQos {
    /// The streams' QoS with `overrides` applied, and the `(topic, side)`
    /// of each.
    fn of(names: &Names, p: &NodeParams, overrides: &QosOverrides) -> (Self, Vec<(String, Side)>) {
        let mut overridable = Vec::new();
        let mut qos = |name: &str, side: Side, base: QosProfile| {
            let full = names.resolve(NameKind::Topic, name);
            let q = overrides.apply(&full, side, base);
            overridable.push((full, side));
            q
        };
        let q = StreamQos {
            master: qos(
                &p.master_pose_topic,
                Side::Subscription,
                stream_qos(p.sensor_data_qos),
            ),
            target: qos(&p.target_pose_topic, Side::Publisher, loop_stream_qos()),
            wrench: qos(&p.wrench_topic, Side::Publisher, loop_stream_qos()),
            status: qos(&p.status_topic, Side::Publisher, loop_reliable_qos()),
            fixed: qos(&p.fixed_pose_topic, Side::Subscription, reliable_qos()),
            present: qos(
                &p.operator_present_topic,
                Side::Subscription,
                reliable_qos(),
            ),
        };
        (q, overridable)
    }
}

/// QoS of `/clock` as rclcpp's time source reads it (best effort, depth 1:
/// it takes reliable and best-effort publishers).
fn clock_qos() -> QosProfile {
    stream_qos(true).history(ros2_client::qos::History::KeepLast { depth: 1 })
}

/// The `/clock` subscriber: the latest simulation time, for `use_sim_time`.
async fn follow_clock(sub: Subscription<wire::Clock>, shared: Arc<NodeState>) {
    let mut s = Box::pin(sub.async_stream());
    while let Some(r) = s.next().await {
        if let Ok((msg, _)) = r {
            let ns = Stamp::from(&msg.clock).nanos();
            shared
                .feed
                .sim_time_ns
                .store(ns, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

/// The master subscriber: stores the latest valid pose and its arrival in
/// the loop's slot, then wakes the loop; invalid ones are dropped and
/// counted (a warning at most once a second).
async fn store_master_poses(
    sub: Subscription<wire::PoseStamped>,
    shared: Arc<NodeState>,
    log: Arc<Logger>,
    wake: std::sync::mpsc::SyncSender<()>,
) {
    let mut s = Box::pin(sub.async_stream());
    let mut warned = Instant::now() - Duration::from_secs(10);
    while let Some(r) = s.next().await {
        let Ok((msg, _)) = r else { continue };
        if let Err(e) = store_master(&shared, &msg) {
            if warned.elapsed() > Duration::from_secs(1) {
                warned = Instant::now();
                log.warn(&format!("master pose dropped: {e}"));
            }
            continue;
        }
        // A full channel means the loop is awake already: it reads the
        // slot, which holds this sample.
        let _ = wake.try_send(());
    }
}

/// Stores a master pose message in the loop's slot: its sample number, or
/// why it was dropped (and counted).
pub fn store_master(shared: &NodeState, msg: &wire::PoseStamped) -> Result<u64, String> {
    let feed = &shared.feed;
    let frame = &feed.guided.load().master_frame_id;
    match master_from_wire(frame, msg) {
        Ok(pose) => Ok(feed.store_master(pose, Stamp::from(&msg.header.stamp))),
        Err(e) => {
            feed.drop_input();
            Err(e.to_string())
        }
    }
}

/// The clutch topic: stores whether the operator is present (logged when
/// it changes).
async fn follow_operator_present(
    sub: Subscription<wire::Bool>,
    shared: Arc<NodeState>,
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
pub fn set_operator_present(shared: &NodeState, present: bool) -> Option<String> {
    clutch_line(&shared.feed, present)
}

/// The fixed-object pose subscriber: each new pose re-solves the task.
async fn follow_fixed_poses(
    sub: Subscription<wire::PoseStamped>,
    shared: Arc<NodeState>,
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

/// Applies a fixed-object pose: re-solves the active task (before the
/// command that installs it), keeping the solution nearest to the current one, and swaps it in
/// unless the task changed meanwhile.
pub fn move_fixed_object(
    shared: &NodeState,
    msg: &wire::PoseStamped,
) -> Result<Option<String>, String> {
    let object = msg.header.frame_id.as_str();
    check_name("fixed_object_poses.header.frame_id", object).map_err(|e| {
        shared.feed.drop_input();
        format!("fixed object pose dropped: {e}")
    })?;
    let pose = pose_from_wire("fixed_object_poses.pose", &msg.pose).map_err(|e| {
        shared.feed.drop_input();
        format!("fixed object pose dropped: {e}")
    })?;
    let seen = shared.with(|st| {
        let a = st.session.active.as_ref()?;
        let previous = a.selected().map(|s| s.representative);
        Some((a.task.clone(), previous, st.session.generation))
    });
    let Some((task, previous, generation)) = seen else {
        return Ok(None);
    };
    let moved = with_object_pose(&task, previous, object, &pose).map_err(|e| match e {
        pmf::session::SessionError::UnknownObject { .. } => {
            shared.feed.drop_input();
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
    if !shared.with(move |st| st.session.install_if_current(generation, active, reason)) {
        return Ok(None);
    }
    Ok(Some(if count == 0 {
        format!("fixed object '{object}' moved: task now {status}; guidance stopped")
    } else {
        format!("fixed object '{object}' moved: task re-solved, {count} solution(s)")
    }))
}
