#!/usr/bin/env bash
# Issue 28 rung 2: each GA lever alone on the screening conditions (protocol.md, 2026-12-21), then
# every variant's records and the tripods through `hexcpg diagnose --seed 1`. Resumable: a
# variant whose dataset exists is skipped; the GA checkpoints into work/screen/<variant>/.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${HEXCPG:-target/release/hexcpg}
common="--heights 0.05,0.1 --curvatures 0,0.4 --population 16 --generations 10 --fall-penalty 4 --seed 0 --threads 1 --quiet"
declare -A extra=(
  [base]="--fields 6 --seconds 12"
  [survival]="--fields 6 --seconds 12 --objective survival --stall-seconds 3"
  [pooled]="--fields 6 --seconds 12 --pooled --fresh-fields"
  [warm]="--fields 6 --seconds 12 --warm-start tuned"
  [long]="--fields 3 --seconds 24"
  [survival10]="--fields 6 --seconds 12 --objective survival --stall-seconds 10"
)
for v in base survival pooled warm long survival10; do
  out=work/screen/$v.json
  if [ ! -f "$out" ]; then
    mkdir -p work/screen/$v
    resume=""
    if [ -f work/screen/$v/ga-checkpoint.json ]; then resume="--resume"; fi
    echo "== ga $v: $bin ga $common ${extra[$v]}"
    $bin ga $common ${extra[$v]} --out "$out" --checkpoint work/screen/$v $resume --json > work/screen/$v.ga.json
  fi
  if [ ! -f work/screen/$v.diagnosis.json ]; then
    echo "== diagnose $v"
    $bin diagnose --dataset "$out" --seed 1 --stall-seconds 10 --heights 0.05,0.1 --curvatures 0,0.4 --threads 1 --quiet --json > work/screen/$v.diagnosis.json.tmp
    mv work/screen/$v.diagnosis.json.tmp work/screen/$v.diagnosis.json
  fi
done
echo "== screening done"
