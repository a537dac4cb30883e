#!/usr/bin/env bash
# Issue 28 rung 2 -> 5 for one lever: the full sweep with longer rollouts (--fields 3 --seconds 24,
# otherwise the shipped settings), validated and trained as shipped, then the selection episodes.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${HEXCPG:-target/release/hexcpg}
d=work/long
resume=""; [ -f $d/ga-checkpoint.json ] && resume="--resume"
[ -f $d/ga.json ] || $bin ga --population 16 --generations 10 --fields 3 --seconds 24 --fall-penalty 4 --seed 0 \
  --out $d/ga.json --checkpoint $d $resume --threads ${THREADS:-1} --quiet --json > $d/ga_report.json
[ -f $d/ga_v.json ] || $bin validate --dataset $d/ga.json --out $d/ga_v.json --fields 4 --seconds 20 --threads ${THREADS:-1} --quiet --json > $d/validate.json
[ -f $d/pgm.json ] || $bin train --dataset $d/ga_v.json --out $d/pgm.json --json > $d/train.json
[ -f $d/selection.json ] || $bin evaluate --seeds 1-4 --runs 50 --terrains nonflat --controllers pgm,oracle,tuned-tripod \
  --model $d/pgm.json --dataset $d/ga_v.json --threads ${THREADS:-1} --json > $d/selection.json
echo "== long done"
