"""Issue 28's rung-2 and rung-5 table: each GA lever's library (a full sweep, validated and trained
as shipped: ``scripts/lever_sweep.sh NAME FLAGS``) on the 600 selection episodes, its PGM and its
oracle paired with the shipped library's on the same episodes, and the PGM against the tuned
tripod (McNemar's exact test): ``hexcpg evaluate``'s own totals and comparison through
``hexcpg._core.episode_totals`` and ``hexcpg._core.compare_episodes``.

Reads ``docs/data/levers/<name>.outcomes.json`` (``scripts/outcomes.py``; ``lever_sweep.sh`` copies
it there) and ``<name>.command.txt`` for every lever named, and ``shipped.outcomes.json``; writes
``--out`` (default ``docs/data/levers.json``; results.md shows it)::

    .venv/bin/python scripts/levers_table.py long warm
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hexcpg import _core

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "levers"
#: The selection episodes' terrain (the course).
TERRAIN = "nonflat"


def outcomes(name: str) -> dict[str, list[tuple]]:
    """Per controller, its episodes as ``(path, episode_seed, success, fell, mean_cross_track_m)``
    (what ``_core.episode_totals`` and ``_core.compare_episodes`` read)."""
    d = json.loads((DATA / f"{name}.outcomes.json").read_text())
    f = d["fields"]
    out: dict[str, list[tuple]] = {}
    for row in d["episodes"]:
        e = dict(zip(f, row))
        if e["terrain"] != TERRAIN:
            raise SystemExit(f"error: {name}.outcomes.json holds a {e['terrain']} episode; the selection is {TERRAIN}")
        out.setdefault(e["controller"], []).append(
            (e["path"], e["episode_seed"], e["success"], e["fell"], e["mean_cross_track_m"]))
    return out


def counts(eps: list[tuple]) -> dict:
    """Successes, falls, time-outs and mean cross-track error (``hexcpg evaluate``'s totals)."""
    t = _core.episode_totals(TERRAIN, "", eps)
    return {k: t[k] for k in ("episodes", "successes", "falls", "timeouts", "mean_cross_track_m")}


def paired(a: list[tuple], b: list[tuple]) -> dict:
    """``a`` against ``b`` on the same episodes (``hexcpg evaluate``'s comparison): b = only ``a``
    succeeded, c = only ``b``, McNemar's exact test."""
    c = _core.compare_episodes(TERRAIN, "a", a, "b", b)
    if c["episodes"] != len(a) or c["episodes"] != len(b):
        raise SystemExit("error: the two runs are not on the same episodes")
    return {k: c[k] for k in ("episodes", "first_only", "second_only", "mcnemar_p", "mcnemar_mid_p")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("levers", nargs="+", help="names under work/ (each a lever_sweep.sh run)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "data" / "levers.json"))
    a = ap.parse_args()
    shipped = outcomes("shipped")
    rows = []
    for name in a.levers:
        o = outcomes(name)
        cmd = DATA / f"{name}.command.txt"
        rows.append({
            "lever": name,
            "command": cmd.read_text().strip() if cmd.exists() else None,
            "pgm": counts(o["pgm"]), "oracle": counts(o["oracle"]), "tuned_tripod": counts(o["tuned-tripod"]),
            "pgm_vs_shipped_pgm": paired(o["pgm"], shipped["pgm"]),
            "oracle_vs_shipped_oracle": paired(o["oracle"], shipped["oracle"]),
            "pgm_vs_tuned_tripod": paired(o["pgm"], o["tuned-tripod"]),
        })
    r = {"episodes": "selection: seeds 1-4 x 50 runs x paths 1-3, course (docs/protocol.md)",
         "shipped": {"pgm": counts(shipped["pgm"]), "oracle": counts(shipped["oracle"])}, "levers": rows}
    Path(a.out).write_text(json.dumps(r, indent=2) + "\n")
    for x in rows:
        print(x["lever"], "pgm", x["pgm"]["successes"], "oracle", x["oracle"]["successes"], "vs shipped pgm",
              x["pgm_vs_shipped_pgm"], "vs tuned", x["pgm_vs_tuned_tripod"])
    print("->", a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
