#!/usr/bin/env bash
# Try the running node (started by `bash launch_scripts/run.sh` in another
# terminal): joins its private network namespace, solves a task file
# (default: the painting task), activates it, streams a circle of master
# poses for a few seconds and prints what came back.
# Usage: bash launch_scripts/try.sh [TASK_FILE] [SECONDS]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
exec launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && python launch_scripts/try_client.py "$@"' bash "$@"
