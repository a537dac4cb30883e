#!/usr/bin/env bash
# One-time (idempotent) set-up on a fresh machine, in one of two sizes:
#
#   bash scripts/setup.sh main   the main job's: the `hexcpg` program (release, without the
#                                server) and a venv in .venv with matplotlib, all that the
#                                evaluation's plots (scripts/plot_eval.py) import; no extension
#                                build, no torch, Ray or MuJoCo
#   bash scripts/setup.sh        everything: the whole Rust workspace (release) and the package
#                                with the extras scripts/ and tests/ use
#                                (`hexcpg[scripts,test,rllib,server]`, declared in pyproject.toml)
#
# The package is installed editable with a release extension (maturin). The venv remembers what
# it holds (.venv/.hexcpg-setup: pyproject.toml's hash and the extras), so a later full set-up
# adds the extras and a main set-up after a full one installs nothing new.
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-full}
case "$size" in
  main) extras="" ;;
  full) extras="[scripts,test,rllib,server]" ;;
  *) echo "error: setup.sh: size must be main or full, got $size" >&2; exit 2 ;;
esac

if [ "$size" = main ]; then
  echo "== building the hexcpg program (release)"
  # Without the `serve` feature: the evaluation needs no gRPC server (tonic, tokio, rustls).
  cargo build --release --quiet -p hexcpg-cli --no-default-features --bin hexcpg
else
  echo "== building the Rust workspace (release)"
  cargo build --release --workspace --quiet
fi

if [ ! -x .venv/bin/python ]; then
  echo "== creating .venv"
  python3 -m venv .venv
fi
stamp=.venv/.hexcpg-setup
hash=$(sha1sum pyproject.toml | cut -c1-12)
have=$(cat "$stamp" 2>/dev/null || true)
# What the venv holds now: "HASH full", "HASH main", or nothing.
if [ "$size" = main ]; then
  # The plots need matplotlib only; a venv set up in full already has it.
  if ! .venv/bin/python -c "import matplotlib" 2>/dev/null; then
    echo "== installing matplotlib into .venv (the plots)"
    .venv/bin/python -m pip install --quiet "matplotlib>=3.8"
  fi
  [ "$have" = "$hash full" ] || echo "$hash main" > "$stamp"
elif [ "$have" = "$hash full" ]; then
  echo "== installing the hexcpg Python package (editable, release extension)"
  .venv/bin/python -m pip install --quiet --no-build-isolation --no-deps -e .
else
  echo "== installing hexcpg$extras into .venv (editable, release extension)"
  .venv/bin/python -m pip install --quiet --upgrade pip
  # maturin builds the extension; without build isolation it must be in the venv.
  .venv/bin/python -m pip install --quiet "maturin>=1.7,<2"
  .venv/bin/python -m pip install --quiet --no-build-isolation -e ".$extras"
  echo "$hash $size" > "$stamp"
fi
