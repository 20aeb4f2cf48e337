#!/usr/bin/env bash
# The painting demo: pmf_node with the painting task and an rclpy operator
# tracing a wobbly curve off the wall; writes test/out/demo_painting.png
# and prints what it measured. Runs in a private network namespace.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash launch_scripts/setup.sh
PMF_NETNS=private launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && python test/demo_painting.py'
