//! Master → target latency with a Rust (ros2-client) peer, for
//! `test/bench_guidance.py` (reports, asserts nothing):
//!
//! - `latency_probe probe SECONDS RATE_HZ`: publishes `master_pose`
//!   (geometry_msgs/PoseStamped, sensor-data QoS, stamped with the send
//!   time) at RATE_HZ and times each sample's first `target_pose` (matched
//!   by stamp); prints one JSON line with the count and p50 / p99 / max (µs).
//! - `latency_probe echo`: republishes every `master_pose` as `target_pose`
//!   at once — the Rust baseline beside pmf_node.
//!
//! The pose stays on the painting task's wall, so pmf_node's targets are
//! the master poses themselves. Over DDS, or over Zenoh when
//! `RMW_IMPLEMENTATION=rmw_zenoh_cpp` (a peer of the router at
//! tcp/localhost:7447, as pmf_node). Run inside the private network
//! namespace.

use futures::StreamExt;
use pmf_node::bus::{Context, Delivery, Middleware, Node, Publisher, Subscription};
use pmf_node::ros::{domain_id, localhost_only, publisher, stream_qos, subscription};
use pmf_node::rosargs::{Names, RosArgs};
use pmf_node::wire::{Point, Pose, PoseStamped, Quaternion, Time};
use ros2_client::{NodeName, NodeOptions};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// A node in `ROS_DOMAIN_ID` on the transport `RMW_IMPLEMENTATION` names
/// (loopback only when asked), as pmf_node does.
fn node(name: &str) -> Node {
    let domain = domain_id().expect("ROS_DOMAIN_ID");
    let rmw = std::env::var("RMW_IMPLEMENTATION").ok();
    let context = match Middleware::Auto.resolve(rmw.as_deref()) {
        Middleware::Zenoh => Context::zenoh(domain, 1 << 20),
        _ => Context::dds(domain, localhost_only()),
    }
    .expect("ROS context");
    let name = NodeName::new("/", name).expect("node name");
    context.new_node(name, NodeOptions::new()).expect("node")
}

fn now_stamp() -> Time {
    let d = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        sec: d.as_secs() as i32,
        nanosec: d.subsec_nanos(),
    }
}

/// A master pose on the painting wall, nozzle along +x, at step `k`.
fn master(k: u64, stamp: Time) -> PoseStamped {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let t = k as f64 * 1e-3;
    PoseStamped {
        header: pmf_node::wire::Header {
            stamp,
            frame_id: "master".into(),
        },
        pose: Pose {
            position: Point {
                x: 0.8,
                y: 0.2 * (0.5 * t).sin(),
                z: 0.3,
            },
            orientation: Quaternion {
                x: 0.0,
                y: s,
                z: 0.0,
                w: s,
            },
        },
    }
}

/// A node `name` (spinning, over DDS) publishing PoseStamped on `out` and
/// subscribed to `inp` (sensor-data QoS, as pmf_node's streams; over
/// Zenoh the stream delivery, as pmf_node's targets).
fn endpoints(
    name: &str,
    out: &str,
    inp: &str,
) -> (Arc<Node>, Publisher<PoseStamped>, Subscription<PoseStamped>) {
    let mut n = node(name);
    let qos = stream_qos(true);
    let pose = ("geometry_msgs", "PoseStamped");
    let names = Names::new(name, &RosArgs::default());
    let delivery = (qos.clone(), Delivery::Stream);
    let publisher = publisher(&mut n, &names, ("out", out), pose, delivery).expect("publisher");
    let subscription = subscription(&mut n, &names, ("in", inp), pose, qos).expect("subscription");
    if let Node::Dds(d) = &mut n {
        let spinner = d.spinner().expect("spinner");
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });
    }
    (Arc::new(n), publisher, subscription)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

async fn probe(seconds: f64, rate: f64) {
    let (_node, publisher, subscription) = endpoints("latency_probe", "master_pose", "target_pose");
    let sent: Arc<Mutex<HashMap<(i32, u32), Instant>>> = Arc::default();
    let latencies: Arc<Mutex<Vec<f64>>> = Arc::default();
    let (s2, l2) = (sent.clone(), latencies.clone());
    tokio::spawn(async move {
        let mut stream = Box::pin(subscription.async_stream());
        while let Some(Ok((m, _))) = stream.next().await {
            let key = (m.header.stamp.sec, m.header.stamp.nanosec);
            if let Some(t0) = s2.lock().unwrap().remove(&key) {
                l2.lock().unwrap().push(t0.elapsed().as_secs_f64() * 1e6);
            }
        }
    });
    // Let discovery match both ways before timing.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let period = Duration::from_secs_f64(1.0 / rate);
    let start = Instant::now();
    let mut next = start;
    let mut k = 0u64;
    while start.elapsed().as_secs_f64() < seconds {
        let stamp = now_stamp();
        sent.lock()
            .unwrap()
            .insert((stamp.sec, stamp.nanosec), Instant::now());
        let _ = publisher.publish(master(k, stamp));
        k += 1;
        next += period;
        let now = Instant::now();
        if next > now {
            tokio::time::sleep(next - now).await;
        }
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    let mut lat = latencies.lock().unwrap().clone();
    lat.sort_by(f64::total_cmp);
    println!(
        "{{\"sent\": {k}, \"answered\": {}, \"p50_us\": {:.1}, \"p99_us\": {:.1}, \"max_us\": {:.1}}}",
        lat.len(),
        percentile(&lat, 0.5),
        percentile(&lat, 0.99),
        lat.last().copied().unwrap_or(f64::NAN)
    );
}

async fn echo() {
    let (_node, publisher, subscription) = endpoints("rust_echo", "target_pose", "master_pose");
    let mut stream = Box::pin(subscription.async_stream());
    while let Some(r) = stream.next().await {
        if let Ok((m, _)) = r {
            let _ = publisher.publish(m);
        }
    }
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("probe") => {
            let seconds = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5.0);
            let rate = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000.0);
            probe(seconds, rate).await;
        }
        Some("echo") => echo().await,
        _ => eprintln!("usage: latency_probe probe [SECONDS] [RATE_HZ] | latency_probe echo"),
    }
}
