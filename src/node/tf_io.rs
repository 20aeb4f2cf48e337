//! TF in: the `/tf` and `/tf_static` subscribers feed a [`FrameTree`];
//! fixed objects mapped to frames (`fixed_object_frames`) are placed at the
//! frame's pose in the task frame (`frame_id`) and the task re-solved when
//! that pose changes; what cannot be found is reported in the status, the
//! diagnostics and the log. TF out (the target as a frame) is published by
//! the guidance loop ([`target_transform`]).

use super::bus::{Node, Subscription};
use futures::StreamExt;
use nalgebra::Isometry3;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::convert::{check_name, pose_from_wire, pose_to_wire};
use super::ros::{reliable_qos, subscription, Logger};
use super::rosargs::Names;
use super::{wire, NodeState, Shared};
use pmf::session::{moved_task, with_object_poses, SessionError};
use pmf::task::{Compiled, Task};

/// The TF topics.
pub const TF_TOPIC: &str = "/tf";
/// The static TF topic.
pub const TF_STATIC_TOPIC: &str = "/tf_static";

/// How often the mapped frames are checked without a TF message (a new
/// task, a changed mapping, a frame that went missing).
const RECHECK: Duration = Duration::from_millis(100);

/// QoS of `/tf` as tf2_ros uses it: reliable, volatile, depth 100.
pub fn tf_qos() -> QosProfile {
    reliable_qos().history(History::KeepLast { depth: 100 })
}

/// The loop's `/tf` writer: as [`tf_qos`], but a full send window drops
/// the frame instead of blocking the loop.
pub fn tf_loop_qos() -> QosProfile {
    tf_qos().reliability_reliable(WhenFull::Fail)
}

/// QoS of `/tf_static` as tf2_ros uses it: reliable, transient local (a
/// late subscriber still receives every static frame), depth 100.
pub fn tf_static_qos() -> QosProfile {
    tf_qos().durability(Durability::TransientLocal)
}

/// The two TF subscriptions.
pub struct TfIn {
    tf: Subscription<wire::TFMessage>,
    tf_static: Subscription<wire::TFMessage>,
}

impl TfIn {
    /// Subscribes to `/tf` and `/tf_static`.
    pub fn create(node: &mut Node, names: &Names) -> Result<Self, String> {
        let ty = ("tf2_msgs", "TFMessage");
        Ok(TfIn {
            tf: subscription(node, names, ("tf", TF_TOPIC), ty, tf_qos())?,
            tf_static: subscription(
                node,
                names,
                ("tf_static", TF_STATIC_TOPIC),
                ty,
                tf_static_qos(),
            )?,
        })
    }

    /// Follows both topics until they close: every message enters the
    /// tree, then the mapped fixed objects are placed (also every
    /// [`RECHECK`]).
    pub async fn follow(self, shared: Arc<NodeState>, log: Arc<Logger>) {
        let mut tf = Box::pin(self.tf.async_stream());
        let mut tf_static = Box::pin(self.tf_static.async_stream());
        let mut tick = tokio::time::interval(RECHECK);
        let mut warned = Instant::now() - Duration::from_secs(10);
        loop {
            let (msg, is_static) = tokio::select! {
                Some(r) = tf.next() => (r.ok().map(|(m, _)| m), false),
                Some(r) = tf_static.next() => (r.ok().map(|(m, _)| m), true),
                _ = tick.tick() => (None, false),
            };
            if let Some(m) = msg {
                let refused = insert_transforms(&shared, m, is_static);
                if let Some(e) = refused.filter(|_| warned.elapsed() > Duration::from_secs(1)) {
                    warned = Instant::now();
                    log.warn(&e);
                }
            }
            for (warn, line) in place_mapped_objects(&shared) {
                if warn {
                    log.warn(&line);
                } else {
                    log.info(&line);
                }
            }
        }
    }
}

/// Enters a TF message's transforms into the tree; a bad one is dropped and
/// counted: the first refusal's message. The transforms are checked before
/// they go to the state's owner, which only enters them.
pub fn insert_transforms(
    shared: &NodeState,
    msg: wire::TFMessage,
    is_static: bool,
) -> Option<String> {
    let topic = if is_static { TF_STATIC_TOPIC } else { TF_TOPIC };
    let field = move |i: usize| format!("{topic} transforms[{i}]");
    let checked: Vec<(wire::TransformStamped, Result<Isometry3<f64>, String>)> = msg
        .transforms
        .into_iter()
        .enumerate()
        .map(|(i, t)| {
            let field = field(i);
            let pose = check_name(&format!("{field}.header.frame_id"), &t.header.frame_id)
                .and_then(|_| check_name(&format!("{field}.child_frame_id"), &t.child_frame_id))
                .and_then(|_| pose_from_wire(&format!("{field}.transform"), &transform_pose(&t)))
                .map_err(|e| e.to_string());
            (t, pose)
        })
        .collect();
    shared.with(move |st| {
        let mut first = None;
        for (i, (t, pose)) in checked.into_iter().enumerate() {
            let entered = pose.and_then(|pose| {
                st.frames
                    .set(&t.header.frame_id, &t.child_frame_id, &pose, is_static)
                    .map_err(|e| format!("{}: {e}", field(i)))
            });
            if let Err(e) = entered {
                st.feed().drop_input();
                first.get_or_insert(format!("TF transform dropped: {e}"));
            }
        }
        first
    })
}

/// A transform as the pose it is (translation = position).
fn transform_pose(t: &wire::TransformStamped) -> wire::Pose {
    let v = &t.transform.translation;
    wire::Pose {
        position: wire::Point {
            x: v.x,
            y: v.y,
            z: v.z,
        },
        orientation: t.transform.rotation.clone(),
    }
}

/// The poses in `frame_id` of the fixed objects (`is_fixed`: a name is one
/// of the task's) that `Shared`'s mapping places on TF frames, and a
/// sentence for each that cannot be found.
pub fn mapped_poses(
    st: &Shared,
    is_fixed: impl Fn(&str) -> bool,
) -> (Vec<(String, Isometry3<f64>)>, Vec<String>) {
    let (mut poses, mut problems) = (Vec::new(), Vec::new());
    let task_frame = st.params.frame_id.as_str();
    for (object, frame) in &st.params.fixed_object_frames.0 {
        if !is_fixed(object) {
            continue;
        }
        match st.frames.lookup(task_frame, frame) {
            Ok(p) => poses.push((object.clone(), p)),
            Err(e) => problems.push(format!("fixed object '{object}' (TF frame '{frame}'): {e}")),
        }
    }
    (poses, problems)
}

/// A new task with its mapped fixed objects at their frames' poses
/// (recompiled when one moved), and the objects placed so (`'a', 'b'`;
/// empty when none).
pub fn placed_from_tf(
    shared: &NodeState,
    task: Task,
    compiled: Compiled,
) -> Result<(Task, Compiled, String), String> {
    // Nothing is mapped to TF (the loop's snapshot says so, lock-free): no
    // hand-off to the state's owner.
    if shared.feed.guided.load().tf_mapped == 0 {
        return Ok((task, compiled, String::new()));
    }
    let names: Vec<String> = task.fixed.iter().map(|o| o.name.clone()).collect();
    let poses = shared.with(move |st| mapped_poses(st, |o| names.iter().any(|n| n == o)).0);
    let moves: Vec<(&str, Isometry3<f64>)> = poses.iter().map(|(o, p)| (o.as_str(), *p)).collect();
    match moved_task(&task, &moves).map_err(|e| e.to_string())? {
        None => Ok((task, compiled, String::new())),
        Some(placed) => {
            let compiled = placed
                .compile("fixed object poses from TF")
                .map_err(|e| e.to_string())?;
            Ok((placed, compiled, quoted(&poses)))
        }
    }
}

/// `'a', 'b'`: the objects of `poses`.
fn quoted(poses: &[(String, Isometry3<f64>)]) -> String {
    poses
        .iter()
        .map(|(o, _)| format!("'{o}'"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Places the active task's mapped fixed objects at their frames' poses:
/// re-solves (outside the state's owner) when one moved, and records what cannot be
/// found. The log lines, `(is a warning, text)`.
pub fn place_mapped_objects(shared: &NodeState) -> Vec<(bool, String)> {
    let (mut lines, placing) = shared.with(mapped_objects_seen);
    let Some(Placing {
        task,
        previous,
        generation,
        poses,
    }) = placing
    else {
        return lines;
    };
    let moves: Vec<(&str, Isometry3<f64>)> = poses.iter().map(|(o, p)| (o.as_str(), *p)).collect();
    let names = quoted(&poses);
    match with_object_poses(&task, previous, &moves) {
        Ok(None) => {}
        Ok(Some(active)) => {
            let (status, count) = (active.report.status, active.report.solutions.len());
            let reason = format!("after TF moved {names} the task is {status}");
            if shared.with(move |st| st.session.install_if_current(generation, active, reason)) {
                lines.push(if count == 0 {
                    (true, format!("TF placed fixed object(s) {names}: task now {status}; guidance stopped"))
                } else {
                    (false, format!("TF placed fixed object(s) {names}: task re-solved, {count} solution(s)"))
                });
            }
        }
        Err(SessionError::UnknownObject { .. }) => {}
        Err(e) => lines.push((true, format!("TF placed fixed object(s) {names}: {e}"))),
    }
    lines
}

/// The active task with mapped fixed objects that TF places.
struct Placing {
    task: Task,
    /// The selected solution's representative, to stay near.
    previous: Option<Isometry3<f64>>,
    /// The session generation the poses were found for.
    generation: u64,
    /// The mapped objects' poses in the task frame.
    poses: Vec<(String, Isometry3<f64>)>,
}

/// The active task's mapped fixed objects, the owner's side of
/// [`place_mapped_objects`]: the log lines of what changed in what cannot
/// be found (recorded), and what to re-solve when some are placed.
fn mapped_objects_seen(st: &mut super::Owned<'_>) -> (Vec<(bool, String)>, Option<Placing>) {
    let mut lines = Vec::new();
    let (poses, problems, active) = match st.session.active.as_ref() {
        Some(a) => {
            let (poses, problems) = mapped_poses(st, |o| a.task.fixed.iter().any(|f| f.name == o));
            let previous = a.selected().map(|s| s.representative);
            (poses, problems, Some((a.task.clone(), previous)))
        }
        None => (Vec::new(), Vec::new(), None),
    };
    if problems != st.tf_problems {
        for p in problems.iter().filter(|p| !st.tf_problems.contains(p)) {
            lines.push((true, p.clone()));
        }
        if problems.is_empty() {
            lines.push((false, "TF: every mapped fixed object is placed".to_string()));
        }
        st.tf_problems = problems;
    }
    let placing = active
        .filter(|_| !poses.is_empty())
        .map(|(task, previous)| Placing {
            task,
            previous,
            generation: st.session.generation,
            poses,
        });
    (lines, placing)
}

/// The target as TF frame `child` of `frame_id`, stamped `stamp`.
pub fn target_transform(
    target: &Isometry3<f64>,
    frame_id: &str,
    child: &str,
    stamp: wire::Time,
) -> wire::TFMessage {
    let p = pose_to_wire(target);
    wire::TFMessage {
        transforms: vec![wire::TransformStamped {
            header: wire::Header {
                stamp,
                frame_id: frame_id.to_string(),
            },
            child_frame_id: child.to_string(),
            transform: wire::Transform {
                translation: wire::Vector3 {
                    x: p.position.x,
                    y: p.position.y,
                    z: p.position.z,
                },
                rotation: p.orientation,
            },
        }],
    }
}
