//! The later objects of a multi-object task while the first is guided:
//! each time the guided object's target moves, the objects positioned
//! after it are re-solved with it where the target puts it (as for a
//! moving fixed object), each on the solution nearest where it was, and
//! broadcast on `/tf` as frames `pmf/<object>` beside the guided one's
//! `pmf/<first object>` (the pose they were solved for), so both come in
//! one message.

use super::bus::{Delivery, Node, Publisher};
use nalgebra::Isometry3;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use super::ros::{publisher, Logger};
use super::rosargs::Names;
use super::status::now_stamp;
use super::tf_io::{target_transform, tf_qos, TF_TOPIC};
use super::{wire, NodeState};

/// The later objects are re-solved at most this often (when the target
/// moved).
const PERIOD: Duration = Duration::from_millis(50);

/// Frame prefix of the objects on `/tf`.
pub const FRAME_PREFIX: &str = "pmf/";

/// The `/tf` writer of the objects' frames.
pub struct DependentsOut {
    publisher: Publisher<wire::TFMessage>,
}

impl DependentsOut {
    /// A `/tf` writer.
    pub fn create(node: &mut Node, names: &Names) -> Result<Self, String> {
        let ty = ("tf2_msgs", "TFMessage");
        Ok(DependentsOut {
            publisher: publisher(
                node,
                names,
                ("tf (objects)", TF_TOPIC),
                ty,
                (tf_qos(), Delivery::Lossy),
            )?,
        })
    }

    /// Re-solves and broadcasts, at most every 50 ms (`PERIOD`), when the loop
    /// reports that a multi-object task's guided target moved.
    pub async fn follow(self, shared: Arc<NodeState>, log: Arc<Logger>) {
        let mut reports = shared.reports.subscribe();
        let mut pace = tokio::time::interval(PERIOD);
        pace.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut last_target: Option<Isometry3<f64>> = None;
        let mut last: HashMap<String, Isometry3<f64>> = HashMap::new();
        let mut failing = String::new();
        loop {
            if reports.changed().await.is_err() {
                return;
            }
            pace.tick().await;
            let report = *reports.borrow_and_update();
            let seen = shared.with(move |st| {
                let d = st.dependents.clone()?;
                let guided = st
                    .session
                    .active
                    .as_ref()
                    .is_some_and(|a| a.task.mobile.name == d.order[0]);
                let target = report
                    .filter(|r| r.generation == st.session.generation && guided)
                    .and_then(|r| r.mobile);
                Some((d, target, st.params.frame_id.clone()))
            });
            let Some((deps, target, frame)) = seen else {
                last_target = None;
                continue;
            };
            let Some(target) = target.filter(|t| Some(*t) != last_target) else {
                continue;
            };
            last_target = Some(target);
            let (poses, problem) = deps.place(&target, &last);
            match problem {
                Some(p) if p != failing => {
                    log.warn(&p);
                    failing = p;
                }
                None if !failing.is_empty() => {
                    log.info("multi-object task: every later object is placed again");
                    failing.clear();
                }
                _ => {}
            }
            let stamp = now_stamp(&shared.feed);
            let mut msg = wire::TFMessage::default();
            for (name, pose) in &poses {
                let child = format!("{FRAME_PREFIX}{name}");
                msg.transforms
                    .extend(target_transform(pose, &frame, &child, stamp.clone()).transforms);
                last.insert(name.clone(), *pose);
            }
            let _ = self.publisher.publish(msg);
        }
    }
}
