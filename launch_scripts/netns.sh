#!/usr/bin/env bash
# Runs a command inside a private network namespace with only loopback
# (multicast routed to lo), so DDS discovery never leaves the machine.
# Usage: launch_scripts/netns.sh COMMAND [ARGS…]
# Without the rights to create a namespace it says so and runs the command
# with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a random ROS_DOMAIN_ID.
set -euo pipefail
if [ "${PMF_IN_NETNS:-}" = 1 ]; then
  exec "$@"
fi
if unshare -n true 2>/dev/null; then
  exec unshare -n -- bash -c '
    ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo
    export PMF_IN_NETNS=1
    exec "$@"' bash "$@"
fi
echo "netns: cannot create a private network namespace (not root?);" \
     "running with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a random ROS_DOMAIN_ID" >&2
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=$(( (RANDOM % 100) + 101 ))
export PMF_IN_NETNS=0
exec "$@"
