#!/usr/bin/env bash
# The main job on its embedded defaults: set up, walk the tripod (step height 0.10 m) for 20 s
# over a seeded field of 0.05 m obstacles, print the summary and draw the body's path over the
# terrain as results/demo/rollout.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p results/demo
cat > results/demo/params.json <<'JSON'
{"a1": 0.08, "a2": 0.08, "b": 0.10, "h": 0.20, "k": [3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793]}
JSON
./target/release/hexcpg rollout --params results/demo/params.json --terrain obstacles \
  --obstacle-height 0.05 --seconds 20 --seed 0 --trace results/demo/rollout.json
.venv/bin/python scripts/plot_rollout.py results/demo/rollout.json results/demo/rollout.png
