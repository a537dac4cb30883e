#!/usr/bin/env bash
# Issue 28 rung 4: the shipped library with the tuned tripod's law as a record in every GA run,
# validated as the shipped library was, a PGM trained on it with the shipped defaults, then
# rung 5's selection episodes (seeds 1-4 x 50 runs x paths 1-3, course) for the PGM, the oracle
# and the tuned tripod on the same episodes.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${HEXCPG:-target/release/hexcpg}
d=work/r4
mkdir -p $d
[ -f $d/ga_tripod.json ] || $bin validate --dataset policy/data/ga_dataset.json --add-tripod tuned \
  --out $d/ga_tripod.json --fields 4 --seconds 20 --threads 1 --quiet --json > $d/validate.json
[ -f $d/pgm_tripod.json ] || $bin train --dataset $d/ga_tripod.json --out $d/pgm_tripod.json --json > $d/train.json
[ -f $d/selection.json ] || $bin evaluate --seeds 1-4 --runs 50 --terrains nonflat \
  --controllers pgm,oracle,tuned-tripod --model $d/pgm_tripod.json --dataset $d/ga_tripod.json \
  --threads 1 --json > $d/selection.json
echo "== rung 4 done"
