//! The ROS 2 node (ros2-client + tokio): a thin adapter around the core.
//! Services convert wire requests with [`convert`], call the solver and
//! convert back; subscribers store the latest message; the guidance loop
//! (see [`crate::guidance`]) runs on its own thread.
//!
//! Every request is answered: bad content gets a non-OK code and a message
//! naming the field, and the node keeps serving.

pub mod convert;
pub mod markers;
pub mod params;
pub mod wire;

use futures::StreamExt;
use nalgebra::Isometry3;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::ros2::LogLevel;
use ros2_client::{
    rosout, Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue,
    QosProfile, ServiceMapping, ServiceTypeName,
};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::solution::Status;
use crate::solver::{solve_with, SolveOptions, SolveReport};
use crate::task::{Compiled, Task};
use convert::{pose_from_wire, solution_to_wire, status_code, task_from_wire};
use params::Values;

/// Response codes of `solve` and `set_task` (as in the `.srv` files).
pub mod code {
    /// Solved.
    pub const OK: u8 = 0;
    /// The request is malformed; the message names the field.
    pub const INVALID_REQUEST: u8 = 1;
    /// No pose satisfies the constraints.
    pub const INCOMPATIBLE: u8 = 2;
    /// The solver could not decide.
    pub const NOT_DECOUPLED: u8 = 3;
    /// A bug: the message says what happened.
    pub const INTERNAL_ERROR: u8 = 4;
}

/// The active task for guidance.
#[derive(Debug, Clone)]
pub struct Active {
    /// Task as given (kept for re-solving when fixed objects move).
    pub task: Task,
    /// Compiled problem.
    pub compiled: Compiled,
    /// The solve.
    pub report: SolveReport,
    /// Chosen solution (branch) index; meaningless when there is none.
    pub branch: usize,
    /// Bumped on every change, so the loop can reset its warm start.
    pub generation: u64,
}

/// State shared between services, subscribers and the loop.
#[derive(Debug)]
pub struct Shared {
    /// Active task.
    pub active: Option<Active>,
    /// Why guidance is not active (for the status), if it was stopped.
    pub inactive_reason: String,
    /// Guidance enabled.
    pub guidance_enabled: bool,
    /// Latest master pose (master base frame), its arrival and its stamp.
    pub master: Option<(Isometry3<f64>, Instant, wire::Time)>,
    /// Master messages dropped as invalid.
    pub dropped_inputs: u64,
    /// Parameter values.
    pub params: Values,
    /// Generation counter.
    pub generation: u64,
}

impl Shared {
    fn new(params: Values) -> Self {
        let guidance_enabled = params::bool_of(&params, "guidance_enabled");
        Shared {
            active: None,
            inactive_reason: "no task".into(),
            guidance_enabled,
            master: None,
            dropped_inputs: 0,
            params,
            generation: 0,
        }
    }
}

/// Locks, recovering from a poisoned lock (a panic elsewhere must not stop
/// the node from serving).
pub fn lock(s: &Mutex<Shared>) -> std::sync::MutexGuard<'_, Shared> {
    s.lock().unwrap_or_else(|p| p.into_inner())
}

/// Solves a wire task: the response of `solve`, and the compiled task and
/// report when it converted.
pub fn handle_solve(
    req: &wire::SolveRequest,
) -> (wire::SolveResponse, Option<(Task, Compiled, SolveReport)>) {
    let (task, compiled) = match task_from_wire(&req.task) {
        Ok(x) => x,
        Err(e) => {
            return (
                wire::SolveResponse {
                    code: code::INVALID_REQUEST,
                    message: e.to_string(),
                    status: status_code(Status::Incompatible),
                    ..Default::default()
                },
                None,
            )
        }
    };
    let report = match solve_with(
        &compiled.problem,
        &SolveOptions {
            reference: compiled.reference,
        },
    ) {
        Ok(r) => r,
        Err(e) => {
            return (
                wire::SolveResponse {
                    code: code::INVALID_REQUEST,
                    message: format!("task: {e}"),
                    ..Default::default()
                },
                None,
            )
        }
    };
    let code = match report.status {
        _ if !report.solutions.is_empty() => code::OK,
        Status::NotDecoupled => code::NOT_DECOUPLED,
        _ => code::INCOMPATIBLE,
    };
    let describe = |i: &usize| {
        let c = &compiled.problem.constraints[*i];
        format!(
            "#{i} {} {}–{}",
            c.relation, compiled.mobile_ids[c.mobile], compiled.fixed_ids[c.fixed]
        )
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
                .map(describe)
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => "not decoupled: the rewriting rules cannot separate rotation from translation"
            .to_string(),
    };
    let resp = wire::SolveResponse {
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
    };
    (resp, Some((task, compiled, report)))
}

/// Selection modes of `set_task`.
pub mod selection {
    /// Nearest to the current master pose (or the reference if none yet).
    pub const NEAREST_CURRENT: u8 = 0;
    /// Nearest to the task's reference pose.
    pub const NEAREST_REFERENCE: u8 = 1;
    /// By index.
    pub const INDEX: u8 = 2;
}

/// Index of the solution nearest to `x` (translation in metres plus
/// rotation in radians of the projection).
pub fn nearest_branch(report: &SolveReport, x: &Isometry3<f64>) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (i, s) in report.solutions.iter().enumerate() {
        let y = s
            .project(x, None)
            .map(|(_, y)| y)
            .unwrap_or(s.representative);
        let d =
            (y.translation.vector - x.translation.vector).norm() + y.rotation.angle_to(&x.rotation);
        if d < best.0 {
            best = (d, i);
        }
    }
    best.1
}

/// Handles `set_task`: on success the task becomes active; an incompatible
/// or undecided task stops guidance (never half-replaces the previous one);
/// an invalid request leaves everything as it was.
pub fn handle_set_task(
    shared: &Mutex<Shared>,
    req: &wire::SetTaskRequest,
) -> wire::SetTaskResponse {
    let (sr, solved) = handle_solve(&wire::SolveRequest {
        task: req.task.clone(),
    });
    let Some((task, compiled, report)) = solved else {
        return wire::SetTaskResponse {
            code: sr.code,
            message: sr.message,
            ..Default::default()
        };
    };
    let mut st = lock(shared);
    st.generation += 1;
    let generation = st.generation;
    if report.solutions.is_empty() {
        st.inactive_reason = sr.message.clone();
        st.active = Some(Active {
            task,
            compiled,
            report,
            branch: 0,
            generation,
        });
        return wire::SetTaskResponse {
            code: sr.code,
            message: format!("guidance stopped: {}", sr.message),
            ..Default::default()
        };
    }
    let n = report.solutions.len();
    let branch = match req.selection {
        selection::INDEX => {
            if req.branch_index as usize >= n {
                st.generation -= 1;
                return wire::SetTaskResponse {
                    code: code::INVALID_REQUEST,
                    message: format!(
                        "branch_index: {} out of range ({n} solutions)",
                        req.branch_index
                    ),
                    solution_count: n as u32,
                    ..Default::default()
                };
            }
            req.branch_index as usize
        }
        selection::NEAREST_REFERENCE => match compiled.reference {
            Some(r) => nearest_branch(&report, &r),
            None => {
                st.generation -= 1;
                return wire::SetTaskResponse {
                    code: code::INVALID_REQUEST,
                    message: "selection: NEAREST_REFERENCE needs task.has_reference".into(),
                    solution_count: n as u32,
                    ..Default::default()
                };
            }
        },
        selection::NEAREST_CURRENT => {
            let gp = guidance_params(&st.params);
            let x = st
                .master
                .as_ref()
                .map(|m| crate::guidance::map_master(&m.0, &gp) * gp.tool_to_mobile)
                .or(compiled.reference)
                .unwrap_or_else(Isometry3::identity);
            nearest_branch(&report, &x)
        }
        s => {
            st.generation -= 1;
            return wire::SetTaskResponse {
                code: code::INVALID_REQUEST,
                message: format!("selection: unknown mode {s} (0..2)"),
                ..Default::default()
            };
        }
    };
    let solution = solution_to_wire(&report.solutions[branch]);
    let name = task.name.clone();
    st.active = Some(Active {
        task,
        compiled,
        report,
        branch,
        generation,
    });
    st.inactive_reason.clear();
    wire::SetTaskResponse {
        code: code::OK,
        message: format!(
            "task '{name}' active on branch {branch} of {n} ({} DOF)",
            solution.dof
        ),
        branch: branch as u32,
        solution_count: n as u32,
        solution,
    }
}

/// The guidance parameters from the node's parameter values.
pub fn guidance_params(v: &Values) -> crate::guidance::GuidanceParams {
    crate::guidance::GuidanceParams {
        stiffness_linear: params::f64_of(v, "stiffness_linear"),
        stiffness_angular: params::f64_of(v, "stiffness_angular"),
        damping_linear: params::f64_of(v, "damping_linear"),
        damping_angular: params::f64_of(v, "damping_angular"),
        max_force: params::f64_of(v, "max_force"),
        max_torque: params::f64_of(v, "max_torque"),
        master_timeout: params::f64_of(v, "master_timeout_s"),
        watchdog_ramp: params::f64_of(v, "watchdog_ramp_s"),
        master_to_task: params::pose_of(v, "master_to_task"),
        motion_scale: params::f64_of(v, "motion_scale"),
        tool_to_mobile: params::pose_of(v, "tool_to_mobile"),
    }
}

/// Reads `ROS_DOMAIN_ID` (default 0).
pub fn domain_id() -> Result<u16, String> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if !v.trim().is_empty() => v
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| format!("ROS_DOMAIN_ID='{v}' is not a domain id in 0..=232")),
        _ => Ok(0),
    }
}

/// True when `ROS_AUTOMATIC_DISCOVERY_RANGE` asks for loopback only.
pub fn localhost_only() -> bool {
    matches!(
        std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref(),
        Ok("LOCALHOST") | Ok("OFF")
    )
}

fn reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Reliable QoS for what the guidance loop publishes (status, diagnostics,
/// markers): a full send window drops the sample instead of blocking the
/// loop.
pub fn loop_reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS of the high-rate streams.
pub fn stream_qos(sensor_data: bool) -> QosProfile {
    if sensor_data {
        QosProfile::publisher_default()
            .reliability_best_effort()
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: 5 })
    } else {
        QosProfile::publisher_default()
            .reliability_reliable(WhenFull::DEFAULT)
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: 100 })
    }
}

/// A topic name from a parameter: relative names resolve in the root
/// namespace (the node's).
pub fn topic_name(name: &str) -> Result<Name, String> {
    let full = if name.starts_with('/') {
        name.to_string()
    } else {
        format!("/{name}")
    };
    Name::parse(&full).map_err(|e| format!("topic name '{name}': {e:?}"))
}

/// The topic named by parameter `key` (see [`topic_name`]).
pub fn topic_from_param(
    node: &mut Node,
    values: &Values,
    key: &str,
    package: &str,
    type_name: &str,
    qos: &QosProfile,
) -> Result<rustdds::Topic, String> {
    let name = params::str_of(values, key);
    node.create_topic(
        &topic_name(&name)?,
        MessageTypeName::new(package, type_name),
        qos,
    )
    .map_err(|e| format!("{key} '{name}': {e:?}"))
}

/// A reliable service server of type `package/type_name` at `name`.
fn server<Req, Resp>(
    node: &mut Node,
    name: &Name,
    package: &str,
    type_name: &str,
) -> Result<ros2_client::Server<Req, Resp>, String>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let qos = reliable_qos();
    node.create_server::<Req, Resp>(
        ServiceMapping::Enhanced,
        name,
        &ServiceTypeName::new(package, type_name),
        qos.clone(),
        qos,
    )
    .map_err(|e| format!("{type_name} service {name:?}: {e:?}"))
}

/// Start-up options of the node.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Node name.
    pub node_name: String,
    /// Parameters file.
    pub params_file: Option<std::path::PathBuf>,
}

/// Logs to stdout and `/rosout`.
pub struct Logger {
    node: Arc<Node>,
}

impl Logger {
    /// Info.
    pub fn info(&self, msg: &str) {
        log::info!("{msg}");
        rosout!(*self.node, LogLevel::Info, "{}", msg);
    }
    /// Warning.
    pub fn warn(&self, msg: &str) {
        log::warn!("{msg}");
        rosout!(*self.node, LogLevel::Warn, "{}", msg);
    }
}

/// Loads the `task_file` parameter's task and makes it active.
fn load_task_file(shared: &Mutex<Shared>, path: &str) -> Result<String, String> {
    let t = Task::load(std::path::Path::new(path)).map_err(|e| e.to_string())?;
    let wire_task = task_to_wire(&t).map_err(|e| format!("{path}: {e}"))?;
    let resp = handle_set_task(
        shared,
        &wire::SetTaskRequest {
            task: wire_task,
            selection: if t.reference.is_some() {
                selection::NEAREST_REFERENCE
            } else {
                selection::NEAREST_CURRENT
            },
            branch_index: 0,
        },
    );
    if resp.code == code::OK {
        Ok(format!("task_file {path}: {}", resp.message))
    } else {
        Err(format!("task_file {path}: {}", resp.message))
    }
}

/// A task file as a wire task (for `task_file` and tests).
pub fn task_to_wire(t: &Task) -> Result<wire::Task, String> {
    let el = |e: &crate::task::ElementSpec, object: &str| wire::Element {
        id: e.id.clone(),
        object_id: object.to_string(),
        kind: match e.kind {
            crate::geometry::ElementKind::Point => 0,
            crate::geometry::ElementKind::Line => 1,
            crate::geometry::ElementKind::Plane => 2,
        },
        position: wire::Point {
            x: e.point[0],
            y: e.point[1],
            z: e.point[2],
        },
        direction: {
            let d = e.direction.or(e.normal).unwrap_or([0.0; 3]);
            wire::Vector3 {
                x: d[0],
                y: d[1],
                z: d[2],
            }
        },
    };
    let pose = |p: &crate::task::PoseSpec| -> Result<wire::Pose, String> {
        Ok(convert::pose_to_wire(&p.to_isometry()?))
    };
    let mut fixed_objects = Vec::new();
    let mut fixed_elements = Vec::new();
    for o in &t.fixed {
        fixed_objects.push(wire::FixedObject {
            id: o.name.clone(),
            pose: pose(&o.pose)?,
        });
        fixed_elements.extend(o.elements.iter().map(|e| el(e, &o.name)));
    }
    Ok(wire::Task {
        name: t.name.clone(),
        mobile_object: t.mobile.name.clone(),
        mobile_elements: t
            .mobile
            .elements
            .iter()
            .map(|e| el(e, &t.mobile.name))
            .collect(),
        fixed_objects,
        fixed_elements,
        constraints: t
            .constraints
            .iter()
            .map(|c| wire::Constraint {
                relation: c.relation as u8,
                mobile_element: c.mobile.clone(),
                fixed_element: c.fixed.clone(),
                value: c.value,
                sense: c.sense as u8,
                side: c.side as u8,
            })
            .collect(),
        has_reference: t.reference.is_some(),
        reference: match &t.reference {
            Some(r) => pose(r)?,
            None => convert::pose_to_wire(&Isometry3::identity()),
        },
    })
}

/// Runs the node until SIGINT or SIGTERM.
pub fn run(opts: RunOptions) -> Result<(), String> {
    let values = match &opts.params_file {
        Some(p) => params::load(p, &opts.node_name)?,
        None => params::defaults(),
    };
    let shared = Arc::new(Mutex::new(Shared::new(values.clone())));
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| format!("tokio runtime: {e}"))?;
    rt.block_on(serve(opts, values, shared))
}

async fn serve(opts: RunOptions, values: Values, shared: Arc<Mutex<Shared>>) -> Result<(), String> {
    let domain = domain_id()?;
    let mut builder = rustdds::DomainParticipantBuilder::new(domain);
    if localhost_only() {
        builder = builder.with_only_networks([std::net::IpAddr::from([127, 0, 0, 1])]);
    }
    let dp = builder
        .build()
        .map_err(|e| format!("DDS participant: {e:?}"))?;
    let context =
        Context::from_domain_participant(dp).map_err(|e| format!("ROS context: {e:?}"))?;
    let mut options = NodeOptions::new()
        .enable_rosout(true)
        .start_parameter_services(true);
    for (name, value) in &values {
        options = options.declare_parameter(name, value.clone());
    }
    let set_shared = shared.clone();
    options = options
        .parameter_validator(Box::new(|name: &str, value: &ParameterValue| {
            params::validate(name, value)
        }))
        .parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
            let mut st = lock(&set_shared);
            st.params.insert(name.to_string(), value.clone());
            if name == "guidance_enabled" {
                st.guidance_enabled = matches!(value, ParameterValue::Boolean(true));
            }
            Ok(())
        }));
    let node_name = NodeName::new("/", &opts.node_name).map_err(|e| format!("node name: {e:?}"))?;
    let mut node = context
        .new_node(node_name, options)
        .map_err(|e| format!("node: {e:?}"))?;
    let private = |base: &str| {
        Name::parse(&format!("/{}/{base}", opts.node_name))
            .map_err(|e| format!("name {base}: {e:?}"))
    };
    let solve_srv = server::<wire::SolveRequest, wire::SolveResponse>(
        &mut node,
        &private("solve")?,
        "pmf_msgs",
        "Solve",
    )?;
    let set_srv = server::<wire::SetTaskRequest, wire::SetTaskResponse>(
        &mut node,
        &private("set_task")?,
        "pmf_msgs",
        "SetTask",
    )?;
    let clear_srv = server::<wire::TriggerRequest, wire::TriggerResponse>(
        &mut node,
        &private("clear_task")?,
        "std_srvs",
        "Trigger",
    )?;
    let enable_srv = server::<wire::SetBoolRequest, wire::SetBoolResponse>(
        &mut node,
        &private("enable_guidance")?,
        "std_srvs",
        "SetBool",
    )?;
    let sensor = params::bool_of(&values, "sensor_data_qos");
    let master_topic = topic_from_param(
        &mut node,
        &values,
        "master_pose_topic",
        "geometry_msgs",
        "PoseStamped",
        &stream_qos(sensor),
    )?;
    let master_sub = node
        .create_subscription::<wire::PoseStamped>(&master_topic, Some(stream_qos(sensor)))
        .map_err(|e| format!("master subscription: {e:?}"))?;
    let io = crate::node::guidance_io::GuidanceIo::create(&mut node, &values, sensor)?;
    let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
    let node = Arc::new(node);
    let log = Arc::new(Logger { node: node.clone() });
    let mut tasks: Vec<tokio::task::JoinHandle<()>> = Vec::new();
    let spin_task = tokio::spawn(async move {
        if let Err(e) = spinner.spin().await {
            log::error!("spinner stopped: {e:?}");
        }
    });
    let n = &opts.node_name;
    log.info(&format!(
        "pmf_node up: domain {domain}{}, services /{n}/solve, /{n}/set_task, /{n}/clear_task, /{n}/enable_guidance",
        if localhost_only() { " (localhost only)" } else { "" },
    ));

    let task_file = params::str_of(&values, "task_file");
    if !task_file.is_empty() {
        match load_task_file(&shared, &task_file) {
            Ok(m) => log.info(&m),
            Err(m) => log.warn(&m),
        }
    }

    // solve
    {
        let log = log.clone();
        tasks.push(tokio::spawn(async move {
            let mut s = Box::pin(solve_srv.receive_request_stream());
            while let Some(r) = s.next().await {
                match r {
                    Ok((id, req)) => {
                        let t0 = Instant::now();
                        let (resp, _) = handle_solve(&req);
                        log.info(&format!(
                            "solve '{}': code {} in {:.1} µs: {}",
                            req.task.name,
                            resp.code,
                            t0.elapsed().as_secs_f64() * 1e6,
                            resp.message
                        ));
                        if let Err(e) = solve_srv.async_send_response(id, resp).await {
                            log.warn(&format!("solve: response not sent: {e:?}"));
                        }
                    }
                    Err(e) => log.warn(&format!("solve: bad request: {e:?}")),
                }
            }
        }));
    }
    // set_task
    {
        let log = log.clone();
        let shared = shared.clone();
        tasks.push(tokio::spawn(async move {
            let mut s = Box::pin(set_srv.receive_request_stream());
            while let Some(r) = s.next().await {
                match r {
                    Ok((id, req)) => {
                        let resp = handle_set_task(&shared, &req);
                        log.info(&format!(
                            "set_task '{}': code {}: {}",
                            req.task.name, resp.code, resp.message
                        ));
                        if let Err(e) = set_srv.async_send_response(id, resp).await {
                            log.warn(&format!("set_task: response not sent: {e:?}"));
                        }
                    }
                    Err(e) => log.warn(&format!("set_task: bad request: {e:?}")),
                }
            }
        }));
    }
    // clear_task
    {
        let log = log.clone();
        let shared = shared.clone();
        tasks.push(tokio::spawn(async move {
            let mut s = Box::pin(clear_srv.receive_request_stream());
            while let Some(r) = s.next().await {
                if let Ok((id, _)) = r {
                    let had = {
                        let mut st = lock(&shared);
                        st.generation += 1;
                        st.inactive_reason = "task cleared".into();
                        st.active.take().is_some()
                    };
                    let message = if had {
                        "task cleared"
                    } else {
                        "no task was active"
                    }
                    .to_string();
                    log.info(&format!("clear_task: {message}"));
                    let _ = clear_srv
                        .async_send_response(
                            id,
                            wire::TriggerResponse {
                                success: true,
                                message,
                            },
                        )
                        .await;
                }
            }
        }));
    }
    // enable_guidance
    {
        let log = log.clone();
        let shared = shared.clone();
        let node = node.clone();
        tasks.push(tokio::spawn(async move {
            let mut s = Box::pin(enable_srv.receive_request_stream());
            while let Some(r) = s.next().await {
                if let Ok((id, req)) = r {
                    lock(&shared).guidance_enabled = req.data;
                    let _ =
                        node.set_parameter("guidance_enabled", ParameterValue::Boolean(req.data));
                    let message =
                        format!("guidance {}", if req.data { "enabled" } else { "disabled" });
                    log.info(&format!("enable_guidance: {message}"));
                    let _ = enable_srv
                        .async_send_response(
                            id,
                            wire::SetBoolResponse {
                                success: true,
                                message,
                            },
                        )
                        .await;
                }
            }
        }));
    }
    // master pose: store the latest valid one.
    {
        let shared = shared.clone();
        let log = log.clone();
        tasks.push(tokio::spawn(async move {
            let mut s = Box::pin(master_sub.async_stream());
            let mut warned = Instant::now() - Duration::from_secs(10);
            while let Some(r) = s.next().await {
                let Ok((msg, _)) = r else { continue };
                let mut st = lock(&shared);
                let expected = params::str_of(&st.params, "master_frame_id");
                let checked = if !expected.is_empty() && msg.header.frame_id != expected {
                    Err(convert::FieldError {
                        field: "master_pose.header.frame_id".into(),
                        message: format!(
                            "'{}' is not the master frame '{expected}'",
                            msg.header.frame_id
                        ),
                    })
                } else {
                    pose_from_wire("master_pose.pose", &msg.pose)
                };
                match checked {
                    Ok(x) => st.master = Some((x, Instant::now(), msg.header.stamp)),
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
        }));
    }
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (fixed_task, loop_thread) = io.start(shared.clone(), log.clone(), stop.clone());
    tasks.extend(fixed_task);

    // Stop on SIGINT or SIGTERM.
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .map_err(|e| e.to_string())?;
    tokio::select! {
        _ = tokio::signal::ctrl_c() => log.info("SIGINT: shutting down"),
        _ = term.recv() => log.info("SIGTERM: shutting down"),
    }
    // Orderly stop: the loop thread and the tasks drop their DDS entities
    // while the participant still runs, then the spinner stops.
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    if let Some(t) = loop_thread {
        let _ = tokio::task::spawn_blocking(move || t.join()).await;
    }
    for t in &tasks {
        t.abort();
    }
    for t in tasks {
        let _ = t.await;
    }
    // Dropping the last node handle tells the spinner to stop.
    drop(log);
    drop(node);
    let _ = tokio::time::timeout(Duration::from_secs(1), spin_task).await;
    Ok(())
}

pub mod guidance_io;
