"""Issue 28's rung-2 and rung-5 table: each GA lever's library (a full sweep, validated and trained
as shipped: ``scripts/lever_sweep.sh NAME FLAGS``) on the 600 selection episodes, its PGM and its
oracle paired with the shipped library's on the same episodes, and the PGM against the tuned
tripod (McNemar's exact test, ``hexcpg._core.mcnemar``, the Rust statistics).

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


def outcomes(name: str) -> dict[str, dict[tuple, dict]]:
    """Per controller, the episodes by (terrain, path, seed, run)."""
    d = json.loads((DATA / f"{name}.outcomes.json").read_text())
    f = d["fields"]
    out: dict[str, dict[tuple, dict]] = {}
    for row in d["episodes"]:
        e = dict(zip(f, row))
        out.setdefault(e["controller"], {})[(e["terrain"], e["path"], e["seed"], e["run"])] = e
    return out


def counts(eps: dict[tuple, dict]) -> dict:
    v = list(eps.values())
    return {"episodes": len(v), "successes": sum(e["success"] for e in v), "falls": sum(e["fell"] for e in v),
            "timeouts": sum(e["timed_out"] for e in v),
            "mean_cross_track_m": sum(e["mean_cross_track_m"] for e in v) / len(v)}


def paired(a: dict[tuple, dict], b: dict[tuple, dict]) -> dict:
    """``a`` against ``b`` on their common episodes: b = only ``a`` succeeded, c = only ``b``."""
    keys = sorted(set(a) & set(b))
    if len(keys) != len(a) or len(keys) != len(b):
        raise SystemExit("error: the two runs are not on the same episodes")
    only_a = sum(a[k]["success"] and not b[k]["success"] for k in keys)
    only_b = sum(b[k]["success"] and not a[k]["success"] for k in keys)
    p, mid = _core.mcnemar(only_a, only_b)
    return {"episodes": len(keys), "first_only": only_a, "second_only": only_b, "mcnemar_p": p, "mcnemar_mid_p": mid}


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
