#!/usr/bin/env bash
# The whole test suite, from a fresh clone: setup, then cargo fmt --check,
# clippy, cargo test, and the rclpy suite (pytest) with every DDS
# participant inside a private loopback-only network namespace.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
start=$(date +%s)
bash launch_scripts/setup.sh
step() { printf '\n== test: %s  (t = %ss)\n' "$*" "$(( $(date +%s) - start ))"; }
NODE=(--manifest-path src/node/Cargo.toml)
step "cargo fmt --check (the core, and the node crate with it)"
cargo fmt --all "${NODE[@]}" -- --check
step "the core crate depends on nothing of ROS or DDS"
ros_deps=$(cargo tree --locked --edges normal,build --prefix none | grep -E '^(rustdds|ros2-client|tokio|futures) ' || true)
[ -z "$ros_deps" ] || { echo "the core depends on: $ros_deps" >&2; exit 1; }
echo "none"
step "cargo clippy --all-targets -- -D warnings (core, node)"
cargo clippy --release --all-targets --locked -- -D warnings
cargo clippy --release --all-targets --locked "${NODE[@]}" -- -D warnings
step "core tests, no ROS: cargo test --release"
cargo test --release --locked
step "node crate tests: cargo test --release --manifest-path src/node/Cargo.toml"
cargo test --release --locked "${NODE[@]}"
step "rclpy suite (pytest) in a private network namespace"
PMF_NETNS=private launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && python -m pytest -q -p no:cacheprovider test'
echo
echo "all tests passed in $(( $(date +%s) - start )) s"
