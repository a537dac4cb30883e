"""The `hexcpg` command line: JSON contract of `rollout` and `bench`, and clear errors."""

import json
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release" / "hexcpg"


def run(*args, check=True):
    p = subprocess.run([str(BIN), *args], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def test_rollout_json_has_the_documented_keys_and_walks():
    out = json.loads(run("rollout", "--gait", "tripod", "--seconds", "5", "--json").stdout)
    for key in ["distance_m", "final_pose", "mean_speed_mps", "yaw_rate_radps", "realized_curvature",
                "fitness", "fell", "sim_seconds", "physics_steps", "wall_seconds"]:
        assert key in out, key
    assert set(out["final_pose"]) >= {"x", "y", "yaw"}
    assert out["sim_seconds"] == 5.0 and out["physics_steps"] == 5 * 120  # the default 120 Hz
    assert out["distance_m"] > 1.0 and not out["fell"]
    # Straight walking scores close to the distance on the c = 0 field.
    assert 0.5 * out["distance_m"] < out["fitness"] <= out["distance_m"] + 1e-9


def test_rollout_is_reproducible_and_params_file_forms_agree(tmp_path):
    pgm = {"a1": 0.1, "a2": 0.06, "b": 0.07, "h": 0.21, "k": [3.14159] * 5}
    f9 = tmp_path / "p9.json"
    f9.write_text(json.dumps(pgm))
    cpg = [0.1] * 3 + [0.06] * 3 + [0.07] * 6 + [3.14159] * 5 + [0.21]
    f18 = tmp_path / "p18.json"
    f18.write_text(json.dumps({"cpg": cpg}))
    args = ["rollout", "--seconds", "4", "--json", "--terrain", "obstacles", "--seed", "3"]
    a = json.loads(run(*args, "--params", str(f9)).stdout)
    b = json.loads(run(*args, "--params", str(f18)).stdout)
    for k in ["final_pose", "fitness", "distance_m", "physics_steps"]:
        assert a[k] == b[k], k
    assert a["yaw_rate_radps"] > 0, "a1 > a2 turns left"


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--gait", "gallop"], "unknown gait"),
        (["--terrain", "lava"], "unknown terrain"),
        (["--density", "-1"], "--density"),
        (["--obstacle-height", "0.5"], "--obstacle-height"),
        (["--curvature", "9"], "--curvature"),
        (["--joints", "springs"], "unknown joint kind"),
        (["--seconds", "-3"], "--seconds"),
    ],
)
def test_bad_flags_are_clear_errors(args, needle):
    p = run("rollout", *args, check=False)
    assert p.returncode != 0
    assert needle in p.stderr
    assert "panicked" not in p.stderr


@pytest.mark.parametrize(
    "args, needle",
    [
        (["rollout", "--gait", "ripple", "--params", "p.json"], "--gait"),
        (["evaluate", "--paths", "2", "--path", "p.json"], "--paths"),
        (["ga", "--population", "-5", "--out", "ds.json"], "--population"),
        (["rollout", "--terrain", "flat", "--obstacle-height", "-1"], "--obstacle-height"),
    ],
)
def test_a_flag_that_would_be_ignored_or_a_negative_count_is_one_error_line(args, needle, tmp_path):
    """A flag the others would silently override is rejected, not ignored; a negative number is
    read as the flag's value and named; the error is one ``error:`` line, exit status 2."""
    (tmp_path / "p.json").write_text('{"waypoints": [[0, 0], [2, 0]]}')
    p = subprocess.run([str(BIN), *args], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], p.stderr


def test_bad_params_file_names_the_field(tmp_path):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps({"a1": 0.5, "a2": 0.05, "b": 0.06, "h": 0.2, "k": [1, 1, 1, 1, 1]}))
    p = run("rollout", "--params", str(f), check=False)
    assert p.returncode == 2 and "a1 = 0.5" in p.stderr and "[0.01, 0.15]" in p.stderr
    f.write_text(json.dumps({"cpg": [0.05] * 17}))
    p = run("rollout", "--params", str(f), check=False)
    assert p.returncode == 2 and "18 numbers" in p.stderr


def test_bench_json_contract():
    out = json.loads(run("bench", "--seconds", "1", "--threads", "2", "--repeats", "1", "--json").stdout)
    assert out["physics_steps_per_s"] > 0 and out["real_time_factor"] > 0
    assert out["batched"]["envs"] == 2 and out["batched"]["threads"] == 2
    assert out["batched"]["physics_steps_per_s"] > 0 and out["batched"]["scaling"] > 0
    assert 0 <= out["max_joint_error_mm"] < 10
    prof = out["profile"]
    assert set(prof) == {"physics_ms", "cpg_ik_ms", "sensing_ms", "other_ms"}
    # Behaviour only (the split between the parts is a benchmark's figure, not a test's).
    assert all(v >= 0 for v in prof.values()) and sum(prof.values()) > 0


def test_physics_flags_set_the_solver_and_bad_ones_name_their_range():
    out = json.loads(run("rollout", "--seconds", "2", "--rate-hz", "160", "--pgs-iterations", "6", "--json").stdout)
    assert out["physics_steps"] == 320 and not out["fell"]
    default = json.loads(run("rollout", "--seconds", "2", "--json").stdout)
    assert out["distance_m"] != default["distance_m"], "the solver setting reaches the simulation"
    for cmd in ("rollout", "bench", "walking"):
        for flag, value, allowed in (("--rate-hz", "59", "[60, 2000]"), ("--pgs-iterations", "0", "[1, 32]"),
                                     ("--solver-iterations", "33", "[1, 32]"),
                                     ("--stabilization-iterations", "-1", "[0, 32]")):
            p = run(cmd, flag, value, check=False)
            lines = p.stderr.strip().splitlines()
            assert p.returncode == 2 and len(lines) == 1, (cmd, flag, p.stderr)
            assert lines[0].startswith(f"error: {flag} = ") and allowed in lines[0], lines[0]


def test_walking_checks_pass_at_the_default_and_exit_1_on_a_failing_setting():
    ok = run("walking", "--json")
    r = json.loads(ok.stdout)
    assert r["passed"] and r["joint_error_bound_mm"] == 10.0 and len(r["runs"]) == 18
    assert {c["name"] for c in r["checks"]} >= {"tripod_walks_straight_on_flat_ground", "joint_error_bound"}
    assert r["worst_joint_error_mm"] == max(x["max_joint_error_mm"] for x in r["runs"])
    bad = run("walking", "--rate-hz", "60", "--solver-iterations", "1", "--pgs-iterations", "1",
              "--stabilization-iterations", "0", "--json", check=False)
    assert bad.returncode == 1, bad.stderr
    b = json.loads(bad.stdout)
    assert not b["passed"] and b["physics"]["rate_hz"] == 60.0
    assert not next(c for c in b["checks"] if c["name"] == "joint_error_bound")["passed"]
