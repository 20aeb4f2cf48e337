#!/usr/bin/env bash
# Runs a command inside a private network namespace with only loopback
# (multicast routed to lo), so DDS discovery never leaves the machine.
# Usage: launch_scripts/netns.sh COMMAND [ARGS…]
# When run.sh's named namespace ($PMF_NETNS_NAME, default "pmf") exists with
# the node in it, the command joins it (so it talks to the running node);
# PMF_NETNS=private always makes a new one (the test and bench scripts).
# Without the rights to create a namespace it says so and runs the command
# with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a random ROS_DOMAIN_ID.
set -euo pipefail
if [ "${PMF_IN_NETNS:-}" = 1 ]; then
  exec "$@"
fi
name="${PMF_NETNS_NAME:-pmf}"
if [ "${PMF_NETNS:-join}" != private ] && [ -e "/run/netns/$name" ] \
   && [ -n "$(ip netns pids "$name" 2>/dev/null)" ]; then
  echo "netns: joining the running node's namespace '$name'" >&2
  exec ip netns exec "$name" env PMF_IN_NETNS=1 "$@"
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
