#!/usr/bin/env bash
# Sets everything up and runs pmf_node with config/pmf_node.yaml (the
# painting task active). By default the node runs in a named private
# loopback-only network namespace ($PMF_NETNS_NAME, default "pmf", removed
# on exit), so nothing leaves this machine, and a second terminal can join
# it: `bash launch_scripts/netns.sh python my_script.py`, or
# `bash launch_scripts/try.sh`. To serve a real robot network run it with
# PMF_NETWORK=host (it then honours ROS_DOMAIN_ID and
# ROS_AUTOMATIC_DISCOVERY_RANGE). Extra arguments go to pmf_node (e.g.
# --params-file FILE). PMF_SKIP_SETUP=1 skips the setup (already done).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
if [ "${PMF_SKIP_SETUP:-}" != 1 ]; then
  bash launch_scripts/setup.sh
fi
echo "== run: pmf_node (Ctrl-C or SIGTERM to stop)"
export ROS_DISTRO=jazzy
if [ "${PMF_NETWORK:-netns}" = host ]; then
  exec ./target/release/pmf_node "$@"
fi
name="${PMF_NETNS_NAME:-pmf}"
if [ -e "/run/netns/$name" ] && [ -z "$(ip netns pids "$name" 2>/dev/null)" ]; then
  # Left over from a run that was killed: nothing runs in it.
  ip netns delete "$name"
fi
if [ -e "/run/netns/$name" ]; then
  echo "run: the namespace '$name' is in use (another run.sh?); set PMF_NETNS_NAME to run a second node" >&2
  exit 1
fi
if ! ip netns add "$name" 2>/dev/null; then
  echo "run: cannot create the named namespace '$name'; the node runs in a private one nobody can join" >&2
  PMF_NETNS=private exec launch_scripts/netns.sh ./target/release/pmf_node "$@"
fi
node=""
stop() {
  if [ -n "$node" ]; then kill -TERM "$node" 2>/dev/null || true; wait "$node" 2>/dev/null || true; fi
  ip netns delete "$name" 2>/dev/null || true
}
trap stop EXIT
trap 'exit 143' TERM
trap 'exit 130' INT
ip netns exec "$name" sh -c 'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo'
echo "== run: network namespace '$name' (loopback only); join it with: bash launch_scripts/netns.sh COMMAND"
ip netns exec "$name" env PMF_IN_NETNS=1 ./target/release/pmf_node "$@" &
node=$!
wait "$node"
