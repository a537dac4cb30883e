#!/usr/bin/env bash
# The main job: set up, then run the paper's evaluation on the shipped PGM model and GA dataset
# (embedded in the binary): 3 paths x 2 terrains x 10 runs for the PGM, the tripod baseline and
# the oracle. Prints Tables I-III beside the paper's figures, writes
# results/evaluation/results.json and the plots figure7_flat.png / figure8_nonflat.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p results/evaluation
./target/release/hexcpg evaluate --out results/evaluation "$@"
