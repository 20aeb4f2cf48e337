#!/usr/bin/env bash
# The slave-safe target stream through a fold: examples/fold_stream (core
# only, no DDS) and its plot, test/out/fold_stream.png.
set -euo pipefail
cd "$(dirname "$0")/.."
. launch_scripts/env.sh
mkdir -p test/out
cargo run --release --locked --example fold_stream > test/out/fold_stream.csv
python test/plot_fold_stream.py test/out/fold_stream.csv
