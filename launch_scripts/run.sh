#!/usr/bin/env bash
# Sets everything up and runs pmf_node with config/pmf_node.yaml (the
# painting task active). By default the node runs in a private
# loopback-only network namespace, like the tests, so nothing leaves this
# machine; to serve a real robot network run it with PMF_NETWORK=host (it
# then honours ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE).
# Extra arguments go to pmf_node (e.g. --params-file FILE).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash launch_scripts/setup.sh
echo "== run: pmf_node (Ctrl-C or SIGTERM to stop)"
export ROS_DISTRO=jazzy
if [ "${PMF_NETWORK:-netns}" = host ]; then
  exec ./target/release/pmf_node "$@"
fi
exec launch_scripts/netns.sh ./target/release/pmf_node "$@"
