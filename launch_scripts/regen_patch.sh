#!/usr/bin/env bash
# For a developer changing a patched dependency: writes
# launch_scripts/NAME-VERSION.patch from the edited copy in .deps/ against the
# crate as crates.io ships it (cargo's registry cache), so patch_deps.sh makes
# the same copy in a fresh clone. Usage: launch_scripts/regen_patch.sh rustdds 0.15.1
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
name=$1 version=$2
crate_name="$name-$version"
crate=$(find "${CARGO_HOME:-$HOME/.cargo}/registry/cache" -name "$crate_name.crate" | head -1)
[ -n "$crate" ] || { echo "$crate_name.crate is not in cargo's cache (run setup.sh)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
tar -xzf "$crate" -C "$tmp"
mv "$tmp/$crate_name" "$tmp/a"
cp -r "$ROOT/.deps/$crate_name" "$tmp/b"
rm -f "$tmp/b/.pmf-patch" "$tmp/a/.cargo-ok" "$tmp/b/.cargo-ok"
out="$ROOT/launch_scripts/$crate_name.patch"
(cd "$tmp" && git diff --no-index --no-prefix --src-prefix=a/ --dst-prefix=b/ a b || true) \
  | sed -e 's#^--- a/a/#--- a/#' -e 's#^+++ b/b/#+++ b/#' -e 's#^diff --git a/a/\(.*\) b/b/#diff --git a/\1 b/#' \
  | grep -v '^diff --git\|^index ' > "$out"
# the patched copy matches the new patch file
sha256sum "$out" | cut -d' ' -f1 > "$ROOT/.deps/$crate_name/.pmf-patch"
echo "$out: $(grep -c '^+++ ' "$out") files"
