"""scripts/benchmark.py --smoke (tiny RL budgets, 1 path, 1 run per terrain) and the shipped results."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "benchmark.py"
sys.path.insert(0, str(ROOT / "scripts"))


def _missing():
    import hexcpg

    need = {"hexcpg._core.evaluation_episodes": hasattr(hexcpg._core, "evaluation_episodes"),
            "target/release/hexcpg": (ROOT / "target" / "release" / "hexcpg").is_file()}
    return [k for k, ok in need.items() if not ok]


@pytest.mark.skipif(bool(_missing()), reason=f"this build lacks {_missing()}")
def test_smoke_benchmark_runs_all_controllers_and_writes_json_and_png(tmp_path):
    r = subprocess.run([sys.executable, str(SCRIPT), "--smoke", "--quiet", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-4000:]
    res = json.loads((tmp_path / "benchmark.json").read_text())
    assert res["controllers"] == ["pgm", "ppo", "sac", "tripod", "tuned-tripod", "oracle"]
    assert res["protocol"]["episodes"] == 2 and res["cells"] == [["flat", 1], ["nonflat", 1]]
    for name in res["controllers"]:
        rows = res["episodes"][name]
        assert len(rows) == 2 and {r["terrain"] for r in rows} == {"flat", "nonflat"}
        agg = res["aggregates"][name]["all"]
        assert agg["runs"] == 2 and 0 <= agg["successes"] <= 2 and agg["mean_cross_track_m"] >= 0
        assert res["cost"][name]["online_ms"] > 0
        # every metric table has this controller's row, as printed
        assert f"| {name} |" in r.stdout
    for algo in ("ppo", "sac"):
        assert res["rl_training"][algo]["env_steps"] >= 128
        assert (tmp_path / "rl" / f"{algo}-seed0" / "model.zip").is_file()
        assert (tmp_path / "rl" / f"{algo}-seed0" / "progress.csv").is_file()
    assert (tmp_path / "benchmark.png").stat().st_size > 5000
    for title in ("mean cross-track error", "successes", "time to goal", "falls", "cost"):
        assert title in r.stdout
    assert res["tables"] in r.stdout
    # The comparison against the PGM: every controller's interval, every other one paired with it
    # on the same episodes (one per terrain here).
    for t in ("flat", "nonflat"):
        comp = res["comparison"][t]
        assert set(comp["summary"]) == set(res["controllers"])
        assert set(comp["vs_pgm"]) == set(res["controllers"]) - {"pgm"}
        for name, v in comp["vs_pgm"].items():
            assert v["episodes"] == 1 and v["pgm_only"] + v["other_only"] <= 1
            assert 0 < v["mcnemar_p"] <= 1
        lo, hi = comp["summary"]["pgm"]["success_ci95"]
        assert 0 <= lo <= hi <= 1


def test_bad_arguments_are_clear_errors(tmp_path):
    for bad, match in [(["--controllers", "dqn"], "--controllers"), (["--paths", "4"], "--paths"),
                       (["--terrains", "moon"], "--terrains"), (["--runs", "0"], "--runs")]:
        r = subprocess.run([sys.executable, str(SCRIPT), *bad, "--out", str(tmp_path)], capture_output=True,
                           text=True, timeout=120, cwd=ROOT)
        assert r.returncode == 2 and match in r.stderr and "Traceback" not in r.stderr, (bad, r.stderr)


@pytest.mark.parametrize("name", ["benchmark.json", "benchmark_weakleg.json"])
def test_shipped_results_match_their_printed_tables(name):
    import benchmark

    shipped = ROOT / "docs" / name
    res = json.loads(shipped.read_text())
    # The tables are a pure function of the stored aggregates and costs...
    assert benchmark.render_tables(res) == res["tables"]
    # ... and the aggregates of the stored per-episode rows.
    for name in res["controllers"]:
        rows = res["episodes"][name]
        assert benchmark.aggregate(rows) == res["aggregates"][name]["all"]
        assert len(rows) == res["protocol"]["episodes"] == 60
    assert shipped.stat().st_size < 200_000
    printed = shipped.with_suffix(".txt")
    if printed.exists():  # the command's output, as shipped beside the JSON
        assert res["tables"] in printed.read_text()
