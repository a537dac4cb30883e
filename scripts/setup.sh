#!/usr/bin/env bash
# One-time (idempotent) set-up on a fresh machine: the Rust release build and a Python venv in
# .venv holding the hexcpg package (editable, release extension) with the extras that the
# scripts and tests use (`hexcpg[scripts,test,rllib]`, declared in pyproject.toml). Every other
# script calls this first.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== building the Rust workspace (release)"
cargo build --release --workspace --quiet

if [ ! -x .venv/bin/python ]; then
  echo "== creating .venv"
  python3 -m venv .venv
fi
# The package's dependencies and extras are declared once, in pyproject.toml: install through
# them when that file changes (the stamp), otherwise only rebuild the extension.
stamp=.venv/.hexcpg-setup
want=$(sha1sum pyproject.toml | cut -c1-12)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "== installing hexcpg[scripts,test,rllib] into .venv (editable, release extension)"
  .venv/bin/python -m pip install --quiet --upgrade pip
  # maturin builds the extension; without build isolation it must be in the venv.
  .venv/bin/python -m pip install --quiet "maturin>=1.7,<2"
  .venv/bin/python -m pip install --quiet --no-build-isolation -e ".[scripts,test,rllib]"
  echo "$want" > "$stamp"
else
  echo "== installing the hexcpg Python package (editable, release extension)"
  .venv/bin/python -m pip install --quiet --no-build-isolation --no-deps -e .
fi
