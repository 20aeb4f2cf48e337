//! The `follow_sequence` action (`pmf_msgs/action/FollowSequence`) and the
//! `next_step` service: each step's task becomes the active one in turn
//! (solved against the fixed objects' current poses, nearest the operator's
//! pose), the loop's report drives the step's completion
//! ([`pmf::sequence::Dwell`]), feedback goes out at 10 Hz, and the result
//! lists the mobile object's pose at the end of each completed step.
//!
//! One goal at a time: a goal sent while one runs is rejected. Cancel
//! clears the task (zero wrench). `set_task` or `clear_task` during a goal
//! ends it (ABORTED).

use ros2_client::action::{ActionServerQosPolicies, AsyncActionServer, GoalEndStatus, GoalId};
use ros2_client::dds::ServiceMapping;
use ros2_client::ActionTypeName;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::bus::Node;
use super::convert::{pose_to_wire, task_from_wire};
use super::ros::{reliable_qos, service_name, Logger};
use super::rosargs::Names;
use super::services::{activate_with, nearest_current};
use super::tf_io::placed_from_tf;
use super::{code, wire, NodeState, SequenceRun};
use pmf::guidance::State;
use pmf::sequence::{Advance, Dwell, Sequence, SequenceError, Step};
use pmf::session::{Active, Selection};
use pmf::task::{PoseSpec, Task};

/// Result codes (as in the `.action` file).
pub mod result {
    /// Every step completed.
    pub const SUCCEEDED: u8 = 0;
    /// Canceled by the client.
    pub const CANCELED: u8 = 1;
    /// A step's task has no solution.
    pub const INCOMPATIBLE: u8 = 2;
    /// The goal is malformed.
    pub const INVALID: u8 = 3;
    /// The task was changed from outside.
    pub const ABORTED: u8 = 4;
}

/// The follower looks at each of the loop's reports (about 100 Hz); when
/// none comes for this long (no loop running), it looks all the same, so
/// that cancel and `next_step` still get through.
const QUIET: Duration = Duration::from_millis(100);
/// How often feedback is published.
const FEEDBACK_EVERY: Duration = Duration::from_millis(100);

type Server = AsyncActionServer<
    wire::FollowSequenceGoal,
    wire::FollowSequenceResult,
    wire::FollowSequenceFeedback,
>;

/// The goal being followed and its cancel flag, if any.
type Current = Arc<Mutex<Option<(GoalId, Arc<AtomicBool>)>>>;

/// The action server.
pub enum SequenceIo {
    /// Over DDS: ros2-client's action server.
    Dds(Arc<Server>),
    /// Over Zenoh: the goal protocol on the action's services and topics
    /// ([`super::sequence_zenoh`]).
    Zenoh(super::sequence_zenoh::ZenohActions),
}

impl SequenceIo {
    /// The action `~/follow_sequence`.
    pub fn create(node: &mut Node, names: &Names, mapping: ServiceMapping) -> Result<Self, String> {
        let name = service_name(names, "follow_sequence")?;
        let ty = ActionTypeName::new("pmf_msgs", "FollowSequence");
        let node = match node {
            Node::Dds(n) => n,
            Node::Zenoh(n) => {
                return super::sequence_zenoh::ZenohActions::create(n, &name, &ty)
                    .map(SequenceIo::Zenoh)
            }
        };
        let qos = ActionServerQosPolicies {
            goal_service: reliable_qos(),
            result_service: reliable_qos(),
            cancel_service: reliable_qos(),
            feedback_publisher: reliable_qos(),
            // rclpy's action clients read the status transient local.
            status_publisher: reliable_qos()
                .durability(ros2_client::qos::Durability::TransientLocal)
                .history(ros2_client::qos::History::KeepLast { depth: 1 }),
        };
        let server = node
            .create_action_server(mapping, &name, &ty, qos)
            .map_err(|e| format!("follow_sequence action: {e:?}"))?;
        Ok(SequenceIo::Dds(Arc::new(AsyncActionServer::new(server))))
    }

    /// The goal and cancel tasks.
    pub fn start(
        self,
        shared: Arc<NodeState>,
        log: Arc<Logger>,
    ) -> Vec<tokio::task::JoinHandle<()>> {
        let server = match self {
            SequenceIo::Dds(server) => server,
            SequenceIo::Zenoh(actions) => return vec![tokio::spawn(actions.serve(shared, log))],
        };
        let current: Current = Arc::new(Mutex::new(None));
        vec![
            tokio::spawn(receive_goals(
                server.clone(),
                shared,
                log.clone(),
                current.clone(),
            )),
            tokio::spawn(receive_cancels(server, log, current)),
        ]
    }
}

async fn receive_goals(
    server: Arc<Server>,
    shared: Arc<NodeState>,
    log: Arc<Logger>,
    current: Current,
) {
    loop {
        let handle = match server.receive_new_goal().await {
            Ok(h) => h,
            Err(e) => {
                log.warn(&format!("follow_sequence: bad goal request: {e:?}"));
                continue;
            }
        };
        let busy = current.lock().unwrap_or_else(|p| p.into_inner()).is_some();
        let Some(goal) = server.get_new_goal(handle.clone()).filter(|_| !busy) else {
            log.warn(
                "follow_sequence: goal rejected: a sequence is already running (cancel it first)",
            );
            let _ = server.reject_goal(handle).await;
            continue;
        };
        let accepted = match server.accept_goal(handle).await {
            Ok(a) => a,
            Err(e) => {
                log.warn(&format!("follow_sequence: goal not accepted: {e:?}"));
                continue;
            }
        };
        let Ok(executing) = server.start_executing_goal(accepted).await else {
            continue;
        };
        let cancel = Arc::new(AtomicBool::new(false));
        *current.lock().unwrap_or_else(|p| p.into_inner()) =
            Some((executing.goal_id(), cancel.clone()));
        let (server, shared, log, current) =
            (server.clone(), shared.clone(), log.clone(), current.clone());
        tokio::spawn(async move {
            let feedback = |fb| {
                let (server, handle) = (server.clone(), executing.clone());
                async move {
                    let _ = server.publish_feedback(handle, fb).await;
                }
            };
            let (status, result) = follow_to_end(feedback, &goal, &shared, &log, &cancel).await;
            *current.lock().unwrap_or_else(|p| p.into_inner()) = None;
            if let Err(e) = server.send_result_response(executing, status, result).await {
                log.warn(&format!("follow_sequence: result not sent: {e:?}"));
            }
        });
    }
}

fn result_name(code: u8) -> &'static str {
    match code {
        result::SUCCEEDED => "succeeded",
        result::CANCELED => "canceled",
        result::INCOMPATIBLE => "incompatible",
        result::INVALID => "invalid",
        _ => "aborted",
    }
}

async fn receive_cancels(server: Arc<Server>, log: Arc<Logger>, current: Current) {
    loop {
        let Ok(handle) = server.receive_cancel_request().await else {
            continue;
        };
        let running = current.lock().unwrap_or_else(|p| p.into_inner()).clone();
        let mut canceling = Vec::new();
        if let Some((id, flag)) = running {
            if handle.contains_goal(&id) {
                flag.store(true, Ordering::SeqCst);
                canceling.push(id);
                log.info("follow_sequence: cancel requested");
            }
        }
        let _ = server
            .respond_to_cancel_requests(&handle, canceling.into_iter())
            .await;
    }
}

/// The goal as a sequence: a file, or inline steps.
pub fn sequence_from_goal(goal: &wire::FollowSequenceGoal) -> Result<Sequence, String> {
    if !goal.sequence_file.is_empty() {
        if !goal.steps.is_empty() {
            return Err("sequence_file and steps: give one of them".into());
        }
        return Sequence::load(std::path::Path::new(&goal.sequence_file))
            .map_err(|e| format!("sequence_file: {e}"));
    }
    let mut steps = Vec::with_capacity(goal.steps.len());
    for (i, s) in goal.steps.iter().enumerate() {
        let (task, _) = task_from_wire(&s.task).map_err(|e| format!("steps[{i}].{e}"))?;
        let advance = match s.advance {
            0 => Advance::Dwell,
            1 => Advance::Manual,
            a => {
                return Err(format!(
                    "steps[{i}].advance: unknown mode {a} (0 dwell, 1 manual)"
                ))
            }
        };
        steps.push(Step {
            task,
            advance,
            tolerance_m: s.tolerance_m,
            tolerance_rad: s.tolerance_rad,
            dwell_s: s.dwell_s,
        });
    }
    let seq = Sequence {
        name: String::new(),
        description: String::new(),
        steps,
    };
    seq.check().map_err(|e: SequenceError| e.to_string())?;
    Ok(seq)
}

/// Makes step `k` the active task: its task with the fixed objects where
/// they were last seen in this sequence (`carried`), placed from TF where
/// mapped, solved nearest the operator's pose, installed with the
/// sequence's run in one command; or why the step cannot be guided.
fn activate_step(
    shared: &NodeState,
    k: usize,
    step: &Step,
    carried: &HashMap<String, PoseSpec>,
) -> Result<(), (u8, String)> {
    let mut task: Task = step.task.clone();
    for o in task.fixed.iter_mut() {
        if let Some(p) = carried.get(&o.name) {
            o.pose = *p;
        }
    }
    let label = format!("steps[{k}] ('{}')", task.name);
    let invalid = |e: String| (result::INVALID, format!("{label}: {e}"));
    let compiled = task.compile(&label).map_err(|e| invalid(e.to_string()))?;
    let (task, compiled, _) = placed_from_tf(shared, task, compiled).map_err(invalid)?;
    let near = nearest_current(shared, &compiled);
    let active = Active::solve(task, compiled, Selection::Nearest(near))
        .map_err(|e| invalid(e.to_string()))?;
    let run = SequenceRun {
        step: k,
        advance: step.advance,
        next_requested: false,
        interrupted: None,
    };
    let (r, ()) = activate_with(shared, active, true, move |st, ok| {
        if ok {
            st.dependents = None;
            st.sequence = Some(run);
        }
    });
    if r.code != code::OK {
        return Err((result::INCOMPATIBLE, format!("{label}: {}", r.message)));
    }
    Ok(())
}

/// What one look at the shared state found.
enum Seen {
    /// Keep going: the step's DOF and, when the loop guided on the active
    /// task, its report.
    Running(u32, Option<super::LoopReport>, bool),
    /// The goal ends.
    Ends(u8, String),
}

fn look(
    shared: &NodeState,
    k: usize,
    carried: &mut HashMap<String, PoseSpec>,
    report: Option<super::LoopReport>,
) -> Seen {
    let seen = shared.with(move |st| {
        if let Some(why) = st.sequence.as_ref().and_then(|r| r.interrupted.clone()) {
            return Err((result::ABORTED, format!("steps[{k}]: {why}")));
        }
        let Some(active) = st.session.active.as_ref() else {
            return Err((result::ABORTED, format!("steps[{k}]: the task was cleared")));
        };
        if active.report.solutions.is_empty() {
            let why = &st.session.inactive_reason;
            return Err((
                result::INCOMPATIBLE,
                format!("steps[{k}] ('{}'): {why}", active.task.name),
            ));
        }
        let fixed: Vec<(String, PoseSpec)> = active
            .task
            .fixed
            .iter()
            .map(|o| (o.name.clone(), o.pose))
            .collect();
        let dof = active.selected().map_or(0, |s| s.dof() as u32);
        let generation = st.session.generation;
        let report = report.filter(|r| r.generation == generation);
        // Written only when there is a request to take (a write swaps in
        // the loop's snapshot).
        let next = st.sequence.as_ref().is_some_and(|r| r.next_requested)
            && st
                .sequence
                .as_mut()
                .is_some_and(|r| std::mem::take(&mut r.next_requested));
        Ok((dof, report, next, fixed))
    });
    match seen {
        Ok((dof, report, next, fixed)) => {
            carried.extend(fixed);
            Seen::Running(dof, report, next)
        }
        Err((code, message)) => Seen::Ends(code, message),
    }
}

/// [`follow`], then no sequence runs any more, and the end is logged: the
/// end status and result (over DDS and Zenoh alike).
pub(super) async fn follow_to_end<F: std::future::Future<Output = ()>>(
    feedback: impl Fn(wire::FollowSequenceFeedback) -> F,
    goal: &wire::FollowSequenceGoal,
    shared: &NodeState,
    log: &Logger,
    cancel: &AtomicBool,
) -> (GoalEndStatus, wire::FollowSequenceResult) {
    let (status, result) = follow(feedback, goal, shared, log, cancel).await;
    shared.with(|st| st.sequence = None);
    log.info(&format!(
        "follow_sequence: {} after {} step(s): {}",
        result_name(result.code),
        result.steps_completed,
        result.message
    ));
    (status, result)
}

/// Guides through every step, sending `feedback` on the way: the end
/// status and result.
async fn follow<F: std::future::Future<Output = ()>>(
    feedback: impl Fn(wire::FollowSequenceFeedback) -> F,
    goal: &wire::FollowSequenceGoal,
    shared: &NodeState,
    log: &Logger,
    cancel: &AtomicBool,
) -> (GoalEndStatus, wire::FollowSequenceResult) {
    let mut out = wire::FollowSequenceResult::default();
    let end = |mut out: wire::FollowSequenceResult, code: u8, message: String| {
        out.code = code;
        out.message = message;
        let status = match code {
            result::SUCCEEDED => GoalEndStatus::Succeeded,
            result::CANCELED => GoalEndStatus::Canceled,
            _ => GoalEndStatus::Aborted,
        };
        (status, out)
    };
    let seq = match sequence_from_goal(goal) {
        Ok(s) => s,
        Err(e) => return end(out, result::INVALID, e),
    };
    let n = seq.steps.len();
    log.info(&format!("follow_sequence: '{}', {n} step(s)", seq.name));
    let mut carried = HashMap::new();
    for (k, step) in seq.steps.iter().enumerate() {
        if let Err((code, message)) = activate_step(shared, k, step, &carried) {
            shared.with(|st| st.sequence = None);
            return end(out, code, message);
        }
        log.info(&format!(
            "follow_sequence: step {k} of {n}: '{}'",
            step.task.name
        ));
        let mut dwell = Dwell::default();
        let mut last = Instant::now();
        let mut fed = Instant::now() - FEEDBACK_EVERY;
        let mut reports = shared.reports.subscribe();
        loop {
            let _ = tokio::time::timeout(QUIET, reports.changed()).await;
            let report = *reports.borrow_and_update();
            if cancel.load(Ordering::SeqCst) {
                shared.with(|st| st.session.clear("follow_sequence canceled"));
                return end(out, result::CANCELED, format!("canceled during steps[{k}]"));
            }
            let (dof, report, next) = match look(shared, k, &mut carried, report) {
                Seen::Running(dof, report, next) => (dof, report, next),
                Seen::Ends(code, message) => return end(out, code, message),
            };
            let now = Instant::now();
            let dt = now.duration_since(last).as_secs_f64();
            last = now;
            let guiding = report.filter(|r| r.state == State::Guiding);
            let done = dwell.observe(step, guiding.map(|r| (r.distance, r.angle)), next, dt);
            if now.duration_since(fed) >= FEEDBACK_EVERY || done {
                fed = now;
                feedback(feedback_of(k, n, dof, report, dwell.held)).await;
            }
            if done {
                let reached = report.and_then(|r| r.mobile);
                out.reached
                    .push(reached.map(|p| pose_to_wire(&p)).unwrap_or_default());
                out.steps_completed += 1;
                break;
            }
        }
    }
    shared.with(|st| st.sequence = None);
    end(
        out,
        result::SUCCEEDED,
        format!("'{}': {n} step(s) completed", seq.name),
    )
}

/// The feedback of step `k` of `n` (its DOF) as the loop last reported it.
fn feedback_of(
    k: usize,
    n: usize,
    dof: u32,
    report: Option<super::LoopReport>,
    dwell: f64,
) -> wire::FollowSequenceFeedback {
    wire::FollowSequenceFeedback {
        step: k as u32,
        step_count: n as u32,
        dof,
        distance: report.map_or(f64::NAN, |r| r.distance),
        angle: report.map_or(f64::NAN, |r| r.angle),
        dwell,
        state: report.map_or(State::Idle.code(), |r| r.state.code()),
        state_text: report.map_or("no guidance yet", |r| r.state.text()).into(),
    }
}

/// Handles `next_step`: completes a manual step.
pub fn handle_next_step(shared: &NodeState) -> wire::TriggerResponse {
    let (success, message) = shared.with(|st| match st.sequence.as_ref() {
        None => (false, "no sequence is running".to_string()),
        Some(run) if run.advance == Advance::Dwell => (
            false,
            format!(
                "steps[{}] completes by dwell (held within its tolerances for dwell_s); next_step completes manual steps only",
                run.step
            ),
        ),
        Some(run) => {
            let step = run.step;
            if let Some(run) = st.sequence.as_mut() {
                run.next_requested = true;
            }
            (true, format!("steps[{step}] completed on request"))
        }
    });
    wire::TriggerResponse { success, message }
}
