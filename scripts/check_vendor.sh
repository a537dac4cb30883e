#!/usr/bin/env bash
# The rapier fork kept honest: rebuilds vendor/rapier3d from crates.io's rapier3d 0.36.1 (checked
# against its SHA-256) and docs/rapier3d-0.36.1.patch, and fails on any difference, file or byte.
# Usage: bash scripts/check_vendor.sh [VENDOR_DIR]   (default vendor/rapier3d)
# The .crate comes from cargo's registry cache when it is there, else from static.crates.io.
set -euo pipefail
cd "$(dirname "$0")/.."
vendor=${1:-vendor/rapier3d}
sha=033e2edc815d61ab97bd74ed5d1cbea5ebe575218774a7cfedbd3551f0033317
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
crate="$tmp/rapier3d-0.36.1.crate"
cached=$(ls "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/*/rapier3d-0.36.1.crate 2>/dev/null | head -n 1 || true)
if [ -n "$cached" ]; then
  cp "$cached" "$crate"
else
  curl -sSfL --retry 3 https://static.crates.io/crates/rapier3d/rapier3d-0.36.1.crate -o "$crate"
fi
echo "$sha  $crate" | sha256sum -c --quiet - || { echo "check_vendor: the downloaded crate is not crates.io's rapier3d 0.36.1" >&2; exit 1; }
tar -xzf "$crate" -C "$tmp"
(cd "$tmp/rapier3d-0.36.1" && patch -p1 --quiet --no-backup-if-mismatch < "$OLDPWD/docs/rapier3d-0.36.1.patch")
# The vendored tree may hold a build folder of its own (cargo test of the patch's tests); nothing else.
if ! diff -r --exclude=target "$tmp/rapier3d-0.36.1" "$vendor"; then
  echo "check_vendor: $vendor is not crates.io's rapier3d 0.36.1 plus docs/rapier3d-0.36.1.patch" >&2
  exit 1
fi
echo "check_vendor: $vendor = rapier3d 0.36.1 + docs/rapier3d-0.36.1.patch"
