//! What the node needs of ROS 2 naming, QoS and the environment: domain
//! id, discovery range, QoS profiles, topics and services by their
//! resolved names ([`super::rosargs`]), and a logger to stdout and `/rosout`.

use ros2_client::dds::ServiceMapping;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{MessageTypeName, Name, QosProfile, ServiceTypeName};

pub use super::bus::Logger;
use super::bus::{Delivery, Node, Publisher, Server, Subscription};
use super::rosargs::{NameKind, Names};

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

/// Reliable QoS of services and of the fixed-object pose subscription.
pub fn reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Reliable QoS for what the guidance loop publishes (status, diagnostics,
/// markers): a full send window (a reliable reader 8192 samples behind)
/// gives way at once, without blocking the loop: the writer drops its
/// oldest sample for the new one, as DDS KEEP_LAST does (the rustdds
/// patch), so the other readers go on receiving.
pub fn loop_reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS of the published high-rate streams (target, wrench): reliable, so
/// that a reliable reader with ROS 2's default QoS (MoveIt Servo, a
/// Cartesian controller, rclpy's default) matches as well as a sensor-data
/// one (REP 2003: producers publish reliable), depth 10; a full send
/// window gives way at once ([`loop_reliable_qos`]).
pub fn loop_stream_qos() -> QosProfile {
    loop_reliable_qos()
}

/// QoS of the subscribed high-rate streams (the master pose): sensor data
/// (best effort, depth 5: matches best-effort and reliable writers), or
/// reliable with depth 100.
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

/// The topic `name` (the value of parameter `key`, named in errors),
/// resolved in the node's namespace and remapped ([`Names::resolve`]).
fn topic_name(names: &Names, key: &str, name: &str) -> Result<Name, String> {
    let full = names.resolve(NameKind::Topic, name);
    Name::parse(&full).map_err(|e| format!("{key} '{name}' ({full}): {e:?}"))
}

/// A publisher of `T` on the topic `name` (the value of parameter `key`)
/// of type `package/type_name`, with `qos` and, over Zenoh, `delivery`.
pub fn publisher<T: serde::Serialize>(
    node: &mut Node,
    names: &Names,
    (key, name): (&str, &str),
    (package, type_name): (&str, &str),
    (qos, delivery): (QosProfile, Delivery),
) -> Result<Publisher<T>, String> {
    let topic = topic_name(names, key, name)?;
    node.publisher(
        &topic,
        MessageTypeName::new(package, type_name),
        qos,
        delivery,
    )
    .map_err(|e| format!("{key} '{name}' {e}"))
}

/// A subscription of `T` to the topic `name` (the value of parameter
/// `key`) of type `package/type_name`, with `qos`.
pub fn subscription<T>(
    node: &mut Node,
    names: &Names,
    (key, name): (&str, &str),
    (package, type_name): (&str, &str),
    qos: QosProfile,
) -> Result<Subscription<T>, String>
where
    T: for<'de> serde::Deserialize<'de> + 'static,
{
    let topic = topic_name(names, key, name)?;
    node.subscription(&topic, MessageTypeName::new(package, type_name), qos)
        .map_err(|e| format!("{key} '{name}' {e}"))
}

/// The node's private service (or action) `~/base`, remapped.
pub fn service_name(names: &Names, base: &str) -> Result<Name, String> {
    let full = names.resolve(NameKind::Service, &format!("~/{base}"));
    Name::parse(&full).map_err(|e| format!("service {base} ({full}): {e:?}"))
}

/// Requests a service keeps before its loop takes them: a burst of 200
/// requests at once, or a 200 Hz storm while the node is held up for a
/// second, is queued, not cut to the last ten (the ROS default depth, which
/// dropped requests unanswered). Taken requests are not kept (the rustdds
/// patch), so the queue holds memory only while requests wait: at most this
/// many times `max_incoming_message_bytes`.
pub const REQUEST_QUEUE: usize = 256;

/// A reliable service server of type `package/type_name` at `name`.
pub fn server<Req, Resp>(
    node: &mut Node,
    mapping: ServiceMapping,
    name: &Name,
    package: &str,
    type_name: &str,
) -> Result<Server<Req, Resp>, String>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let requests = reliable_qos().history(History::KeepLast {
        depth: REQUEST_QUEUE,
    });
    node.server::<Req, Resp>(
        (mapping, requests, reliable_qos()),
        name,
        &ServiceTypeName::new(package, type_name),
    )
    .map_err(|e| format!("{type_name} service {name:?}: {e}"))
}
