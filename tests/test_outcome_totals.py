"""One outcome per episode (docs/design.md section 10), in every JSON the docs are generated from:
no stored episode is both a success and a fall, and wherever a file gives an outcome count,
successes + falls + time-outs = episodes."""

from __future__ import annotations

import copy
import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Every committed JSON that docs/results.md, README.md or a docs table reads.
FILES = sorted(
    {*ROOT.glob("docs/data/**/*.json"), *ROOT.glob("docs/*.json"), *ROOT.glob("policy/data/*.json")}
)


def _one_outcome():
    spec = importlib.util.spec_from_file_location("one_outcome", ROOT / "scripts" / "one_outcome.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _counts(doc, where=""):
    """Every object with integer ``successes``, ``falls``, ``timeouts`` and ``episodes`` (or
    ``runs``), with where it is."""
    if isinstance(doc, dict):
        n = doc.get("episodes", doc.get("runs"))
        if all(isinstance(doc.get(k), int) for k in ("successes", "falls", "timeouts")) and isinstance(n, int):
            yield where, doc["successes"], doc["falls"], doc["timeouts"], n
        for k, v in doc.items():
            yield from _counts(v, f"{where}/{k}")
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _counts(v, f"{where}[{i}]")


def test_the_files_are_found():
    names = {p.name for p in FILES}
    assert {"evaluation.json", "levers.json", "benchmark_heldout.json", "tuned_tripod.json"} <= names


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_count_adds_up_to_the_episodes(path):
    doc = json.loads(path.read_text())
    bad = [(w, s, f, t, n) for w, s, f, t, n in _counts(doc) if s + f + t != n]
    assert not bad, f"successes + falls + time-outs != episodes at {bad[:5]}"
    assert _one_outcome().relabel(copy.deepcopy(doc)) == 0, "an episode row is both a success and a fall"


def test_the_relabelling_rule_on_a_known_case():
    rows = {"fields": ["controller", "success", "fell", "timed_out"],
            "episodes": [["pgm", True, True, False], ["pgm", True, False, False], ["pgm", False, True, False]]}
    assert _one_outcome().relabel(rows) == 1
    assert [r[1:] for r in rows["episodes"]] == [[False, True, False], [True, False, False], [False, True, False]]
    obj = {"episodes": {"pgm": [{"success": True, "fell": True, "time_to_goal": 3.0, "progress": 1.0}]}}
    assert _one_outcome().relabel(obj) == 1
    assert obj["episodes"]["pgm"][0] == {"success": False, "fell": True, "time_to_goal": None, "progress": 1.0}
    totals = {"a": {"episodes": 3, "successes": 1, "falls": 1, "timeouts": 0}}
    assert [c[1:] for c in _counts(totals)] == [(1, 1, 0, 3)]
