//! The node's two transports behind one small API: DDS (ros2-client's
//! RustDDS backend, the default) or Zenoh (ros2-client's backend that
//! speaks rmw_zenoh's wire protocol: key expressions, attachments,
//! liveliness tokens). Chosen once at start-up ([`Middleware`]); the rest
//! of the node creates its publishers, subscriptions and servers here and
//! does not know which one runs.

use futures::stream::{BoxStream, StreamExt};
use ros2_client::dds::ServiceMapping;
use ros2_client::parameters::{ParameterValue, SetParametersResult};
use ros2_client::ros2::LogLevel;
use ros2_client::{dds, zenoh as zn};
use ros2_client::{
    Message, MessageInfo, MessageTypeName, Name, NodeName, NodeOptions, QosProfile, ReadResult,
    ServiceTypeName,
};

use super::params::{ParamType, Range};
use super::zenoh_session;

/// The transport the node runs on (the `middleware` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Middleware {
    /// Zenoh when `RMW_IMPLEMENTATION=rmw_zenoh_cpp`, DDS otherwise.
    Auto,
    /// DDS (RTPS over UDP), as rmw_fastrtps and rmw_cyclonedds.
    Dds,
    /// Zenoh, as rmw_zenoh.
    Zenoh,
}

impl Middleware {
    /// As the parameter spells it.
    pub fn name(self) -> &'static str {
        match self {
            Middleware::Auto => "auto",
            Middleware::Dds => "dds",
            Middleware::Zenoh => "zenoh",
        }
    }

    /// `Auto` decided by `rmw` (the value of `RMW_IMPLEMENTATION`).
    pub fn resolve(self, rmw: Option<&str>) -> Middleware {
        match (self, rmw.map(str::trim)) {
            (Middleware::Auto, Some("rmw_zenoh_cpp")) => Middleware::Zenoh,
            (Middleware::Auto, _) => Middleware::Dds,
            (m, _) => m,
        }
    }
}

impl ParamType for Middleware {
    const KIND: &'static str = "string";
    fn to_value(&self) -> ParameterValue {
        ParameterValue::String(self.name().into())
    }
    fn from_value(v: &ParameterValue, _: Option<Range>, _: &str) -> Result<Self, String> {
        match v {
            ParameterValue::String(s) => match s.as_str() {
                "auto" => Ok(Middleware::Auto),
                "dds" => Ok(Middleware::Dds),
                "zenoh" => Ok(Middleware::Zenoh),
                _ => Err(format!(
                    "= '{}' is none of 'auto', 'dds', 'zenoh'",
                    s.chars().take(64).collect::<String>()
                )),
            },
            other => Err(format!("= {other:?} is not a string")),
        }
    }
    fn show(&self) -> String {
        format!("`\"{}\"`", self.name())
    }
}

/// How a publisher's samples travel over Zenoh (DDS ignores it: its QoS
/// says all there is).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// The high-rate streams (target, wrench): real-time priority, sent at
    /// once (express), best effort (over an unreliable link, UDP, when the
    /// session has one: a lost packet delays no later sample), and dropped,
    /// never queued, when the link is full.
    Stream,
    /// Everything else the loop or a task writes (status, diagnostics,
    /// markers, TF): data priority, batched, dropped when the link is full,
    /// so a slow link never stalls the writer.
    Lossy,
}

impl Delivery {
    fn zenoh(self) -> zn::PublisherOptions {
        match self {
            Delivery::Stream => zn::PublisherOptions {
                priority: zn::Priority::RealTime,
                congestion_control: zn::CongestionControl::Drop,
                express: true,
                reliability: zn::Reliability::BestEffort,
            },
            Delivery::Lossy => zn::PublisherOptions {
                priority: zn::Priority::Data,
                congestion_control: zn::CongestionControl::Drop,
                express: false,
                reliability: zn::Reliability::Reliable,
            },
        }
    }
}

/// The ROS context: a DDS participant or a Zenoh session.
// One per entity, made once at start-up: the size does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Context {
    /// RustDDS.
    Dds(dds::Context),
    /// Zenoh.
    Zenoh(zn::Context),
}

impl Context {
    /// A DDS context in `domain` (loopback only when asked).
    pub fn dds(domain: u16, localhost_only: bool) -> Result<Self, String> {
        let mut builder = rustdds::DomainParticipantBuilder::new(domain);
        if localhost_only {
            builder = builder.with_only_networks([std::net::IpAddr::from([127, 0, 0, 1])]);
        }
        let dp = builder
            .build()
            .map_err(|e| format!("DDS participant: {e:?}"))?;
        dds::Context::from_domain_participant(dp)
            .map(Context::Dds)
            .map_err(|e| format!("ROS context: {e:?}"))
    }

    /// A Zenoh context in `domain`, its session configured as rmw_zenoh
    /// configures one ([`zenoh_session::config`]).
    pub fn zenoh(domain: u16, max_message_bytes: usize) -> Result<Self, String> {
        super::zenoh_types::register();
        let config = zenoh_session::config(max_message_bytes)?;
        zn::Context::with_options(
            zn::ContextOptions::new()
                .domain_id(domain)
                .zenoh_config(config),
        )
        .map(Context::Zenoh)
        .map_err(|e| format!("Zenoh session: {e:?}"))
    }

    /// A node named `name` with `options` (parameters, rosout).
    pub fn new_node(&self, name: NodeName, options: NodeOptions) -> Result<Node, String> {
        match self {
            Context::Dds(c) => c
                .new_node(name, options)
                .map(Node::Dds)
                .map_err(|e| format!("node: {e:?}")),
            Context::Zenoh(c) => c
                .new_node(name, options)
                .map(Node::Zenoh)
                .map_err(|e| format!("node: {e:?}")),
        }
    }
}

/// A ROS node on either transport.
// One per entity, made once at start-up: the size does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Node {
    /// RustDDS.
    Dds(dds::Node),
    /// Zenoh.
    Zenoh(zn::Node),
}

impl Node {
    /// A publisher of `T` on `name` (resolved) of type `ty`, with `qos`
    /// and, over Zenoh, `delivery`.
    pub fn publisher<T: serde::Serialize>(
        &mut self,
        name: &Name,
        ty: MessageTypeName,
        qos: QosProfile,
        delivery: Delivery,
    ) -> Result<Publisher<T>, String> {
        match self {
            Node::Dds(n) => {
                let topic = n
                    .create_topic(name, ty, &qos)
                    .map_err(|e| format!("topic: {e:?}"))?;
                n.create_publisher(&topic, Some(qos))
                    .map(Publisher::Dds)
                    .map_err(|e| format!("publisher: {e:?}"))
            }
            Node::Zenoh(n) => {
                let topic = n.create_topic(name, ty, &qos);
                n.create_publisher_with(&topic, Some(qos), delivery.zenoh())
                    .map(Publisher::Zenoh)
                    .map_err(|e| format!("publisher: {e:?}"))
            }
        }
    }

    /// A subscription of `T` to `name` (resolved) of type `ty`, with `qos`.
    pub fn subscription<T>(
        &mut self,
        name: &Name,
        ty: MessageTypeName,
        qos: QosProfile,
    ) -> Result<Subscription<T>, String>
    where
        T: for<'de> serde::Deserialize<'de> + 'static,
    {
        match self {
            Node::Dds(n) => {
                let topic = n
                    .create_topic(name, ty, &qos)
                    .map_err(|e| format!("topic: {e:?}"))?;
                n.create_subscription(&topic, Some(qos))
                    .map(Subscription::Dds)
                    .map_err(|e| format!("subscription: {e:?}"))
            }
            Node::Zenoh(n) => {
                let topic = n.create_topic(name, ty, &qos);
                n.create_subscription(&topic, Some(qos))
                    .map(Subscription::Zenoh)
                    .map_err(|e| format!("subscription: {e:?}"))
            }
        }
    }

    /// A service server at `name` of type `ty`; over DDS with `mapping`,
    /// its request reader's QoS `requests` and its reply writer's
    /// `replies` (a Zenoh queryable has neither).
    pub fn server<Req, Resp>(
        &mut self,
        (mapping, requests, replies): (ServiceMapping, QosProfile, QosProfile),
        name: &Name,
        ty: &ServiceTypeName,
    ) -> Result<Server<Req, Resp>, String>
    where
        Req: Message + Clone + 'static,
        Resp: Message + 'static,
    {
        match self {
            Node::Dds(n) => n
                .create_server::<Req, Resp>(mapping, name, ty, requests, replies)
                .map(Server::Dds)
                .map_err(|e| format!("{e:?}")),
            Node::Zenoh(n) => n
                .create_server::<Req, Resp>(name, ty)
                .map(Server::Zenoh)
                .map_err(|e| format!("{e:?}")),
        }
    }

    /// Sets one of the node's declared parameters from inside the node
    /// (validated and announced on `/parameter_events` like a remote set).
    pub fn set_parameter(&self, name: &str, value: ParameterValue) -> SetParametersResult {
        match self {
            Node::Dds(n) => n.set_parameter(name, value),
            Node::Zenoh(n) => match n.parameter_server() {
                Some(p) => p.set_parameter(name, value),
                None => Err("no parameter services".into()),
            },
        }
    }

    /// Writes `msg` to `/rosout` at `level` (when the node has rosout).
    pub fn rosout(&self, level: LogLevel, msg: &str) {
        match self {
            Node::Dds(n) => {
                use ros2_client::dds::RosoutRaw;
                let time = ros2_client::builtin_interfaces::Time::now();
                n.rosout_raw(
                    time,
                    level,
                    n.base_name(),
                    msg,
                    file!(),
                    "pmf_node",
                    line!(),
                );
            }
            Node::Zenoh(n) => {
                if let Some(l) = n.logger() {
                    l.log_at(level, msg, file!(), "pmf_node", line!());
                }
            }
        }
    }
}

/// A publisher on either transport.
// One per entity, made once at start-up: the size does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Publisher<T: serde::Serialize> {
    /// RustDDS.
    Dds(dds::Publisher<T>),
    /// Zenoh.
    Zenoh(zn::Publisher<T>),
}

impl<T: serde::Serialize> Publisher<T> {
    /// Publishes `msg` without waiting: a full send window or link drops
    /// it. Whether it was sent.
    pub fn publish(&self, msg: T) -> bool {
        match self {
            Publisher::Dds(p) => p.publish(msg).is_ok(),
            Publisher::Zenoh(p) => p.publish(msg).is_ok(),
        }
    }
}

/// A subscription on either transport.
// One per entity, made once at start-up: the size does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Subscription<T> {
    /// RustDDS.
    Dds(dds::Subscription<T>),
    /// Zenoh.
    Zenoh(zn::Subscription<T>),
}

impl<T> Subscription<T>
where
    T: for<'de> serde::Deserialize<'de> + Send + Sync + 'static,
{
    /// The received messages, as they come; a message that does not
    /// decode is an `Err` item, and the stream goes on.
    pub fn async_stream(&self) -> BoxStream<'_, ReadResult<(T, MessageInfo)>> {
        match self {
            Subscription::Dds(s) => s.async_stream().boxed(),
            Subscription::Zenoh(s) => s.async_stream().boxed(),
        }
    }
}

/// A service server on either transport ([`super::services::serve_requests`]
/// answers it).
// One per entity, made once at start-up: the size does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Server<Req: Message, Resp: Message> {
    /// RustDDS.
    Dds(dds::Server<Req, Resp>),
    /// Zenoh.
    Zenoh(zn::Server<Req, Resp>),
}

/// Logs to stdout and `/rosout`.
pub struct Logger {
    node: std::sync::Arc<Node>,
}

impl Logger {
    /// A logger publishing on `node`'s `/rosout`.
    pub fn new(node: std::sync::Arc<Node>) -> Self {
        Logger { node }
    }

    /// Logs at level INFO.
    pub fn info(&self, msg: &str) {
        log::info!("{msg}");
        self.node.rosout(LogLevel::Info, msg);
    }

    /// Logs at level WARN.
    pub fn warn(&self, msg: &str) {
        log::warn!("{msg}");
        self.node.rosout(LogLevel::Warn, msg);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_follows_rmw_implementation_and_an_explicit_choice_wins() {
        let zenoh = Some("rmw_zenoh_cpp");
        assert_eq!(Middleware::Auto.resolve(zenoh), Middleware::Zenoh);
        assert_eq!(
            Middleware::Auto.resolve(Some("rmw_fastrtps_cpp")),
            Middleware::Dds
        );
        assert_eq!(Middleware::Auto.resolve(None), Middleware::Dds);
        assert_eq!(Middleware::Dds.resolve(zenoh), Middleware::Dds);
        assert_eq!(Middleware::Zenoh.resolve(None), Middleware::Zenoh);
        let bad = Middleware::from_value(&ParameterValue::String("zenohd".into()), None, "");
        assert_eq!(
            bad.unwrap_err(),
            "= 'zenohd' is none of 'auto', 'dds', 'zenoh'"
        );
    }
}
