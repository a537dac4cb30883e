#!/usr/bin/env bash
# The main job: set up what it needs (the hexcpg program and the package's own dependencies;
# `scripts/setup.sh main`), then run the paper's evaluation on the shipped PGM model, GA dataset
# and tuned tripod (embedded in the binary): 3 paths x 2 terrains x 10 runs for the PGM, the
# tripod, the tuned tripod and the GA-lookup oracle. Prints Tables I-III beside the paper's figures, writes
# results/evaluation/results.json and the plots figure7_flat.png / figure8_nonflat.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh main
mkdir -p results/evaluation
./target/release/hexcpg evaluate --out results/evaluation "$@"
