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
step "cargo fmt --check"
cargo fmt --all -- --check
step "cargo clippy --all-targets -- -D warnings"
cargo clippy --release --all-targets --locked -- -D warnings
step "core without ROS: cargo test --no-default-features"
cargo test --release --locked --no-default-features --lib --test oracle --test paper_examples --test incompatible --test no_alloc
step "cargo test (all)"
cargo test --release --locked
step "rclpy suite (pytest) in a private network namespace"
PMF_NETNS=private launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && python -m pytest -q -p no:cacheprovider test'
echo
echo "all tests passed in $(( $(date +%s) - start )) s"
