"""The table fit (issue 35) from outside: ``hexcpg fit-table`` and scripts/fit_table_ray.py give
the same table byte for byte, uninterrupted or stopped and resumed by the other program, and
bad flags get one ``error:`` line and exit 2; ``hexcpg table-records`` on the result."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from hexcpg import _core

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEXCPG = os.path.join(ROOT, "target", "release", "hexcpg")
RAY_SCRIPT = os.path.join(ROOT, "scripts", "fit_table_ray.py")
CONDITIONS = os.path.join(ROOT, "docs", "data", "conditions.json")
# One fitting and one confirming course episode, 2 candidates a bin, 1 generation, alpha 1 (a
# better candidate is kept, so a second sweep runs where one was).
TINY = ["--conditions", CONDITIONS, "--fit-seeds", "1", "--confirm-seeds", "2", "--runs", "1",
        "--paths", "2", "--population", "2", "--generations", "1", "--sweeps", "2", "--alpha", "1",
        "--seed", "4", "--out", "table.json"]


def flags(extra) -> list[str]:
    """TINY with `extra`'s flags: a flag TINY has gets the new value, the others are added."""
    out, extra = list(TINY), list(extra)
    while extra:
        flag = extra.pop(0)
        value = extra.pop(0) if extra and not extra[0].startswith("--") else None
        if flag in out and value is not None:
            out[out.index(flag) + 1] = value
        else:
            out += [flag] + ([value] if value is not None else [])
    return out


def cli(cwd, *extra, check=True):
    r = subprocess.run([HEXCPG, "fit-table", *flags(extra), "--quiet", "--json"], cwd=cwd,
                       capture_output=True, text=True, timeout=600)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def ray(cwd, *extra, check=True):
    r = subprocess.run([sys.executable, RAY_SCRIPT, *flags(extra), "--workers", "2", "--quiet", "--json"],
                       cwd=cwd, capture_output=True, text=True, timeout=600)
    if check:
        assert r.returncode == 0, r.stderr[-3000:]
    return r


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The CLI's uninterrupted fit on 2 threads."""
    d = tmp_path_factory.mktemp("cli")
    report = json.loads(cli(d, "--threads", "2").stdout)
    assert report["finished"]
    return d, report


def test_ray_equals_the_cli_and_resumes_across_programs(reference, tmp_path):
    ref_dir, ref = reference
    want = (ref_dir / "table.json").read_bytes()
    # Ray straight through.
    (tmp_path / "a").mkdir()
    r = json.loads(ray(tmp_path / "a").stdout.strip().splitlines()[-1])
    assert r["finished"] and r["workers"] == 2
    assert (tmp_path / "a" / "table.json").read_bytes() == want
    assert r["log"] == ref["log"] and r["changed_bins"] == ref["changed_bins"]
    assert not (tmp_path / "a" / "fit-table-checkpoint.json").exists()
    # Ray stopped after 3 batches, the CLI resumes it on 1 thread.
    (tmp_path / "b").mkdir()
    r = json.loads(ray(tmp_path / "b", "--stop-after", "3").stdout.strip().splitlines()[-1])
    assert not r["finished"] and not (tmp_path / "b" / "table.json").exists()
    assert (tmp_path / "b" / "fit-table-checkpoint.json").exists()
    r = json.loads(cli(tmp_path / "b", "--resume", "--threads", "1").stdout)
    assert r["finished"] and r["resumed_from_batch"] == 3
    assert (tmp_path / "b" / "table.json").read_bytes() == want
    # The CLI stopped after 2, resumed by the CLI on 2 threads.
    (tmp_path / "c").mkdir()
    assert not json.loads(cli(tmp_path / "c", "--stop-after", "2", "--threads", "1").stdout)["finished"]
    r = json.loads(cli(tmp_path / "c", "--resume", "--threads", "2").stdout)
    assert r["resumed_from_batch"] == 2
    assert (tmp_path / "c" / "table.json").read_bytes() == want


def test_the_fit_log_is_the_registered_schedule(reference):
    ref_dir, ref = reference
    ds = json.loads((ref_dir / "table.json").read_text())
    conditions = json.loads(open(CONDITIONS).read())
    first = [entry for entry in ref["log"] if entry["sweep"] == 1]
    assert [entry["bin"] for entry in first] == conditions["fit_order"]
    for entry in ref["log"]:
        assert len(entry["candidates"]) == 2
        race = entry["race"]
        assert race["kept"] == (race["c"] > race["b"])  # alpha 1
    changed = sorted({e["bin"] for e in first if e["race"]["kept"]})
    assert sorted(e["bin"] for e in ref["log"] if e["sweep"] == 2) == changed
    assert len(ds["records"]) == len(conditions["fit_order"])
    assert ds["config"]["fit_table"]["command"].startswith("hexcpg fit-table --conditions ")


@pytest.mark.parametrize("extra, needle", [
    (["--fit-seeds", "104"], "--fit-seeds: seed 104 is held out"),
    (["--confirm-seeds", "1"], "--confirm-seeds: seed 1 is also a fitting seed"),
    (["--confirm-seeds", "0"], "--confirm-seeds: seed 0 is the paper's"),
    (["--runs", "0"], "--runs = 0 is out of range"),
    (["--sigma", "5"], "--sigma = 5 is out of range"),
    (["--population", "1"], "--population = 1 is out of range"),
    (["--paths", "7"], "--paths"),
])
def test_bad_flags_get_one_error_line_and_exit_2(tmp_path, extra, needle):
    for run in (cli, ray):
        r = run(tmp_path, *extra, check=False)
        assert r.returncode == 2, (run.__name__, r.returncode, r.stderr[-2000:])
        lines = r.stderr.strip().splitlines()
        assert lines[-1].startswith("error: ") and needle in lines[-1], (run.__name__, r.stderr[-2000:])
    assert not (tmp_path / "fit-table-checkpoint.json").exists()


def test_resume_refuses_another_fit(reference, tmp_path):
    cli(tmp_path, "--stop-after", "1")
    r = cli(tmp_path, "--resume", "--seed", "5", check=False)
    assert r.returncode == 2 and "another fit" in r.stderr
    r = ray(tmp_path, "--resume", "--seed", "5", check=False)
    assert r.returncode == 2 and "another fit" in r.stderr


def test_table_records_play_the_table(reference, tmp_path):
    ref_dir, _ = reference
    out = tmp_path / "records.json"
    r = subprocess.run([HEXCPG, "table-records", "--table", str(ref_dir / "table.json"), "--with",
                        os.path.join(ROOT, "policy", "data", "ga_dataset.json"), "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert (report["heights"], report["curvatures"], report["table_records"]) == (11, 41, 451)
    ds = json.loads(out.read_text())
    played = [x for x in ds["records"] if "table_play" in x]
    assert len(played) == 451 and len(ds["records"]) == report["records"]
    table = json.loads((ref_dir / "table.json").read_text())
    bins = {x["table_bin"]["index"]: x["pgm"] for x in table["records"]}
    # Straight ahead the steering law changes nothing: the bin's own entry.
    straight = [x for x in played if x["curvature"] == 0.0]
    assert straight and all(x["pgm"] == bins[x["table_play"]["bin"]] for x in straight)
    for extra, needle in [(["--h-step", "0"], "--h-step = 0 is out of range"),
                          (["--b-max", "-1"], "--b-max = -1 is out of range")]:
        r = subprocess.run([HEXCPG, "table-records", "--table", str(ref_dir / "table.json"),
                            "--out", str(out), *extra], capture_output=True, text=True)
        assert r.returncode == 2 and r.stderr.startswith("error: " + needle), r.stderr
    r = subprocess.run([HEXCPG, "table-records", "--table", os.path.join(ROOT, "policy", "data", "ga_dataset.json"),
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 2 and "not a table dataset" in r.stderr, r.stderr


def test_parse_seeds_is_the_clis():
    assert _core.parse_seeds("--seeds", "1-4,7") == [1, 2, 3, 4, 7]
    with pytest.raises(ValueError, match="--seeds: seed 2 is listed twice"):
        _core.parse_seeds("--seeds", "1-3,2")
