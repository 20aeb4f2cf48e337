//! The `follow_sequence` action over Zenoh. ros2-client's Zenoh action
//! server gives the action's three services and two topics; this keeps the
//! goal protocol of `action_msgs` on them: a goal is accepted (status
//! EXECUTING) unless one runs, `get_result` is answered when its goal ends
//! (at once for a goal that ended, UNKNOWN for one never seen), cancel
//! marks the running goal, and every change republishes the status list.
//! The steps are followed by the same code as over DDS
//! ([`super::sequence_io::follow_to_end`]).

use ros2_client::action::GoalEndStatus;
use ros2_client::action_msgs::{CancelGoalResponseEnum, GoalInfo, GoalStatus, GoalStatusEnum};
use ros2_client::builtin_interfaces::Time;
use ros2_client::zenoh as zn;
use ros2_client::{ActionTypeName, Name, RmwRequestId};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use super::bus::Logger;
use super::sequence_io::follow_to_end;
use super::{wire, NodeState};

type Server = zn::ActionServer<
    wire::FollowSequenceGoal,
    wire::FollowSequenceResult,
    wire::FollowSequenceFeedback,
>;

/// How often the action's requests are looked for.
const POLL: Duration = Duration::from_millis(2);
/// Ended goals whose result a late `get_result` still gets.
const KEPT_RESULTS: usize = 16;

/// The action server and the goals it knows.
pub struct ZenohActions {
    server: Arc<Server>,
}

/// A goal: its info, state, result once ended, and cancel flag.
struct Goal {
    info: GoalInfo,
    status: GoalStatusEnum,
    result: Option<wire::FollowSequenceResult>,
    cancel: Arc<AtomicBool>,
}

impl ZenohActions {
    /// The action `name` of type `ty` on `node`.
    pub fn create(node: &zn::Node, name: &Name, ty: &ActionTypeName) -> Result<Self, String> {
        node.create_action_server(name, ty)
            .map(|server| ZenohActions {
                server: Arc::new(server),
            })
            .map_err(|e| format!("follow_sequence action: {e:?}"))
    }

    /// Serves goals, result requests and cancels until the task is
    /// aborted.
    pub async fn serve(self, shared: Arc<NodeState>, log: Arc<Logger>) {
        let server = self.server;
        let mut goals: VecDeque<Goal> = VecDeque::new();
        let mut waiting: Vec<(RmwRequestId, zn::GoalId)> = Vec::new();
        let (ended_tx, mut ended) = tokio::sync::mpsc::unbounded_channel();
        let mut tick = tokio::time::interval(POLL);
        loop {
            tick.tick().await;
            let mut changed = false;
            while let Some((id, goal_id, goal)) = server.try_receive_goal() {
                let busy = goals.iter().any(|g| g.result.is_none());
                if busy {
                    log.warn("follow_sequence: goal rejected: a sequence is already running (cancel it first)");
                    let _ = server.respond_goal(id, false);
                    continue;
                }
                let cancel = Arc::new(AtomicBool::new(false));
                let info = GoalInfo {
                    goal_id,
                    stamp: Time::now(),
                };
                if server.respond_goal(id, true).is_err() {
                    continue;
                }
                goals.push_back(Goal {
                    info,
                    status: GoalStatusEnum::Executing,
                    result: None,
                    cancel: cancel.clone(),
                });
                changed = true;
                let (server, shared, log, ended) = (
                    server.clone(),
                    shared.clone(),
                    log.clone(),
                    ended_tx.clone(),
                );
                tokio::spawn(async move {
                    let feedback = |fb| {
                        let _ = server.publish_feedback(goal_id, fb);
                        std::future::ready(())
                    };
                    let (status, result) =
                        follow_to_end(feedback, &goal, &shared, &log, &cancel).await;
                    let _ = ended.send((goal_id, status, result));
                });
            }
            while let Ok((goal_id, status, result)) = ended.try_recv() {
                if let Some(g) = goals.iter_mut().find(|g| g.info.goal_id == goal_id) {
                    g.status = match status {
                        GoalEndStatus::Succeeded => GoalStatusEnum::Succeeded,
                        GoalEndStatus::Canceled => GoalStatusEnum::Canceled,
                        GoalEndStatus::Aborted => GoalStatusEnum::Aborted,
                    };
                    g.result = Some(result);
                    changed = true;
                }
            }
            while let Some((id, goal_id)) = server.try_receive_cancel() {
                cancel(&server, &goals, id, goal_id, &log);
            }
            while let Some(request) = server.try_receive_result_request() {
                waiting.push(request);
            }
            waiting.retain(|(id, goal_id)| {
                match goals.iter().find(|g| g.info.goal_id == *goal_id) {
                    Some(Goal {
                        result: Some(r),
                        status,
                        ..
                    }) => {
                        let _ = server.respond_result(*id, *status as i8, r.clone());
                        false
                    }
                    Some(_) => true,
                    None => {
                        let _ = server.respond_result(
                            *id,
                            GoalStatusEnum::Unknown as i8,
                            wire::FollowSequenceResult::default(),
                        );
                        false
                    }
                }
            });
            while goals.len() > KEPT_RESULTS && goals.front().is_some_and(|g| g.result.is_some()) {
                goals.pop_front();
            }
            if changed {
                let list = goals
                    .iter()
                    .map(|g| GoalStatus {
                        goal_info: g.info.clone(),
                        status: g.status,
                    })
                    .collect();
                let _ = server.publish_status(list);
            }
        }
    }
}

/// Answers a cancel request for `goal_id` (zero: every goal): the running
/// goal, if it is meant, is marked and listed as canceling (it ends
/// CANCELED at its next look at the loop's report).
fn cancel(
    server: &Server,
    goals: &VecDeque<Goal>,
    id: RmwRequestId,
    goal_id: zn::GoalId,
    log: &Logger,
) {
    let all = goal_id == zn::GoalId::ZERO;
    let running = goals
        .iter()
        .find(|g| g.result.is_none() && (all || g.info.goal_id == goal_id));
    let (code, canceling) = match running {
        Some(g) => {
            g.cancel.store(true, Ordering::SeqCst);
            log.info("follow_sequence: cancel requested");
            (CancelGoalResponseEnum::None, vec![g.info.clone()])
        }
        None if goals.iter().any(|g| g.info.goal_id == goal_id) => {
            (CancelGoalResponseEnum::GoalTerminated, vec![])
        }
        None => (CancelGoalResponseEnum::UnknownGoal, vec![]),
    };
    let _ = server.respond_cancel(id, code, canceling);
}
