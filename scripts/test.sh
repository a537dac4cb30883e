#!/usr/bin/env bash
# Every test: Rust (cargo test, release profile so rapier runs at speed) and Python (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== Rust tests"
cargo test --release --workspace
echo "== Python tests"
.venv/bin/python -m pytest -q tests
