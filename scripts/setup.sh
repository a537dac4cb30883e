#!/usr/bin/env bash
# One-time (idempotent) set-up on a fresh machine: the Rust release build and a Python venv in
# .venv with the packages that the scripts and tests use. Every other script calls this first.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== building the Rust workspace (release)"
cargo build --release --workspace --quiet

if [ ! -x .venv/bin/python ]; then
  echo "== creating .venv"
  python3 -m venv .venv
fi
stamp=.venv/.hexcpg-setup
want=$(cat scripts/requirements.txt | sha1sum | cut -c1-12)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "== installing Python packages (scripts/requirements.txt)"
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -r scripts/requirements.txt
  echo "$want" > "$stamp"
fi
echo "== installing the hexcpg Python package (editable, release extension)"
.venv/bin/python -m pip install --quiet --no-build-isolation -e .
