"""The soak's short version: ``scripts/soak.py`` over 40,000 physics steps (the long run's
figures are in docs/results.md, "Robustness", from docs/data/soak.json)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_short_soak_keeps_every_value_finite_and_memory_bounded(tmp_path):
    out = tmp_path / "soak.json"
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "soak.py"), "--physics-steps", "40000", "--quiet",
                        "--max-rss-growth-mb", "200", "--json", str(out)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    rep = json.loads(out.read_text())
    assert rep["physics_steps"] >= 40000 and rep["resets"] >= 20
    assert rep["env_steps"] > 0 and rep["vector_env_steps"] > 0
