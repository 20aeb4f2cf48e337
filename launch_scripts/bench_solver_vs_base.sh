#!/usr/bin/env bash
# The solver's criterion rows on this tree and on a base commit (default:
# the main before this step; pass another as $1), taken in
# turns, twice each (base, this, base, this), in the same run: the same
# benches/solver.rs and task files (this tree's, copied into the base's
# worktree). $2: a criterion filter (default: the solve rows). Reports
# figures, asserts nothing.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BASE="${1:-42163b6}"
FILTER="${2:-solve/}"
WT="$(mktemp -d)/base"
git worktree add -q --detach "$WT" "$BASE"
trap 'git worktree remove --force "$WT"' EXIT
cp benches/solver.rs "$WT/benches/solver.rs"
cp config/tasks/*.yaml "$WT/config/tasks/"
mkdir -p "$WT/benches/tasks"
cp benches/tasks/*.yaml "$WT/benches/tasks/"
run() {
  (cd "$1" && CARGO_TARGET_DIR="$ROOT/target/bench-$2" cargo bench --bench solver -- \
    --warm-up-time 1 --measurement-time 3 "$FILTER" 2>/dev/null |
    grep -E '^solve|time:' | paste - - | sed -E "s/^/[$2] /; s/ +/ /g")
}
for round in 1 2; do
  run "$WT" base
  run "$ROOT" this
done
