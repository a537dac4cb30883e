#!/usr/bin/env python3
"""Applies the one-outcome rule (docs/design.md section 10) to per-episode rows stored before it:
an episode whose robot fell in the control period in which it reached the goal is a fall, not a
success. Before the rule such an episode was stored with ``success`` and ``fell`` both true.

The rule changes no trajectory (the same steps are simulated; only the goal check is skipped in
a period that ended in a fall), so a stored row is relabelled exactly: ``success`` becomes false
and a ``time_to_goal`` becomes null; ``fell``, the times and the cross-track errors stay. A
``progress`` stored as 1.0 for the former success is kept (the robot was within the goal radius
and at most 1 m of arc length short of the end, so its projection is at least ``(L - 1) / L``).

    python3 scripts/one_outcome.py FILE.json ...    # rewrite in place, print what changed
    python3 scripts/one_outcome.py --check FILE.json ...   # exit 1 if a row has both

Reads the two forms the docs store: ``{"fields": [...], "episodes": [[...], ...]}``
(``scripts/outcomes.py``) and any JSON holding row objects with ``success`` and ``fell`` keys
(``scripts/benchmark.py``'s ``episodes``). Standard library only.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def relabel(doc) -> int:
    """Relabels every row with both outcomes in ``doc`` (in place); returns how many."""
    changed = 0
    if isinstance(doc, dict) and isinstance(doc.get("fields"), list) and isinstance(doc.get("episodes"), list):
        f = doc["fields"]
        if "success" in f and "fell" in f:
            s, fl = f.index("success"), f.index("fell")
            for row in doc["episodes"]:
                if isinstance(row, list) and row[s] and row[fl]:
                    row[s] = False
                    changed += 1
            return changed
    if isinstance(doc, dict):
        if doc.get("success") is True and doc.get("fell") is True:
            doc["success"] = False
            if "time_to_goal" in doc:
                doc["time_to_goal"] = None
            if "timed_out" in doc:
                doc["timed_out"] = False
            changed += 1
        for v in doc.values():
            changed += relabel(v)
    elif isinstance(doc, list):
        for v in doc:
            changed += relabel(v)
    return changed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a row has both outcomes")
    args = ap.parse_args(argv)
    bad = 0
    for path in args.files:
        text = path.read_text()
        doc = json.loads(text)
        n = relabel(doc)
        bad += n
        if n and not args.check:
            # The file's own layout: compact (scripts/outcomes.py) or indented by 1 (scripts/benchmark.py).
            out = json.dumps(doc, indent=None if text.startswith('{"') else 1)
            path.write_text(out + ("\n" if text.endswith("\n") else ""))
        print(f"{path}: {n} episode{'s' if n != 1 else ''} with both outcomes"
              + ("" if args.check or not n else " relabelled as falls"))
    return 1 if args.check and bad else 0


if __name__ == "__main__":
    sys.exit(main())
