#!/usr/bin/env bash
# The guidance step's criterion rows on this tree and on a base commit
# (default: the previous main, HEAD's first parent before #25's stream:
# pass another as $1), one after the other in the same run: the same
# benches/guidance.rs, with the one field the base's Input lacks removed.
# Reports figures, asserts nothing.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BASE="${1:-949457a}"
WT="$(mktemp -d)/base"
git worktree add -q --detach "$WT" "$BASE"
trap 'git worktree remove --force "$WT"' EXIT
grep -v "advance: true," benches/guidance.rs > "$WT/benches/guidance.rs"
run() {
  (cd "$1" && CARGO_TARGET_DIR="$ROOT/target/bench-$2" cargo bench --bench guidance -- \
    --warm-up-time 1 --measurement-time 3 'guidance/step' 2>/dev/null |
    grep -E '^guidance/step|time:' | paste - - | sed -E "s/^/[$2] /; s/ +/ /g")
}
run "$WT" base
run "$ROOT" this
