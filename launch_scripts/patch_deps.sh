#!/usr/bin/env bash
# Makes .deps/rustdds-0.15.1 and .deps/ros2-client-0.12.1: the crates from
# crates.io (checksums checked) with launch_scripts/<crate>.patch applied.
# src/node/Cargo.toml's [patch.crates-io] builds the node against them,
# so run this (setup.sh does) before building the node; the core crate
# (Cargo.toml) needs neither.
# Idempotent: quick when each patched copy matches its patch file.
#
# What the patches change (docs/reliability.md), each marked "pmf:":
#  rustdds
#  - a DATA_FRAG's inline QoS was written with a stray byte, so every
#    fragmented service reply (> ~64 kB: replies carry the request's sample
#    identity as inline QoS) was malformed and stalled the client's reader;
#  - 1 kB fragments instead of 256 B, and repair rounds of 64 kB instead
#    of 8 fragments, so repairing a lost datagram takes milliseconds, not
#    seconds, and a fragment fits one 1500-byte Ethernet frame (8 kB ones
#    were 6 IP fragments: at 20 % loss a 1.1 MB reply took 32 s);
#  - a topic without resource limits keeps its history depth of samples,
#    not 64 (taken samples stay cached: 64 large requests held ~450 MB);
#  - a departed writer's unfinished fragment assembly is dropped with it;
#  - a sample of a Volatile topic is dropped from the topic cache as soon as
#    its only local reader took it (requests were held to the history depth);
#  - set_max_assembled_sample_bytes: a fragmented sample over the limit is
#    refused before it is assembled (marked not available, logged once);
#  - writer status events have room for 256, not 4 (match events of
#    several clients arriving at once were dropped);
#  - a reliable writer sends a HEARTBEAT 10 ms after new data (then at
#    20, 40 … up to 100 ms while a reader is behind): the HEARTBEAT it
#    piggybacks on a DATA is lost with it, and the periodic one came up to
#    1 s later, so a lost reply took about a second to repair;
#  - a Reliable reader asks each Fast DDS writer it heard from (or matched)
#    in the last 10 s for a HEARTBEAT every 50 ms: Fast DDS writers send
#    one only every 3 s, so a lost request waited up to 3 s;
#  - a KeepLast writer whose send window stays full (a reliable reader that
#    stopped acknowledging: a frozen process, until its lease ends) drops
#    its oldest sample for the new one, as DDS KEEP_LAST does; it refused
#    the new one, so no reader of the topic got any more samples;
#  - the local endpoints' SEDP data is written again 1 s, 3 s and 7 s after
#    the start: a Fast DDS participant started in the same instant as two
#    RustDDS ones sometimes acknowledged the first copies without adding
#    the endpoints, and never saw the node or its services.
#  ros2-client
#  - a service server can tell whether a client's reply reader is matched,
#    and address a reply to that reader alone;
#  - the parameter services follow NodeOptions::parameter_service_mapping
#    (they were fixed to the Enhanced mapping), for rmw_cyclonedds clients;
#  - parameters can be declared with a descriptor (description, range,
#    read-only), which describe_parameters answers (it said "description
#    missing" for all);
#  - /clock is typed rosgraph_msgs/Clock (it was builtin_interfaces/Time,
#    which matched no ROS 2 clock publisher).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cargo_home="${CARGO_HOME:-$HOME/.cargo}"

# patched NAME VERSION SHA256
patched() {
  local name=$1 version=$2 sha=$3
  local crate_name="$name-$version"
  local patch_file="$ROOT/launch_scripts/$crate_name.patch"
  local dest="$ROOT/.deps/$crate_name"
  local stamp
  stamp=$(sha256sum "$patch_file" | cut -d' ' -f1)
  if [ "$(cat "$dest/.pmf-patch" 2>/dev/null)" = "$stamp" ]; then
    echo "$crate_name: patched copy up to date"
    return
  fi
  find_crate() { find "$cargo_home/registry/cache" -name "$crate_name.crate" 2>/dev/null | head -1 || true; }
  local crate
  crate=$(find_crate)
  if [ -z "$crate" ]; then
    # Let cargo download it (through whatever registry configuration this
    # machine has) in a throwaway package.
    local tmp
    tmp=$(mktemp -d)
    mkdir -p "$tmp/src" && touch "$tmp/src/lib.rs"
    printf '[package]\nname = "fetch-%s"\nversion = "0.0.0"\nedition = "2021"\n[dependencies]\n%s = "=%s"\n' \
      "$name" "$name" "$version" > "$tmp/Cargo.toml"
    cargo fetch --quiet --manifest-path "$tmp/Cargo.toml"
    rm -rf "$tmp"
    crate=$(find_crate)
  fi
  [ -n "$crate" ] || { echo "$crate_name: crate not found after cargo fetch" >&2; exit 1; }
  echo "$sha  $crate" | sha256sum --check --quiet || { echo "$crate_name: checksum mismatch for $crate" >&2; exit 1; }
  rm -rf "$dest"
  mkdir -p "$ROOT/.deps"
  tar -xzf "$crate" -C "$ROOT/.deps"
  patch --quiet --directory "$dest" -p1 < "$patch_file"
  echo "$stamp" > "$dest/.pmf-patch"
  echo "$crate_name: unpacked from $crate and patched"
}

patched rustdds 0.15.1 42683a88b9dc025d7d45771b88d20846443b4901ec4b045ca78b8dd316ab616f
patched ros2-client 0.12.1 1fe08f96d441e37bffbfa487f3feebbdc5952ee6db2edc7861592913328f7031
