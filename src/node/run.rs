//! Start-up and shutdown: the DDS participant and ROS node, the declared
//! parameters, the service servers, the guidance I/O, then waiting for
//! SIGINT or SIGTERM and stopping in order.

use ros2_client::dds::Spinner;
use ros2_client::parameters::ParameterDescriptor;
use ros2_client::{NodeName, NodeOptions, ParameterValue};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use super::bus::{Context, Middleware, Node, Server};
use super::dependents::DependentsOut;
use super::guidance_io::GuidanceIo;
use super::knobs;
use super::param_files;
use super::params::{self, NodeParams};
use super::qos_overrides::QosOverrides;
use super::ros::{domain_id, localhost_only, server, service_name, Logger};
use super::rosargs::{Assignment, Names};
use super::sequence_io::{handle_next_step, SequenceIo};
use super::services::{self, serve_requests};
use super::tf_io::TfIn;
use super::{wire, NodeState};

/// Start-up options of the node.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The node's namespace, name and remapping rules.
    pub names: Names,
    /// Parameters files, in order (later wins).
    pub params_files: Vec<std::path::PathBuf>,
    /// `-p` assignments, over every file.
    pub assignments: Vec<Assignment>,
    /// Logs also go to `/rosout`.
    pub rosout: bool,
}

/// Runs the node until SIGINT or SIGTERM.
pub fn run(opts: RunOptions) -> Result<(), String> {
    let (params, overrides) =
        param_files::load_sources(&opts.params_files, &opts.assignments, &opts.names)?;
    let shared = Arc::new(NodeState::new(params.clone()));
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| format!("tokio runtime: {e}"))?;
    rt.block_on(serve(opts, (params, overrides), shared))
}

/// The service servers.
struct Servers {
    solve: Server<wire::SolveRequest, wire::SolveResponse>,
    set_task: Server<wire::SetTaskRequest, wire::SetTaskResponse>,
    clear_task: Server<wire::TriggerRequest, wire::TriggerResponse>,
    enable: Server<wire::SetBoolRequest, wire::SetBoolResponse>,
    present: Server<wire::SetBoolRequest, wire::SetBoolResponse>,
    instance: Server<wire::InstanceRequest, wire::InstanceResponse>,
    project: Server<wire::ProjectRequest, wire::ProjectResponse>,
    next_step: Server<wire::TriggerRequest, wire::TriggerResponse>,
}

impl Servers {
    /// The eight services under the node's private namespace.
    fn create(
        node: &mut Node,
        names: &Names,
        mapping: ros2_client::dds::ServiceMapping,
    ) -> Result<Self, String> {
        let private = |base: &str| service_name(names, base);
        Ok(Servers {
            solve: server(node, mapping, &private("solve")?, "pmf_msgs", "Solve")?,
            set_task: server(node, mapping, &private("set_task")?, "pmf_msgs", "SetTask")?,
            clear_task: server(
                node,
                mapping,
                &private("clear_task")?,
                "std_srvs",
                "Trigger",
            )?,
            enable: server(
                node,
                mapping,
                &private("enable_guidance")?,
                "std_srvs",
                "SetBool",
            )?,
            present: server(
                node,
                mapping,
                &private("operator_present")?,
                "std_srvs",
                "SetBool",
            )?,
            instance: server(node, mapping, &private("instance")?, "pmf_msgs", "Instance")?,
            project: server(node, mapping, &private("project")?, "pmf_msgs", "Project")?,
            next_step: server(node, mapping, &private("next_step")?, "std_srvs", "Trigger")?,
        })
    }

    /// One task per service, each answering with its handler (on the
    /// shared state) and logging a line of each answer.
    fn spawn(
        self,
        shared: &Arc<NodeState>,
        log: &Arc<Logger>,
        node: &Arc<Node>,
    ) -> Vec<tokio::task::JoinHandle<()>> {
        let node = node.clone();
        let answer = |r: &wire::TriggerResponse| r.message.clone();
        let coded = |code: u8, message: &str| format!("code {code}: {message}");
        vec![
            tokio::spawn(serve_requests(
                self.solve,
                log.clone(),
                "solve",
                services::handle_solve,
                solve_line,
            )),
            answering(
                self.set_task,
                shared,
                log,
                "set_task",
                services::handle_set_task,
                |q, r| {
                    format!(
                        "'{}': code {}: {}",
                        shortened(&q.task.name),
                        r.code,
                        r.message
                    )
                },
            ),
            answering(
                self.clear_task,
                shared,
                log,
                "clear_task",
                |s, _| services::handle_clear(s),
                move |_, r| answer(r),
            ),
            answering(
                self.enable,
                shared,
                log,
                "enable_guidance",
                move |s, req| {
                    let resp = services::handle_enable(s, req);
                    let _ =
                        node.set_parameter("guidance_enabled", ParameterValue::Boolean(req.data));
                    resp
                },
                |_, r| r.message.clone(),
            ),
            answering(
                self.present,
                shared,
                log,
                "operator_present",
                services::handle_operator_present,
                |_, r| r.message.clone(),
            ),
            answering(
                self.instance,
                shared,
                log,
                "instance",
                knobs::handle_instance,
                move |_, r| coded(r.code, &r.message),
            ),
            answering(
                self.project,
                shared,
                log,
                "project",
                knobs::handle_project,
                move |_, r| coded(r.code, &r.message),
            ),
            answering(
                self.next_step,
                shared,
                log,
                "next_step",
                |s, _| handle_next_step(s),
                move |_, r| answer(r),
            ),
        ]
    }
}

/// The log line of a `solve` request and its answer.
fn solve_line(req: &wire::SolveRequest, resp: &wire::SolveResponse) -> String {
    format!(
        "'{}': code {}: {}",
        shortened(&req.task.name),
        resp.code,
        resp.message
    )
}

/// A task answering `server`'s requests with `handle` on the shared state,
/// logging `line` of each request and its answer ([`serve_requests`]).
fn answering<Req, Resp>(
    server: Server<Req, Resp>,
    shared: &Arc<NodeState>,
    log: &Arc<Logger>,
    name: &'static str,
    handle: impl Fn(&NodeState, &Req) -> Resp + Send + Sync + 'static,
    line: impl Fn(&Req, &Resp) -> String + Send + Sync + 'static,
) -> tokio::task::JoinHandle<()>
where
    Req: ros2_client::Message + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
{
    let shared = shared.clone();
    tokio::spawn(serve_requests(
        server,
        log.clone(),
        name,
        move |req| handle(&shared, req),
        line,
    ))
}

/// A name as the log shows it: at most 64 characters (a request may carry
/// anything; the log must not echo a megabyte).
fn shortened(name: &str) -> String {
    const SHOWN: usize = 64;
    if name.chars().count() <= SHOWN {
        name.to_string()
    } else {
        let head: String = name.chars().take(SHOWN).collect();
        format!("{head}… ({} bytes)", name.len())
    }
}

/// The ROS node on a DDS participant in `ROS_DOMAIN_ID` (loopback only
/// when asked) or a Zenoh session (the `middleware` parameter), with every
/// parameter declared, validated on set and mirrored into `shared`.
fn create_node(
    opts: &RunOptions,
    (params, overrides): (&NodeParams, &QosOverrides),
    shared: &Arc<NodeState>,
) -> Result<(Node, Context, u16), String> {
    let domain = domain_id()?;
    let max_bytes = params.max_incoming_message_bytes.max(0) as usize;
    let rmw = std::env::var("RMW_IMPLEMENTATION").ok();
    let context = match params.middleware.resolve(rmw.as_deref()) {
        Middleware::Zenoh => Context::zenoh(domain, max_bytes)?,
        _ => {
            rustdds::set_max_assembled_sample_bytes(max_bytes);
            Context::dds(domain, localhost_only())?
        }
    };
    let mut options = NodeOptions::new()
        .enable_rosout(opts.rosout)
        .start_parameter_services(true)
        .parameter_service_mapping(params.service_mapping.ros2_client());
    for (def, (name, value)) in params::DEFINITIONS.iter().zip(params.values()) {
        let descriptor = params::descriptor(def, &value);
        options = options.declare_parameter_with_descriptor(name, value, descriptor);
    }
    for (name, value) in overrides.entries() {
        let mut d = ParameterDescriptor::from_value(name, value);
        d.description = "QoS override (rclcpp's qos_overrides), read at start-up".into();
        d.read_only = true;
        options = options.declare_parameter_with_descriptor(name, value.clone(), d);
    }
    let (check, apply) = (shared.clone(), shared.clone());
    // The declarations are validated too, before the node runs: only after
    // them are start-up-only parameters refused.
    let running = Arc::new(AtomicBool::new(false));
    let declared = running.clone();
    options = options
        .parameter_validator(Box::new(move |name: &str, value: &ParameterValue| {
            let running = declared.load(Ordering::SeqCst);
            let (name, value) = (name.to_string(), value.clone());
            check.with(move |st| params::validate(&st.params, &name, &value, running))
        }))
        .parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
            let (name, value) = (name.to_string(), value.clone());
            apply.with(move |st| st.params.set(&name, &value))
        }));
    let names = &opts.names;
    let node_name = NodeName::new(&names.namespace, &names.node)
        .map_err(|e| format!("node name {}: {e:?}", names.fully_qualified()))?;
    let node = context.new_node(node_name, options)?;
    running.store(true, Ordering::SeqCst);
    Ok((node, context, domain))
}

async fn serve(
    opts: RunOptions,
    (params, overrides): (NodeParams, QosOverrides),
    shared: Arc<NodeState>,
) -> Result<(), String> {
    let (mut node, context, domain) = create_node(&opts, (&params, &overrides), &shared)?;
    let names = &opts.names;
    let mapping = params.service_mapping.ros2_client();
    let servers = Servers::create(&mut node, names, mapping)?;
    let (io, overridable) = GuidanceIo::create(&mut node, names, &params, &overrides)?;
    let tf_in = TfIn::create(&mut node, names)?;
    let objects_out = DependentsOut::create(&mut node, names)?;
    let sequences = SequenceIo::create(&mut node, names, mapping)?;
    let spinner = match &mut node {
        Node::Dds(n) => Some(n.spinner().map_err(|e| format!("spinner: {e:?}"))?),
        Node::Zenoh(_) => None,
    };
    let node = Arc::new(node);
    let log = Arc::new(Logger::new(node.clone()));
    let stop = Arc::new(AtomicBool::new(false));
    let spin = spin(&node, spinner, &stop);
    let n = names.fully_qualified();
    log.info(&format!(
        "pmf_node up as {n} on {}: domain {domain}{}, services {n}/solve, {n}/set_task, {n}/clear_task, {n}/enable_guidance, {n}/operator_present, {n}/instance, {n}/project, {n}/next_step; action {n}/follow_sequence ({} service mapping)",
        transport(&node),
        if localhost_only() { " (localhost only)" } else { "" },
        params.service_mapping.name(),
    ));
    if let Some(warning) = router_warning(&context) {
        log.warn(&warning);
    }
    let unused = overrides.unused(&overridable);
    if !unused.is_empty() {
        log.warn(&format!(
            "QoS overrides for no entity of this node (ignored): {}",
            unused.join(", ")
        ));
    }
    if !params.task_file.is_empty() {
        match services::load_task_file(&shared, &params.task_file) {
            Ok(m) => log.info(&m),
            Err(m) => log.warn(&m),
        }
    }
    let mut tasks = servers.spawn(&shared, &log, &node);
    let (io_tasks, loop_thread) = io.start(shared.clone(), log.clone(), stop.clone());
    tasks.extend(io_tasks);
    tasks.push(tokio::spawn(tf_in.follow(shared.clone(), log.clone())));
    tasks.extend(sequences.start(shared.clone(), log.clone()));
    tasks.push(tokio::spawn(
        objects_out.follow(shared.clone(), log.clone()),
    ));
    wait_for_signal(&log).await?;
    // Orderly stop: the loop thread and the tasks drop their DDS entities
    // while the participant still runs, then the spinner stops.
    stop.store(true, Ordering::SeqCst);
    if let Some(t) = loop_thread {
        let _ = tokio::task::spawn_blocking(move || t.join()).await;
    }
    for t in &tasks {
        t.abort();
    }
    for t in tasks {
        let _ = t.await;
    }
    // Dropping the last node handle tells the DDS spinner to stop.
    drop(log);
    drop(node);
    spin.stop().await;
    // The participant goes last: every reader and writer (the parameter
    // services', /rosout's) is removed while its event loop still runs,
    // instead of logging "Cannot remove Writer … Disconnected" each.
    drop(context);
    Ok(())
}

/// What serves the node's parameter services in the background: the DDS
/// spinner task, or the thread that polls the Zenoh parameter server.
enum Spin {
    Dds(tokio::task::JoinHandle<()>),
    Zenoh(std::thread::JoinHandle<()>),
}

/// How often the Zenoh parameter server looks for requests.
const PARAMETER_POLL: Duration = Duration::from_millis(5);

/// Starts serving `node`'s parameter services: the DDS `spinner`, or a
/// thread polling the Zenoh parameter server until `stop`.
fn spin(node: &Arc<Node>, spinner: Option<Spinner>, stop: &Arc<AtomicBool>) -> Spin {
    match spinner {
        Some(spinner) => Spin::Dds(tokio::spawn(async move {
            if let Err(e) = spinner.spin().await {
                log::error!("spinner stopped: {e:?}");
            }
        })),
        None => {
            let (node, stop) = (node.clone(), stop.clone());
            Spin::Zenoh(std::thread::spawn(move || {
                if let Node::Zenoh(n) = &*node {
                    if let Some(p) = n.parameter_server() {
                        p.spin(PARAMETER_POLL, || stop.load(Ordering::SeqCst));
                    }
                }
            }))
        }
    }
}

impl Spin {
    /// Waits (at most a second) for the background serving to end.
    async fn stop(self) {
        match self {
            Spin::Dds(task) => {
                let _ = tokio::time::timeout(Duration::from_secs(1), task).await;
            }
            Spin::Zenoh(thread) => {
                let _ = tokio::task::spawn_blocking(move || thread.join()).await;
            }
        }
    }
}

/// Over Zenoh with no router connected, what that means (rmw_zenoh's nodes
/// find each other through the router's gossip).
fn router_warning(context: &Context) -> Option<String> {
    use ros2_client::zenoh::zenoh_crate::Wait;
    let Context::Zenoh(c) = context else {
        return None;
    };
    let routers = c.session().info().routers_zid().wait().count();
    (routers == 0).then(|| {
        "Zenoh: no router connected (rmw_zenoh's default is one at tcp/localhost:7447: ros2 run rmw_zenoh_cpp rmw_zenohd); peers that reach this node directly are served, others once a router is up".to_string()
    })
}

/// The transport as the start-up line names it.
fn transport(node: &Node) -> String {
    match node {
        Node::Dds(_) => "DDS".into(),
        Node::Zenoh(_) => format!(
            "Zenoh (session config: {})",
            super::zenoh_session::config_source()
        ),
    }
}

/// Waits for SIGINT or SIGTERM (non-interactive shells ignore SIGINT for
/// background jobs, so both stop the node).
async fn wait_for_signal(log: &Logger) -> Result<(), String> {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .map_err(|e| e.to_string())?;
    tokio::select! {
        _ = tokio::signal::ctrl_c() => log.info("SIGINT: shutting down"),
        _ = term.recv() => log.info("SIGTERM: shutting down"),
    }
    Ok(())
}
