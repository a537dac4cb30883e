"""The GA from Python: ask/tell, the batch evaluator, and scripts/ga_ray.py against the CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from hexcpg import _core

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEXCPG = os.path.join(ROOT, "target", "release", "hexcpg")
TINY = ["--heights", "0,0.05", "--curvatures", "0.4", "--population", "4", "--generations", "2",
        "--fields", "1", "--seconds", "1", "--seed", "3"]


def test_ask_tell_from_python_improves_and_is_reproducible():
    def run():
        ga = _core.GeneticAlgorithm(json.dumps({"population": 8, "generations": 15}), 4)
        target = np.array([0.12, 0.05, 0.05, 0.2])
        while not ga.done:
            pop = ga.ask()
            assert pop.shape == (8, 9)
            ga.tell(-((pop[:, :4] - target) ** 2).sum(axis=1))
        return ga

    a, b = run(), run()
    assert a.to_json() == b.to_json()
    h = a.history()
    assert h.shape == (15, 2)
    assert h[-1, 0] > h[0, 0]
    assert np.all(np.diff(h[:, 0]) >= 0), "elitism: the best never gets worse"
    genomes, fitness = a.ranked()
    assert fitness[0] == h[-1, 0]
    restored = _core.GeneticAlgorithm.from_json(a.to_json())
    assert restored.to_json() == a.to_json()


def test_score_genomes_is_reproducible_and_thread_independent():
    g = np.array([[0.08, 0.08, 0.06, 0.20] + [np.pi] * 5,
                  [0.10, 0.06, 0.06, 0.20] + [np.pi] * 5])
    one = _core.score_genomes(g, 0.4, obstacle_height=0.05, fields=2, seconds=1.5, seed=1, threads=1)
    two = _core.score_genomes(g, 0.4, obstacle_height=0.05, fields=2, seconds=1.5, seed=1, threads=2)
    assert one.shape == (2,)
    assert np.array_equal(one, two)
    assert np.all(one > 0.1), one  # both walk forward


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(curvature=3.0), "curvatures"),
        (dict(curvature=0.0, obstacle_height=0.5), "heights"),
        (dict(curvature=0.0, fields=0), "fields"),
        (dict(curvature=0.0, robot="spider"), "robot"),
        (dict(curvature=0.0, seconds=0.0), "seconds"),
    ],
)
def test_score_genomes_bad_input_is_a_value_error(kwargs, needle):
    g = np.array([[0.08, 0.08, 0.06, 0.20] + [np.pi] * 5])
    with pytest.raises(ValueError, match=needle):
        _core.score_genomes(g, **kwargs)


def test_bad_genomes_and_configs_are_value_errors():
    with pytest.raises(ValueError, match="shape"):
        _core.score_genomes(np.zeros((2, 5)), 0.0)
    with pytest.raises(ValueError, match=r"genomes\[0\]"):
        _core.score_genomes(np.zeros((1, 9)), 0.0)
    with pytest.raises(ValueError, match="population"):
        _core.GeneticAlgorithm(json.dumps({"population": 1}), 0)
    with pytest.raises(ValueError, match="unknown field"):
        _core.GeneticAlgorithm(json.dumps({"populatoin": 10}), 0)
    ga = _core.GeneticAlgorithm(json.dumps({"population": 3, "generations": 1}), 0)
    with pytest.raises(ValueError, match="fitness"):
        ga.tell(np.zeros(2))
    with pytest.raises(ValueError, match="corrupt"):
        _core.GeneticAlgorithm.from_json("{")


def test_ga_ray_with_two_local_workers_equals_the_cli(tmp_path):
    cli = tmp_path / "cli.json"
    ray_out = tmp_path / "ray.json"
    r = subprocess.run([HEXCPG, "ga", *TINY, "--quiet", "--out", str(cli)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run(
        [sys.executable, os.path.join(ROOT, "scripts", "ga_ray.py"), *TINY, "--workers", "2",
         "--json", "--out", str(ray_out), "--checkpoint", str(tmp_path / "ck")],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    report = json.loads(r.stdout.strip().splitlines()[-1])
    assert report["workers"] == 2 and report["rollouts"] == 18
    assert cli.read_bytes() == ray_out.read_bytes()
    assert not (tmp_path / "ck" / "ga-checkpoint.json").exists()


def test_ga_ray_bad_flags_exit_nonzero(tmp_path):
    for extra, needle in [(["--heights", ""], "--heights"), (["--population", "1"], "--population")]:
        r = subprocess.run(
            [sys.executable, os.path.join(ROOT, "scripts", "ga_ray.py"), *TINY, *extra,
             "--out", str(tmp_path / "x.json")],
            capture_output=True, text=True, timeout=120,
        )
        assert r.returncode != 0
        assert needle in r.stderr, r.stderr
    assert not any(tmp_path.iterdir())
