#!/usr/bin/env bash
# Issue 28, rungs 2 -> 5 for one GA lever (or a candidate): the full 30-run sweep with the shipped
# library's GA settings plus the given flags, validated and trained as the shipped library was,
# then rung 5's selection episodes (seeds 1-4 x 50 runs x paths 1-3, course) for the PGM, the
# oracle and the tuned tripod on the same episodes. Everything goes to work/NAME/ (committed
# while it runs, removed when its numbers are logged); a stopped run resumes from its checkpoint.
# The per-episode outcomes (and the GA command) are kept in docs/data/levers/ for
# scripts/levers_table.py.
#
#   bash scripts/lever_sweep.sh NAME [GA FLAGS...]
#   VALIDATE_FLAGS="--add-tripod tuned" bash scripts/lever_sweep.sh NAME ...   # rung 4 on top
#   TRAIN_FLAGS="--descriptor obstacle-ahead" bash scripts/lever_sweep.sh NAME ...   # rung 3
#   EVAL_FLAGS="--pgm-records" bash scripts/lever_sweep.sh NAME ...   # the PGM controller's options
#   DATASET=policy/data/ga_dataset.json bash scripts/lever_sweep.sh NAME   # no GA: this library
#                                   # (already validated: validated again only with VALIDATE_FLAGS)
#   bash scripts/lever_sweep.sh shipped --selection-only   # the shipped library's PGM and oracle
#
# HEXCPG (default target/release/hexcpg) and THREADS (default 1) as in the other scripts.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${HEXCPG:-target/release/hexcpg}
threads=${THREADS:-1}
name=${1:?usage: lever_sweep.sh NAME [GA FLAGS...]}
shift
d=work/$name
mkdir -p "$d"
# The selection episodes: the report (--json) and the per-episode outcomes (outcomes.json, for
# pairing two runs), the 1 Hz trajectories left out.
selection() {
  [ -f $d/outcomes.json ] && return 0
  # shellcheck disable=SC2086
  $bin evaluate --seeds 1-4 --runs 50 --terrains nonflat "$@" ${EVAL_FLAGS:-} --threads "$threads" --json --out $d/eval > $d/selection.json
  python3 scripts/outcomes.py $d/eval/results.json $d/outcomes.json
  rm -rf $d/eval
  mkdir -p docs/data/levers
  cp $d/outcomes.json docs/data/levers/$name.outcomes.json
  [ ! -f $d/command.txt ] || cp $d/command.txt docs/data/levers/$name.command.txt
}
if [ "${1:-}" = "--selection-only" ]; then
  selection --controllers pgm,oracle
  echo "== $name selection done"
  exit 0
fi
if [ -n "${DATASET:-}" ]; then
  echo "library $DATASET (no GA)" > $d/command.txt
  [ -f $d/ga.json ] || cp "$DATASET" $d/ga.json
  [ -n "${VALIDATE_FLAGS:-}" ] || { [ -f $d/ga_v.json ] || cp "$DATASET" $d/ga_v.json; }
else
  echo "$bin ga --population 16 --generations 10 --fields 6 --seconds 12 --fall-penalty 4 --seed 0 $*" > $d/command.txt
  resume=""; [ -f $d/ga-checkpoint.json ] && resume="--resume"
  [ -f $d/ga.json ] || $bin ga --population 16 --generations 10 --fields 6 --seconds 12 --fall-penalty 4 --seed 0 "$@" \
    --out $d/ga.json --checkpoint $d $resume --threads "$threads" --quiet --json > $d/ga_report.json
fi
[ -z "${VALIDATE_FLAGS:-}" ] || echo "validate ${VALIDATE_FLAGS}" >> $d/command.txt
[ -z "${TRAIN_FLAGS:-}" ] || echo "train ${TRAIN_FLAGS}" >> $d/command.txt
[ -z "${EVAL_FLAGS:-}" ] || echo "evaluate ${EVAL_FLAGS}" >> $d/command.txt
# shellcheck disable=SC2086
[ -f $d/ga_v.json ] || $bin validate --dataset $d/ga.json ${VALIDATE_FLAGS:-} --out $d/ga_v.json --fields 4 --seconds 20 \
  --threads "$threads" --quiet --json > $d/validate.json
# shellcheck disable=SC2086
[ -f $d/pgm.json ] || $bin train --dataset $d/ga_v.json ${TRAIN_FLAGS:-} --out $d/pgm.json --json > $d/train.json
selection --controllers pgm,oracle,tuned-tripod --model $d/pgm.json --dataset $d/ga_v.json
echo "== $name done"
