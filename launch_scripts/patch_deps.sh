#!/usr/bin/env bash
# Makes .deps/rustdds-0.15.1: the rustdds crate from crates.io (checksum
# checked) with launch_scripts/rustdds-0.15.1.patch applied. Cargo.toml's
# [patch.crates-io] builds against it, so run this (setup.sh does) before
# the first cargo command in a fresh clone. Idempotent: quick when the
# patched copy matches the patch file.
#
# What the patch changes (README, "Reliability"), each marked "pmf:":
#  - a DATA_FRAG's inline QoS was written with a stray byte, so every
#    fragmented service reply (> ~64 kB: replies carry the request's sample
#    identity as inline QoS) was malformed and stalled the client's reader;
#  - 8 kB fragments instead of 256 B, so repairing a lost datagram takes
#    milliseconds, not seconds;
#  - a topic without resource limits keeps its history depth of samples,
#    not 64 (taken samples stay cached: 64 large requests held ~450 MB).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
NAME=rustdds-0.15.1
SHA256=42683a88b9dc025d7d45771b88d20846443b4901ec4b045ca78b8dd316ab616f
PATCH="$ROOT/launch_scripts/$NAME.patch"
DEST="$ROOT/.deps/$NAME"
stamp=$(sha256sum "$PATCH" | cut -d' ' -f1)
if [ "$(cat "$DEST/.pmf-patch" 2>/dev/null)" = "$stamp" ]; then
  echo "$NAME: patched copy up to date"
  exit 0
fi

cargo_home="${CARGO_HOME:-$HOME/.cargo}"
find_crate() { find "$cargo_home/registry/cache" -name "$NAME.crate" 2>/dev/null | head -1 || true; }
crate=$(find_crate)
if [ -z "$crate" ]; then
  # Let cargo download it (through whatever registry configuration this
  # machine has) in a throwaway package.
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  mkdir -p "$tmp/src" && touch "$tmp/src/lib.rs"
  printf '[package]\nname = "fetch-rustdds"\nversion = "0.0.0"\nedition = "2021"\n[dependencies]\nrustdds = "=0.15.1"\n' > "$tmp/Cargo.toml"
  cargo fetch --quiet --manifest-path "$tmp/Cargo.toml"
  crate=$(find_crate)
fi
[ -n "$crate" ] || { echo "$NAME: crate not found after cargo fetch" >&2; exit 1; }
echo "$SHA256  $crate" | sha256sum --check --quiet || { echo "$NAME: checksum mismatch for $crate" >&2; exit 1; }

rm -rf "$DEST"
mkdir -p "$ROOT/.deps"
tar -xzf "$crate" -C "$ROOT/.deps"
patch --quiet --directory "$DEST" -p1 < "$PATCH"
echo "$stamp" > "$DEST/.pmf-patch"
echo "$NAME: unpacked from $crate and patched"
