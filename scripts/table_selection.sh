#!/usr/bin/env bash
# Issue 35, steps 3 and 4 (docs/protocol.md, 2026-12-23): the fitted table's records for a PGM
# (`hexcpg table-records`, alone and after the shipped GA library's), the two PGMs trained on
# them (the shipped model's settings, `--descriptor obstacle-ahead`), then the 600 selection
# episodes (seeds 1-4 x 50 runs x paths 1-3, course) of the table, each PGM and the tuned tripod,
# paired and judged by the registered rule (scripts/selection_rule.py ->
# docs/data/table_selection.json, the per-episode outcomes in docs/data/table_selection/). Work
# files (records, models, reports) go to work/table-selection/ (removed when logged);
# a step whose output exists is not run again.
#
#   bash scripts/table_selection.sh [TABLE.json]     # default docs/data/fit_table.json
#
# HEXCPG (default target/release/hexcpg) and THREADS (default 0: one per core).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${HEXCPG:-target/release/hexcpg}
threads=${THREADS:-0}
py=${PYTHON:-.venv/bin/python}
table=${1:-docs/data/fit_table.json}
d=work/table-selection
o=docs/data/table_selection   # the per-episode outcomes, kept for pairing
mkdir -p $d $o
[ -f $d/table_records.json ] || $bin table-records --table "$table" --out $d/table_records.json
[ -f $d/table_ga_records.json ] || $bin table-records --table "$table" --with policy/data/ga_dataset.json \
  --out $d/table_ga_records.json
for m in table table_ga; do
  [ -f $d/pgm_$m.json ] || $bin train --dataset $d/${m}_records.json --descriptor obstacle-ahead --seed 0 \
    --out $d/pgm_$m.json --threads "$threads" --quiet --json > $d/train_$m.json
done
sel="--seeds 1-4 --runs 50 --paths 1,2,3 --terrains nonflat --threads $threads --quiet --json"
run() {  # NAME EVALUATE-FLAGS...
  local name=$1; shift
  [ -f $o/$name.outcomes.json ] && return 0
  # shellcheck disable=SC2086
  $bin evaluate "$@" $sel --out $d/eval_$name > $d/eval_$name.json
  python3 scripts/outcomes.py $d/eval_$name/results.json $o/$name.outcomes.json
  rm -rf $d/eval_$name
}
run table --controllers oracle,tuned-tripod --dataset "$table"
run pgm_table --controllers pgm --model $d/pgm_table.json --dataset $d/table_records.json
run pgm_table_ga --controllers pgm --model $d/pgm_table_ga.json --dataset $d/table_ga_records.json
$py scripts/selection_rule.py \
  --baseline "tuned tripod=$o/table.outcomes.json:tuned-tripod" \
  --candidate "table=$o/table.outcomes.json:oracle" \
  --candidate "pgm-table=$o/pgm_table.outcomes.json:pgm" \
  --candidate "pgm-table-ga=$o/pgm_table_ga.outcomes.json:pgm" \
  --episodes "selection: seeds 1-4 x 50 runs x paths 1-3, course (600 episodes; the fit's two splits, so the table's counts are fitted-on)" \
  --command "bash scripts/table_selection.sh $table (work files: $d)" \
  --out docs/data/table_selection.json
