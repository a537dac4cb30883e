#!/usr/bin/env python3
"""Two controllers' runs on the same episodes, paired: each one's totals and McNemar's exact
test (``hexcpg evaluate``'s own totals and comparison, through ``hexcpg._core.episode_totals``
and ``hexcpg._core.compare_episodes``), written as JSON (results.md shows it).

Each side is an outcomes file (``scripts/outcomes.py`` of a ``hexcpg evaluate --out`` run) and
the controller to take from it, ``FILE:CONTROLLER``, with a label::

    .venv/bin/python scripts/pair_outcomes.py \\
        --first retuned=work/retune/new.outcomes.json:tuned-tripod \\
        --second shipped=work/retune/old.outcomes.json:tuned-tripod \\
        --episodes "confirmation: seeds 5-8 x 50 runs x paths 1-3, course" --out docs/data/retune_confirm.json

``first_only`` (b) counts the episodes only the first reached the goal in, ``second_only`` (c)
those only the second did.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hexcpg import _core


def side(spec: str) -> tuple[str, str, str]:
    """``LABEL=FILE:CONTROLLER`` as its three parts."""
    label, eq, rest = spec.partition("=")
    path, colon, controller = rest.rpartition(":")
    if not eq or not colon or not label or not path or not controller:
        raise SystemExit(f"error: {spec!r}: give LABEL=FILE:CONTROLLER")
    return label, path, controller


def episodes(path: str, controller: str) -> tuple[str, list[tuple]]:
    """The terrain and the controller's episodes as ``(path, episode_seed, success, fell,
    mean_cross_track_m)``, in the file's order."""
    d = json.loads(Path(path).read_text())
    f = d["fields"]
    rows = [dict(zip(f, r)) for r in d["episodes"]]
    rows = [e for e in rows if e["controller"] == controller]
    if not rows:
        raise SystemExit(f"error: {path} has no episode of controller {controller!r}")
    terrains = {e["terrain"] for e in rows}
    if len(terrains) != 1:
        raise SystemExit(f"error: {path}: {controller} ran on {sorted(terrains)}; pair one terrain at a time")
    return terrains.pop(), [(e["path"], e["episode_seed"], e["success"], e["fell"], e["mean_cross_track_m"])
                            for e in rows]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--first", required=True, help="LABEL=FILE:CONTROLLER")
    ap.add_argument("--second", required=True, help="LABEL=FILE:CONTROLLER")
    ap.add_argument("--episodes", required=True, help="what the episodes are (recorded in the output)")
    ap.add_argument("--command", default=None, help="the commands that made the two files (recorded)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    (la, pa, ca), (lb, pb, cb) = side(a.first), side(a.second)
    ta, ea = episodes(pa, ca)
    tb, eb = episodes(pb, cb)
    if ta != tb or sorted(e[:2] for e in ea) != sorted(e[:2] for e in eb):
        raise SystemExit("error: the two runs are not on the same episodes")
    keys = ("episodes", "successes", "falls", "timeouts", "mean_cross_track_m")
    totals = {lab: {k: _core.episode_totals(ta, "", e)[k] for k in keys} for lab, e in ((la, ea), (lb, eb))}
    c = _core.compare_episodes(ta, la, ea, lb, eb)
    out = {"episodes": a.episodes, "terrain": ta, "command": a.command,
           "first": {"label": la, "file": pa, "controller": ca, **totals[la]},
           "second": {"label": lb, "file": pb, "controller": cb, **totals[lb]},
           "paired": {k: c[k] for k in ("episodes", "first_only", "second_only", "mcnemar_p", "mcnemar_mid_p")}}
    Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
    p = out["paired"]
    print(f"{la} {totals[la]['successes']} vs {lb} {totals[lb]['successes']} of {p['episodes']}: "
          f"b {p['first_only']}, c {p['second_only']}, McNemar p {p['mcnemar_p']:.3g} -> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
