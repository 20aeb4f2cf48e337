//! The services: each handler is a plain function from request to response
//! (testable without DDS), and [`serve_requests`] is the one loop that
//! receives, handles, logs and replies for all of them.

use futures::StreamExt;
use nalgebra::Isometry3;
use std::sync::Arc;
use std::time::Duration;

use super::bus::Server;
use super::convert::{
    multi_from_wire, pose_to_wire, solution_to_wire, status_code, task_from_wire,
};
use super::ros::Logger;
use super::tf_io::placed_from_tf;
use super::{code, selection, wire, NodeState, Shared};
use pmf::guidance::map_master;
use pmf::multi::Following;
use pmf::session::{Active, Selection, SessionError};
use pmf::solution::Status;
use pmf::solver::SolveReport;
use pmf::task::{Compiled, Task};
use ros2_client::dds::Server as DdsServer;

/// Longest wait for a client's reply reader to be matched before its reply
/// is sent anyway (to every matched reader).
pub const REPLY_MATCH_WAIT: Duration = Duration::from_secs(1);

/// Receives requests on `server` until it closes, answers each with
/// `handle`, logs `line` of the request and its answer with how long
/// `handle` took, and logs failures to reply.
pub async fn serve_requests<Req, Resp>(
    server: Server<Req, Resp>,
    log: Arc<Logger>,
    name: &'static str,
    handle: impl Fn(&Req) -> Resp + Sync,
    line: impl Fn(&Req, &Resp) -> String + Sync,
) where
    Req: ros2_client::Message + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
{
    let answer = |req: &Req| {
        let t0 = std::time::Instant::now();
        let resp = handle(req);
        let took = t0.elapsed().as_secs_f64() * 1e6;
        log.info(&format!("{name}: {} (in {took:.1} µs)", line(req, &resp)));
        resp
    };
    match server {
        Server::Dds(server) => serve_dds(server, &log, name, answer).await,
        Server::Zenoh(server) => loop {
            // A Zenoh reply goes to the querier alone.
            match server.async_receive_request().await {
                Ok((id, req)) => {
                    if let Err(e) = server.send_response(id, answer(&req)) {
                        log.warn(&format!("{name}: response not sent: {e:?}"));
                    }
                }
                Err(ros2_client::ServiceError::NoReply) => break,
                Err(e) => log.warn(&format!("{name}: bad request: {e:?}")),
            }
        },
    }
}

/// [`serve_requests`] over DDS.
///
/// A Fast DDS client names its reply reader in the request (the related
/// sample identity carries the reader's GUID: rmw_fastrtps's convention).
/// Its reply goes to that reader alone, once the reader is matched (at
/// most [`REPLY_MATCH_WAIT`]): a reply sent to every client's reader fills
/// their histories, and a client that is slow to take (a busy CPU) lost its
/// own reply behind ten of others'. A reply to a reader not matched yet
/// would reach nobody, which is the race ROS 2's own servers have with a
/// new client.
async fn serve_dds<Req, Resp>(
    server: DdsServer<Req, Resp>,
    log: &Arc<Logger>,
    name: &'static str,
    answer: impl Fn(&Req) -> Resp + Sync,
) where
    Req: ros2_client::Message + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
{
    let server = Arc::new(server);
    let mut requests = Box::pin(server.receive_request_stream());
    while let Some(r) = requests.next().await {
        match r {
            Ok((id, req)) => {
                let resp = answer(&req);
                let reader = rustdds::GUID::from(id.writer_gid);
                if !reader.entity_id.kind().is_reader() {
                    send(&server, id, resp, None, log, name).await;
                } else if server.reply_reader_matched(reader) {
                    send(&server, id, resp, Some(reader), log, name).await;
                } else {
                    // A new client: wait for its reader beside the loop,
                    // so other clients' replies do not wait with it.
                    let (server, log) = (server.clone(), log.clone());
                    tokio::spawn(async move {
                        let matched = wait_for_reader(&server, reader).await;
                        if !matched {
                            log.warn(&format!(
                                "{name}: the client's reply reader is not matched after {REPLY_MATCH_WAIT:?}; replying to every reader"
                            ));
                        }
                        send(&server, id, resp, matched.then_some(reader), &log, name).await;
                    });
                }
            }
            Err(e) => log.warn(&format!("{name}: bad request: {e:?}")),
        }
    }
}

/// Sends `resp` to `reader` alone, or to every matched reply reader.
async fn send<Req, Resp>(
    server: &DdsServer<Req, Resp>,
    id: ros2_client::service::RmwRequestId,
    resp: Resp,
    reader: Option<rustdds::GUID>,
    log: &Logger,
    name: &str,
) where
    Req: ros2_client::Message + 'static,
    Resp: ros2_client::Message + 'static,
{
    if let Err(e) = server.async_send_response_to(id, resp, reader).await {
        log.warn(&format!("{name}: response not sent: {e:?}"));
    }
}

/// Waits up to [`REPLY_MATCH_WAIT`] for `reader` to be matched with the
/// reply writer: whether it is.
async fn wait_for_reader<Req, Resp>(server: &DdsServer<Req, Resp>, reader: rustdds::GUID) -> bool
where
    Req: ros2_client::Message + 'static,
    Resp: ros2_client::Message + 'static,
{
    let deadline = tokio::time::Instant::now() + REPLY_MATCH_WAIT;
    while !server.reply_reader_matched(reader) {
        if tokio::time::Instant::now() >= deadline {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    true
}

/// The response to a request that is malformed.
fn invalid_solve(message: String) -> wire::SolveResponse {
    wire::SolveResponse {
        code: code::INVALID_REQUEST,
        message,
        status: status_code(Status::Incompatible),
        ..Default::default()
    }
}

/// Most poses a `solve` reply spreads over its solutions (`samples` times
/// the number of solutions): 100 000 poses are 5.6 MB on the wire.
pub const MAX_SAMPLES: usize = 100_000;

/// Widest `sample_span` (m).
pub const MAX_SAMPLE_SPAN: f64 = 1e6;

/// Handles `solve`: every solution of the task, or why there is none; with
/// `samples`, that many poses spread over each solution.
pub fn handle_solve(req: &wire::SolveRequest) -> wire::SolveResponse {
    let samples = req.samples as usize;
    if samples > MAX_SAMPLES {
        return invalid_solve(format!(
            "samples: {samples} exceed the limit of {MAX_SAMPLES}"
        ));
    }
    if !(0.0..=MAX_SAMPLE_SPAN).contains(&req.sample_span) {
        return invalid_solve(format!(
            "sample_span: {} m is not in [0, {MAX_SAMPLE_SPAN}]",
            req.sample_span
        ));
    }
    if !req.task.mobile_objects.is_empty() {
        return solve_multi(req);
    }
    let (_, compiled) = match task_from_wire(&req.task) {
        Ok(x) => x,
        Err(e) => return invalid_solve(e.to_string()),
    };
    let report = match compiled.solve() {
        Ok(report) => report,
        Err(e) => {
            return wire::SolveResponse {
                code: code::INVALID_REQUEST,
                message: format!("task: {e}"),
                ..Default::default()
            }
        }
    };
    let count = report.solutions.len();
    if samples.saturating_mul(count) > MAX_SAMPLES {
        return invalid_solve(format!(
            "samples: {samples} for each of {count} solutions exceed the limit of {MAX_SAMPLES} in all"
        ));
    }
    let mut resp = solve_response(&compiled, &report);
    if samples > 0 {
        let span = if req.sample_span > 0.0 {
            req.sample_span
        } else {
            1.0
        };
        for (w, s) in resp.solutions.iter_mut().zip(&report.solutions) {
            w.samples = s.samples(samples, span).iter().map(pose_to_wire).collect();
        }
    }
    resp
}

/// `solve` for several mobile objects: the first object's report in the
/// usual fields, the order and the whole tree of choices flattened. OK
/// when at least one choice reaches the last object; otherwise
/// INCOMPATIBLE naming the first object left without solution.
fn solve_multi(req: &wire::SolveRequest) -> wire::SolveResponse {
    if req.samples > 0 {
        return invalid_solve("samples: not offered for several mobile objects (0)".into());
    }
    let multi = match multi_from_wire(&req.task) {
        Ok(m) => m,
        Err(e) => return invalid_solve(e.to_string()),
    };
    let (plan, tree) = match multi.solve() {
        Ok(x) => x,
        Err(e) => return invalid_solve(format!("task: {e}")),
    };
    let mut resp = solve_response(&tree.compiled, &tree.report);
    resp.order = plan.order.clone();
    flatten(&tree, -1, &mut resp.choices);
    let complete_paths = tree
        .paths()
        .iter()
        .filter(|p| p.len() == plan.order.len())
        .count();
    if complete_paths == 0 {
        let stuck = first_without_solution(&tree)
            .unwrap_or(&tree.object)
            .to_string();
        resp.code = code::INCOMPATIBLE;
        resp.message = format!(
            "{} objects ({}): no choice positions them all; '{stuck}' has no solution",
            plan.order.len(),
            plan.order.join(" → ")
        );
    } else {
        resp.code = code::OK;
        resp.message = format!(
            "{} objects ({}): {complete_paths} complete choice(s), {} object solutions in the tree",
            plan.order.len(),
            plan.order.join(" → "),
            resp.choices.len()
        );
    }
    resp
}

/// The tree below `level` as choices, each naming its parent's index.
fn flatten(level: &pmf::multi::Level, parent: i32, out: &mut Vec<wire::Choice>) {
    for (i, s) in level.report.solutions.iter().enumerate() {
        let me = out.len() as i32;
        out.push(wire::Choice {
            parent,
            object: level.object.clone(),
            index: i as u32,
            solution: solution_to_wire(s),
        });
        if let Some(next) = &level.next[i] {
            flatten(next, me, out);
        }
    }
}

/// The first object (depth first) with no solution under some choice.
fn first_without_solution(level: &pmf::multi::Level) -> Option<&str> {
    if level.report.solutions.is_empty() {
        return Some(&level.object);
    }
    level.next.iter().flatten().find_map(first_without_solution)
}

/// The `solve` response for a report: code, a readable message (naming
/// the conflicting constraints by id), every solution.
fn solve_response(compiled: &Compiled, report: &SolveReport) -> wire::SolveResponse {
    let code = match report.status {
        _ if !report.solutions.is_empty() => code::OK,
        Status::NotDecoupled => code::NOT_DECOUPLED,
        _ => code::INCOMPATIBLE,
    };
    let message = match code {
        code::OK => format!(
            "{}: {} solution(s), max DOF {}{}",
            report.status,
            report.solutions.len(),
            report.dof(),
            if report.complete {
                ""
            } else {
                "; some branches not decoupled"
            }
        ),
        code::INCOMPATIBLE => format!(
            "incompatible: conflicting constraints {}",
            report
                .conflicting
                .iter()
                .map(|&i| pmf::report::constraint_label(compiled, i))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => "not decoupled: the rewriting rules cannot separate rotation from translation"
            .to_string(),
    };
    wire::SolveResponse {
        code,
        message,
        status: status_code(report.status),
        complete: report.complete,
        dof: report.dof() as u32,
        solutions: report.solutions.iter().map(solution_to_wire).collect(),
        conflicting: report.conflicting.iter().map(|&i| i as u32).collect(),
        diagnoses: report
            .diagnoses
            .iter()
            .map(|d| {
                format!(
                    "{}: constraints {:?}: {}",
                    d.status, d.constraints, d.reason
                )
            })
            .collect(),
        ..Default::default()
    }
}

/// A `set_task` response with a code and message only.
fn set_task_error(code: u8, message: String, solution_count: u32) -> wire::SetTaskResponse {
    wire::SetTaskResponse {
        code,
        message,
        solution_count,
        ..Default::default()
    }
}

/// The current pose of the mobile object as the master places it, for
/// nearest-current selection: `None` before the first master sample.
pub(super) fn current_mobile_pose(shared: &NodeState) -> Option<Isometry3<f64>> {
    let gp = &shared.feed.guided.load().gp;
    let m = shared.feed.latest_master()?;
    Some(map_master(&m.pose, gp) * gp.tool_to_mobile)
}

/// Where nearest-current selection looks: the mobile object as the master
/// places it now, else the task's reference pose, else the identity.
pub(super) fn nearest_current(shared: &NodeState, compiled: &Compiled) -> Isometry3<f64> {
    current_mobile_pose(shared)
        .or(compiled.reference)
        .unwrap_or_else(Isometry3::identity)
}

/// Handles `set_task`: on success the task becomes active; an incompatible
/// or undecided task stops guidance (never half-replaces the previous one);
/// an invalid request leaves everything as it was.
pub fn handle_set_task(shared: &NodeState, req: &wire::SetTaskRequest) -> wire::SetTaskResponse {
    let (task, compiled, dependents) = match guided_task(&req.task) {
        Ok(x) => x,
        Err(e) => return set_task_error(code::INVALID_REQUEST, e, 0),
    };
    let (task, compiled, placed) = match placed_from_tf(shared, task, compiled) {
        Ok(x) => x,
        Err(e) => return set_task_error(code::INVALID_REQUEST, e, 0),
    };
    let chosen = match req.selection {
        selection::INDEX => Selection::Index(req.branch_index as usize),
        selection::NEAREST_REFERENCE => Selection::NearestReference,
        selection::NEAREST_CURRENT => Selection::Nearest(nearest_current(shared, &compiled)),
        s => {
            let message = format!("selection: unknown mode {s} (0..2)");
            return set_task_error(code::INVALID_REQUEST, message, 0);
        }
    };
    match Active::solve(task, compiled, chosen) {
        Ok(active) => {
            let later = dependents.as_ref().map(|d| d.order[1..].join(", "));
            // One command: the sequence learns it lost its task, the task
            // and its later objects are installed together.
            let (r, ()) = activate_with(shared, active, false, move |st, ok| {
                interrupt_sequence(st, "set_task was called");
                st.dependents = dependents.filter(|_| ok);
            });
            let r = with_placed(r, &placed);
            match later {
                Some(l) if r.code == code::OK => wire::SetTaskResponse {
                    message: format!("{}; the later objects ({l}) follow it on /tf", r.message),
                    ..r
                },
                _ => r,
            }
        }
        Err(SessionError::IndexOutOfRange { index, count }) => set_task_error(
            code::INVALID_REQUEST,
            format!("branch_index: {index} out of range ({count} solutions)"),
            count as u32,
        ),
        Err(SessionError::NoReference { count }) => set_task_error(
            code::INVALID_REQUEST,
            "selection: NEAREST_REFERENCE needs task.has_reference".into(),
            count as u32,
        ),
        Err(e) => set_task_error(code::INVALID_REQUEST, e.to_string(), 0),
    }
}

/// The response, saying which fixed objects TF placed (`placed`: their
/// names, empty when none).
fn with_placed(mut r: wire::SetTaskResponse, placed: &str) -> wire::SetTaskResponse {
    if !placed.is_empty() {
        r.message = format!("{}; fixed object(s) {placed} placed from TF", r.message);
    }
    r
}

/// The task `set_task` guides: a single-object task, or a multi-object
/// task's first object (its later ones to re-solve live).
fn guided_task(t: &wire::Task) -> Result<(Task, Compiled, Option<Following>), String> {
    if t.mobile_objects.is_empty() {
        let (task, compiled) = task_from_wire(t).map_err(|e| e.to_string())?;
        return Ok((task, compiled, None));
    }
    let multi = multi_from_wire(t).map_err(|e| e.to_string())?;
    let (following, task) = Following::new(multi).map_err(|e| format!("task: {e}"))?;
    let compiled = task
        .compile(&task.name)
        .map_err(|e| format!("task: mobile object '{}': {e}", following.order[0]))?;
    Ok((task, compiled, Some(following)))
}

/// A running sequence loses the task it guides on: it ends (ABORTED).
fn interrupt_sequence(st: &mut Shared, why: &str) {
    if let Some(run) = st.sequence.as_mut() {
        run.interrupted.get_or_insert_with(|| why.to_string());
    }
}

/// Makes `active` the session's task and says so.
pub(super) fn activate(shared: &NodeState, active: Active) -> wire::SetTaskResponse {
    activate_with(shared, active, false, |_, _| ()).0
}

/// [`activate`] in one command with `also` (told whether the task can be
/// guided), and what `also` returned; `joinable`: the operator asked for
/// it (a sequence step), the target joins it however far it is
/// (`Session::joinable`).
pub(super) fn activate_with<R: Send + 'static>(
    shared: &NodeState,
    active: Active,
    joinable: bool,
    also: impl FnOnce(&mut Shared, bool) -> R + Send + 'static,
) -> (wire::SetTaskResponse, R) {
    let sr = solve_response(&active.compiled, &active.report);
    let (r, reason) = match active.selected().map(solution_to_wire) {
        Some(solution) => {
            let r = wire::SetTaskResponse {
                code: code::OK,
                message: activation_message(&active),
                branch: active.solution as u32,
                solution_count: active.report.solutions.len() as u32,
                solution,
            };
            (r, String::new())
        }
        None => {
            let message = format!("guidance stopped: {}", sr.message);
            (set_task_error(sr.code, message, 0), sr.message)
        }
    };
    let ok = r.code == code::OK;
    let also = shared.with(move |st| {
        st.session.install(active, reason);
        if ok {
            st.session.joinable = joinable;
        }
        also(st, ok)
    });
    (r, also)
}

/// "task 'name' active on branch i of n (d DOF)".
fn activation_message(active: &Active) -> String {
    format!(
        "task '{}' active on branch {} of {} ({} DOF)",
        active.task.name,
        active.solution,
        active.report.solutions.len(),
        active.selected().map_or(0, |s| s.dof())
    )
}

/// Loads the `task_file` parameter's task and makes it active (nearest its
/// reference, or the identity): the log line.
pub fn load_task_file(shared: &NodeState, path: &str) -> Result<String, String> {
    let task = Task::load(std::path::Path::new(path)).map_err(|e| e.to_string())?;
    let compiled = task
        .compile(path)
        .map_err(|e| format!("task_file {path}: {e}"))?;
    let (task, compiled, placed) =
        placed_from_tf(shared, task, compiled).map_err(|e| format!("task_file {path}: {e}"))?;
    let chosen = Active::default_selection(&task, None);
    let active =
        Active::solve(task, compiled, chosen).map_err(|e| format!("task_file {path}: {e}"))?;
    let r = with_placed(activate(shared, active), &placed);
    if r.code == code::OK {
        Ok(format!("task_file {path}: {}", r.message))
    } else {
        Err(format!("task_file {path}: {}", r.message))
    }
}

/// Handles `clear_task`.
pub fn handle_clear(shared: &NodeState) -> wire::TriggerResponse {
    let had = shared.with(|st| {
        interrupt_sequence(st, "clear_task was called");
        st.dependents = None;
        st.session.clear("task cleared")
    });
    let message = if had {
        "task cleared"
    } else {
        "no task was active"
    };
    wire::TriggerResponse {
        success: true,
        message: message.into(),
    }
}

/// Handles `operator_present`: sets the clutch, as the topic does.
pub fn handle_operator_present(
    shared: &NodeState,
    req: &wire::SetBoolRequest,
) -> wire::SetBoolResponse {
    let message = super::guidance_io::set_operator_present(shared, req.data)
        .unwrap_or_else(|| "clutch unchanged".into());
    wire::SetBoolResponse {
        success: true,
        message,
    }
}

/// Handles `enable_guidance` (the caller mirrors it in the
/// `guidance_enabled` parameter).
pub fn handle_enable(shared: &NodeState, req: &wire::SetBoolRequest) -> wire::SetBoolResponse {
    let enabled = req.data;
    shared.with(move |st| st.params.guidance_enabled = enabled);
    wire::SetBoolResponse {
        success: true,
        message: format!("guidance {}", if req.data { "enabled" } else { "disabled" }),
    }
}
