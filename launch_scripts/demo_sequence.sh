#!/usr/bin/env bash
# The sequence demo: pmf_node guiding a simulated operator through the
# paper's assembly a -> d with the follow_sequence action; writes
# test/out/demo_sequence.png and prints what it measured. Runs in a private
# network namespace.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash launch_scripts/setup.sh
PMF_NETNS=private launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && python test/demo_sequence.py'
