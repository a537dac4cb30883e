"""scripts/benchmark.py --smoke (tiny RL budgets, 1 path, 1 run per terrain) and the shipped results."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "benchmark.py"
sys.path.insert(0, str(ROOT / "scripts"))


def _assert_close(got, want, where="comparison"):
    """`got` equals `want` key for key; floats to 1e-12 relative, everything else exactly."""
    assert type(got) is type(want) or {type(got), type(want)} == {int, float}, where
    if isinstance(want, dict):
        assert got.keys() == want.keys(), where
        for k in want:
            _assert_close(got[k], want[k], f"{where}/{k}")
    elif isinstance(want, list):
        assert len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want)):
            _assert_close(g, w, f"{where}[{i}]")
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-12, abs=1e-15, nan_ok=True), where
    else:
        assert got == want, where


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
    assert (tmp_path / "comparison.png").stat().st_size > 5000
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
            # the paired success-rate difference is (c - b) / n
            assert v["success_difference"]["value"] == (v["other_only"] - v["pgm_only"]) / v["episodes"]
        lo, hi = comp["summary"]["pgm"]["success_ci95"]
        assert 0 <= lo <= hi <= 1


def test_rescore_recomputes_the_comparison_from_the_stored_rows(tmp_path):
    import benchmark

    src = json.loads((ROOT / "docs" / "data" / "benchmark_heldout.json").read_text())
    # a small file of the same format: the first 40 rows of each terrain of three controllers
    names = ["pgm", "tripod", "ppo"]
    rows = {n: [r for t in src["protocol"]["terrains"] for r in [r for r in src["episodes"][n] if r["terrain"] == t][:40]]
            for n in names}
    res = {**src, "controllers": names, "episodes": rows, "comparison": {}, "tables": "stale"}
    res["aggregates"] = {n: src["aggregates"][n] for n in names}
    res["cost"] = {n: src["cost"][n] for n in names}
    path = tmp_path / "benchmark.json"
    path.write_text(json.dumps(res))
    r = subprocess.run([sys.executable, str(SCRIPT), "--rescore", str(path)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(path.read_text())
    assert got["comparison"] == json.loads(json.dumps(benchmark.compare(rows, names, src["protocol"]["terrains"])))
    assert got["tables"] == benchmark.render_tables(got) and got["tables"] in r.stdout
    assert got["rescore_command"].startswith("scripts/benchmark.py --rescore")
    assert (tmp_path / "comparison.png").stat().st_size > 5000
    flat = got["comparison"]["flat"]["vs_pgm"]["tripod"]
    assert flat["episodes"] == 40
    key = lambda r: (r["path"], r["seed"], r["run"])  # noqa: E731
    tripod = {key(r): r["success"] for r in rows["tripod"] if r["terrain"] == "flat"}
    b = sum(r["success"] and not tripod[key(r)] for r in rows["pgm"] if r["terrain"] == "flat" and key(r) in tripod)
    assert flat["pgm_only"] == b
    # a file without per-episode rows is a clear error
    (tmp_path / "bad.json").write_text("{}")
    r = subprocess.run([sys.executable, str(SCRIPT), "--rescore", str(tmp_path / "bad.json")], capture_output=True,
                       text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 2 and "--rescore" in r.stderr and "Traceback" not in r.stderr


def test_merge_adds_replaces_and_reproduces_controllers():
    import benchmark

    src = json.loads((ROOT / "docs" / "data" / "benchmark_heldout.json").read_text())

    def part(names, **changed):
        out = {**src, "controllers": list(names), "command": "scripts/benchmark.py --new"}
        for key in ("episodes", "aggregates", "cost"):
            out[key] = {n: changed.get(key, {}).get(n, src[key][n]) for n in names}
        out["rl_training"] = {n: src["rl_training"][n] for n in names if n in src["rl_training"]}
        return out

    base = part(["pgm", "tripod"])
    flipped = [dict(r, success=not r["success"]) for r in src["episodes"]["tripod"]]
    new = part(["pgm", "tripod", "ppo"], episodes={"tripod": flipped})
    got = benchmark.merge(base, new)
    assert got["merged"][-1] == {"command": "scripts/benchmark.py --new", "reproduced": ["pgm"],
                                 "replaced": ["tripod"], "added": ["ppo"]}
    assert got["controllers"] == ["pgm", "tripod", "ppo"] and got["episodes"]["tripod"] == flipped
    assert got["comparison"] == benchmark.compare(got["episodes"], got["controllers"], src["protocol"]["terrains"])
    assert got["tables"] == benchmark.render_tables(got)
    # flipping every tripod outcome: "only the PGM" becomes "both succeeded" in the original
    key = lambda r: (r["terrain"], r["path"], r["seed"], r["run"])  # noqa: E731
    tripod = {key(r): r["success"] for r in src["episodes"]["tripod"]}
    both = sum(r["success"] and tripod[key(r)] for r in src["episodes"]["pgm"] if r["terrain"] == "nonflat")
    assert got["comparison"]["nonflat"]["vs_pgm"]["tripod"]["pgm_only"] == both
    assert base["controllers"] == ["pgm", "tripod"], "merge must not change its input"
    other = {**new, "protocol": {**new["protocol"], "runs": 10}}
    with pytest.raises(SystemExit, match="--merge"):
        benchmark.merge(base, other)


def test_bad_arguments_are_clear_errors(tmp_path):
    for bad, match in [(["--controllers", "dqn"], "--controllers"), (["--paths", "4"], "--paths"),
                       (["--terrains", "moon"], "--terrains"), (["--runs", "0"], "--runs"),
                       (["--docs", "README.md"], "--docs")]:
        r = subprocess.run([sys.executable, str(SCRIPT), *bad, "--out", str(tmp_path)], capture_output=True,
                           text=True, timeout=120, cwd=ROOT)
        assert r.returncode == 2 and match in r.stderr and "Traceback" not in r.stderr, (bad, r.stderr)


@pytest.mark.parametrize("name", ["benchmark.json", "benchmark_weakleg.json"])
def test_shipped_results_match_their_printed_tables(name):
    import benchmark

    shipped = ROOT / "docs" / "data" / name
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


@pytest.mark.parametrize("name,robot", [("benchmark_heldout.json", "standard"),
                                        ("benchmark_heldout_weakleg.json", "weak-leg")])
def test_shipped_heldout_results_are_the_protocols_and_recompute(name, robot):
    """The held-out reports: every controller on the protocol's 720 course and 360 flat episodes,
    the same episodes for all of them, and the comparison and tables a pure function of the rows."""
    import benchmark
    from hexcpg import _core

    res = json.loads((ROOT / "docs" / "data" / name).read_text())
    proto = res["protocol"]
    assert proto["robot"] == robot and proto["runs"] == 30 and proto["paths"] == [1, 2, 3]
    assert proto["seeds"] == {"flat": list(range(100, 104)), "nonflat": list(range(100, 108))}
    assert {"pgm", "ppo", "sac", "tripod", "tuned-tripod", "oracle"} <= set(res["controllers"])
    want = {(e["terrain"], e["path"], e["seed"], e["run"]): e["episode_seed"]
            for t, seeds in proto["seeds"].items() for s in seeds
            for e in _core.evaluation_episodes(s, [1, 2, 3], [t], 30, robot=robot)}
    assert len(want) == 1080
    for c in res["controllers"]:
        got = {(r["terrain"], r["path"], r["seed"], r["run"]): r["episode_seed"] for r in res["episodes"][c]}
        assert got == want, c
        assert benchmark.aggregate(res["episodes"][c]) == res["aggregates"][c]["all"]
    # The stored comparison was summed in another order (numpy, before the comparison moved to
    # Rust): equal to the last few bits, every count and p-value exactly.
    _assert_close(json.loads(json.dumps(benchmark.compare(res["episodes"], res["controllers"], proto["terrains"]))),
                  res["comparison"])
    assert benchmark.render_tables(res) == res["tables"]
    # the RL rows were trained at the PGM pipeline's budget (seed 0) or a quarter of it
    for c in res["controllers"]:
        if c.split("-")[0] in ("ppo", "sac"):
            meta = res["rl_training"][c]
            assert meta["cpu_budget"] > 0 and meta["cpu_seconds"] >= meta["cpu_budget"] * 0.99, c


@pytest.mark.skipif(bool(_missing()), reason=f"this build lacks {_missing()}")
def test_benchmark_comparison_is_hexcpg_evaluates_own(tmp_path):
    """`_core.episode_totals` and `_core.compare_episodes` (what `benchmark.compare` calls) give
    `hexcpg evaluate --json`'s totals and comparisons on the same episodes, bit for bit; and
    `benchmark.compare` reports other - PGM, the same figures with first and second swapped."""
    import benchmark
    from hexcpg import _core

    r = subprocess.run([str(ROOT / "target" / "release" / "hexcpg"), "evaluate", "--controllers", "pgm,tripod,oracle",
                        "--paths", "1,2", "--terrains", "flat,nonflat", "--runs", "2", "--seeds", "1", "--threads", "1",
                        "--json", "--out", str(tmp_path)], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads(r.stdout)
    episodes = json.loads((tmp_path / "results.json").read_text())["episodes"]

    def tuples(t, c):
        return [(e["path"], e["episode_seed"], e["success"], e["fell"], e["mean_cross_track_m"])
                for e in episodes if e["terrain"] == t and e["controller"] == c]

    for tot in summary["totals"]:
        assert _core.episode_totals(tot["terrain"], tot["controller"], tuples(tot["terrain"], tot["controller"])) == tot
    assert len(summary["comparisons"]) == 4
    for c in summary["comparisons"]:
        t = c["terrain"]
        got = _core.compare_episodes(t, c["first"], tuples(t, c["first"]), c["second"], tuples(t, c["second"]))
        assert got.pop("success_difference")["value"] == (c["first_only"] - c["second_only"]) / c["episodes"]
        assert got == c
    rows = {n: [{"terrain": e["terrain"], "path": e["path"], "episode_seed": e["episode_seed"], "success": e["success"],
                 "fell": e["fell"], "mean_cross_track": e["mean_cross_track_m"]} for e in episodes if e["controller"] == n]
            for n in ("pgm", "tripod", "oracle")}
    bench = benchmark.compare(rows, ["pgm", "tripod", "oracle"], ["flat", "nonflat"])
    for c in summary["comparisons"]:
        v = bench[c["terrain"]]["vs_pgm"][c["second"]]
        assert (v["pgm_only"], v["other_only"], v["mcnemar_p"]) == (c["first_only"], c["second_only"], c["mcnemar_p"])
        assert v["cross_track_difference_m"]["value"] == pytest.approx(-c["cross_track_difference_m"]["value"],
                                                                         rel=1e-12, abs=1e-15)
    with pytest.raises(ValueError, match="terrain"):
        _core.episode_totals("rocky", "pgm", tuples("flat", "pgm"))
    with pytest.raises(ValueError, match="episodes must hold at least one"):
        _core.episode_totals("flat", "pgm", [])


def test_mujoco_compare_bad_setting_is_a_clear_error():
    """``scripts/mujoco_compare.py --hexcpg-setting`` must name the flag before any engine runs."""
    pytest.importorskip("mujoco")
    script = ROOT / "scripts" / "mujoco_compare.py"
    for extra, match in [(["--equal-accuracy", "docs/data/rate_settings.json", "--hexcpg-setting", "130:2:4:1"],
                          "not among the settings"),
                         (["--hexcpg-setting", "120:2:4:1"], "needs --equal-accuracy"),
                         (["--equal-accuracy", "docs/data/rate_settings.json", "--hexcpg-setting", "120:x"],
                          "--hexcpg-setting")]:
        r = subprocess.run([sys.executable, str(script), *extra], capture_output=True, text=True, timeout=60, cwd=ROOT)
        assert r.returncode == 2 and match in r.stderr and "Traceback" not in r.stderr, (extra, r.stderr)
