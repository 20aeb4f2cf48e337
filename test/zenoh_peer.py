"""A raw rmw_zenoh peer for the tests: eclipse-zenoh (no rclpy context, no
rmw) that speaks ROS 2 the way rmw_zenoh's design document
(docs/design.md in ros2/rmw_zenoh) defines it, written from that document:

- a topic or service is the key expression
  `<domain_id>/<fully qualified name without its leading />/<DDS type name>/<type hash>`,
  the type hash being REP-2016's, as rosidl generated it (read here from the
  installed type descriptions, share/<pkg>/<msg|srv|action>/<Type>.json);
- every publication, request and reply carries a 33-byte attachment: the
  sequence number (int64 little-endian), the source timestamp (ns since the
  UNIX epoch, int64 little-endian), the GID's length (one byte, 16) and the
  16-byte GID; a reply echoes the request's sequence number and GID;
- a request is a `get` with the target ALL_COMPLETE; a service server is a
  complete queryable;
- the graph is liveliness tokens
  `@ros2_lv/<domain>/<session id>/<node id>/<entity id>/<kind>/<enclave>/<namespace>/<node name>[/<name>/<type>/<hash>/<qos>]`,
  names mangled with `/` → `%`.

Payloads are CDR with its encapsulation header, as rmw serializes them:
rclpy.serialization, from the interface definitions (no node code)."""
import json
import os
import secrets
import struct
import threading
import time

import zenoh
import zenoh.ext
from rclpy.serialization import deserialize_message, serialize_message

ROUTER = "tcp/127.0.0.1:7447"
# A link over UDP beside TCP: best-effort samples take it (two links per
# session), so a lost packet holds back no later sample.
UDP_ROUTER = "udp/127.0.0.1:7447"
UDP_OVERRIDE = ('connect/endpoints=["tcp/localhost:7447","udp/localhost:7447"];'
                'listen/endpoints=["tcp/localhost:0","udp/localhost:0"];transport/unicast/max_links=2')


# A link lease for lossy links: rmw_zenoh's 10 s closes a session whose TCP
# link stalls longer (at 20 % loss, TCP's backoff can), and the calls in
# flight are lost with it.
LOSSY_LEASE_MS = 60_000


def config(mode, listen=None, connect=None, udp=False, lease_ms=None):
    """A Zenoh config: `mode` ("router", "peer"), with multicast scouting off
    (rmw_zenoh's default: peers meet through the router); with `udp`, two
    links per session; with `lease_ms`, that link lease."""
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    # As rmw_zenoh's configurations: transient-local publishers need it.
    c.insert_json5("timestamping/enabled", "true")
    if listen:
        c.insert_json5("listen/endpoints", json.dumps(listen))
    if connect:
        c.insert_json5("connect/endpoints", json.dumps(connect))
    if udp:
        c.insert_json5("transport/unicast/max_links", "2")
    if lease_ms:
        c.insert_json5("transport/link/tx/lease", str(lease_ms))
    return c


def router(udp=False, lease_ms=None):
    """A router-mode session in this process, where rmw_zenohd listens."""
    return zenoh.open(config("router", listen=[ROUTER] + ([UDP_ROUTER] if udp else []), udp=udp, lease_ms=lease_ms))


def type_hash(ros_type):
    """REP-2016 hash of `pkg/kind/Type` from rosidl's type description (an
    action's or service's parts, `Type_SendGoal` …, are in `Type`'s)."""
    pkg, kind, name = ros_type.split("/")
    for file in (name, name.split("_")[0]):
        for prefix in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep):
            path = os.path.join(prefix, "share", pkg, kind, file + ".json")
            if os.path.isfile(path):
                with open(path) as f:
                    hashes = json.load(f)["type_hashes"]
                return next(h["hash_string"] for h in hashes if h["type_name"] == ros_type)
    raise FileNotFoundError(f"share/{ros_type}.json")


def dds_type(ros_type):
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def key(name, ros_type, domain=0):
    """The key expression of topic or service `name` (fully qualified)."""
    return f"{domain}/{name.lstrip('/')}/{dds_type(ros_type)}/{type_hash(ros_type)}"


def attachment(seq, gid):
    return struct.pack("<qqB", seq, time.time_ns(), 16) + gid


def parse_attachment(raw):
    assert len(raw) == 33 and raw[16] == 16, raw.hex()
    seq, stamp = struct.unpack("<qq", raw[:16])
    return seq, stamp, raw[17:]


def mangle(name):
    return name.replace("/", "%")


class Peer:
    """A peer session connected to the router, as an rmw_zenoh node's."""

    def __init__(self, udp=False, domain=0, lease_ms=None):
        listen = ["tcp/127.0.0.1:0"] + (["udp/127.0.0.1:0"] if udp else [])
        connect = [ROUTER] + ([UDP_ROUTER] if udp else [])
        self.session = zenoh.open(config("peer", listen=listen, connect=connect, udp=udp, lease_ms=lease_ms))
        self.domain = domain
        self.gid = secrets.token_bytes(16)
        self.seq = 0
        self.lock = threading.Lock()
        self.tokens = set()
        self.graph_sub = self.session.liveliness().declare_subscriber(
            f"@ros2_lv/{domain}/**", self._on_token, history=True)

    def close(self):
        self.session.close()

    def _next(self):
        with self.lock:
            self.seq += 1
            return self.seq

    def call(self, name, srv_type, request, response_cls, timeout=10.0):
        """Calls service `name` of type `pkg/srv/Type`: the response, after
        checking its attachment echoes the request's."""
        seq = self._next()
        replies = self.session.get(
            key(name, srv_type, self.domain), payload=serialize_message(request),
            attachment=attachment(seq, self.gid), target=zenoh.QueryTarget.ALL_COMPLETE,
            timeout=timeout)
        for reply in replies:
            assert reply.ok is not None, f"{name}: error reply {reply.err.payload.to_bytes()!r}"
            rseq, _, rgid = parse_attachment(reply.ok.attachment.to_bytes())
            assert (rseq, rgid) == (seq, self.gid), f"{name}: reply attachment {rseq} {rgid.hex()}"
            return deserialize_message(reply.ok.payload.to_bytes(), response_cls)
        raise AssertionError(f"{name}: no reply in {timeout} s")

    def publisher(self, name, msg_type, stream=True, transient_local=False):
        """A publisher on topic `name` of `pkg/msg/Type`; a stream is sent
        with real-time priority, express, best effort, dropped on
        congestion (as a remote operator's master would be); a
        transient-local one keeps its last sample for late subscriptions
        (an advanced publisher's cache, as rmw_zenoh makes one)."""
        opts = dict(priority=zenoh.Priority.REAL_TIME, express=True, reliability=zenoh.Reliability.BEST_EFFORT,
                    congestion_control=zenoh.CongestionControl.DROP) if stream else {}
        k = key(name, msg_type, self.domain)
        if transient_local:
            pub = zenoh.ext.declare_advanced_publisher(self.session, k, cache=zenoh.ext.CacheConfig(1),
                                                       publisher_detection=True, **opts)
        else:
            pub = self.session.declare_publisher(k, **opts)
        self.keep = getattr(self, "keep", []) + [pub]
        gid = secrets.token_bytes(16)
        counter = iter(range(1, 1 << 62))

        def put(msg):
            pub.put(serialize_message(msg), attachment=attachment(next(counter), gid))
        return put

    def subscribe(self, name, msg_type, msg_cls):
        """Collects every message on topic `name`: a list of
        (arrival monotonic time, message, attachment fields), growing."""
        got = []

        def on_sample(sample):
            fields = parse_attachment(sample.attachment.to_bytes())
            got.append((time.monotonic(), deserialize_message(sample.payload.to_bytes(), msg_cls), fields))
        sub = self.session.declare_subscriber(key(name, msg_type, self.domain), on_sample)
        return sub, got

    def graph(self):
        """Every entity token in the domain now, as a graph cache keeps them
        (rmw_zenoh's: the tokens alive when it started, then each put and
        delete): dicts of the token's fields."""
        out = []
        with self.lock:
            tokens = sorted(self.tokens)
        for token in tokens:
            parts = token.split("/")
            e = dict(zip(["admin", "domain", "session", "node_id", "entity_id", "kind", "enclave",
                          "namespace", "node"], parts[:9]))
            if len(parts) > 9:
                e.update(zip(["name", "type", "hash", "qos"], parts[9:13]))
            out.append(e)
        return out

    def _on_token(self, sample):
        with self.lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self.tokens.add(str(sample.key_expr))
            else:
                self.tokens.discard(str(sample.key_expr))
