"""scripts/batch_eval.py on a tiny grid: rows, plots, determinism, clear errors."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "batch_eval.py"
GRID = ["--policies", "tripod", "--heights", "0,0.05", "--paths", "1", "--robots", "standard,weak-leg",
        "--seeds", "0-1", "--max-steps", "4", "--quiet"]


def run(args, out):
    return subprocess.run([sys.executable, str(SCRIPT), *args, "--out", str(out)], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


def test_tiny_grid_rows_plots_and_same_seeds_same_rows(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    ra = run(GRID, a)
    assert ra.returncode == 0, ra.stderr
    rows = list(csv.DictReader(open(a / "results.csv")))
    # 1 policy x 2 heights x 1 density x 1 path x 2 robots x 2 seeds
    assert len(rows) == 8
    assert {(r["obstacle_height"], r["robot"], r["seed"]) for r in rows} == {
        (h, rob, s) for h in ("0.0", "0.05") for rob in ("standard", "weak-leg") for s in ("0", "1")}
    assert all(int(r["steps"]) <= 4 and float(r["mean_cross_track"]) >= 0 for r in rows)
    res = json.loads((a / "results.json").read_text())
    assert len(res["cells"]) == 4 and len(res["rows"]) == 8
    for name in res["plots"]:
        assert (a / name).stat().st_size > 1000
    assert "mean_cross_track_vs_height.png" in res["plots"]
    # the weak leg changes the walk
    by = {(r["obstacle_height"], r["robot"], r["seed"]): r for r in rows}
    assert by[("0.0", "standard", "0")]["return"] != by[("0.0", "weak-leg", "0")]["return"]
    rb = run(GRID, b)
    assert rb.returncode == 0, rb.stderr
    assert (a / "results.csv").read_text() == (b / "results.csv").read_text()


@pytest.mark.parametrize("bad, match", [
    (["--heights", "0,0.5"], "--heights"),
    (["--densities", "-1"], "--densities"),
    (["--paths", "7"], "--paths"),
    (["--robots", "spider"], "--robots"),
    (["--seeds", "x"], "--seeds"),
    (["--param-ramp", "-1"], "--param-ramp"),
    (["--policies", "dqn"], "unknown policy"),
    (["--policies", "sb3:no/such/model.zip"], "no such model file"),
])
def test_bad_grid_is_a_clear_error(tmp_path, bad, match):
    r = run(bad + ["--quiet"], tmp_path / "x")
    assert r.returncode == 2
    assert match in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x" / "results.csv").exists()


def test_ray_tasks_give_the_same_rows_as_the_local_run(tmp_path):
    pytest.importorskip("ray")
    grid = ["--policies", "tripod", "--heights", "0,0.05", "--paths", "1", "--robots", "standard",
            "--seeds", "0-1", "--max-steps", "3", "--quiet"]
    local = run(grid, tmp_path / "local")
    remote = run(grid + ["--address", "local"], tmp_path / "ray")
    assert local.returncode == 0 and remote.returncode == 0, remote.stderr[-2000:]
    a = (tmp_path / "local" / "results.csv").read_text()
    assert a == (tmp_path / "ray" / "results.csv").read_text() and len(a.splitlines()) == 5
