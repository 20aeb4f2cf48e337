#!/usr/bin/env bash
# Benchmarks (report figures, assert nothing): criterion benches of the
# solver and the guidance step, then the end-to-end guidance benchmark
# (loop rate/jitter at 1 kHz and 5 kHz, master → target latency vs a
# pure-Python rclpy echo baseline), and both transports side by side (DDS,
# Zenoh: test/bench_zenoh.py), inside a private network namespace.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash launch_scripts/setup.sh
cargo build --release --locked --manifest-path src/node/Cargo.toml --example latency_probe
cargo bench --locked --bench solver --bench guidance -- --warm-up-time 1 --measurement-time 3
PMF_NETNS=private launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && python test/bench_guidance.py'
PMF_NETNS=private launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && python test/bench_zenoh.py'
