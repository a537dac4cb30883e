#!/usr/bin/env python3
"""Issue 35, step 4: candidates against the tuned tripod on the same selection episodes, paired,
and the registered rule (docs/protocol.md, 2026-12-23, steps 3 and 4) that sends a candidate to
the held-out seeds: it *beats* the tuned tripod (more successes, McNemar exact two-sided
p < 0.05), or it is *non-inferior* (the 95 % lower bound of the paired success difference above
-0.02) with a smaller mean cross-track error; a candidate that reached the goal in exactly the
tuned tripod's episodes with the same cross-track (a table no race changed) is not a candidate.
Totals and tests are ``hexcpg evaluate``'s own (``hexcpg._core.episode_totals`` and
``compare_episodes``, as scripts/pair_outcomes.py)::

    .venv/bin/python scripts/selection_rule.py --baseline "tuned tripod=work/t/tt.outcomes.json:tuned-tripod" \\
        --candidate "table=work/t/table.outcomes.json:oracle" --candidate "pgm-table=work/t/p.outcomes.json:pgm" \\
        --episodes "selection: seeds 1-4 x 50 runs x paths 1-3, course" --out docs/data/table_selection.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pair_outcomes import episodes, side  # noqa: E402

from hexcpg import _core  # noqa: E402

#: The registered rule's thresholds.
BEATS_P = 0.05
NON_INFERIORITY_MARGIN = -0.02
CROSS_TRACK_BOUND = 1.2


def verdict(c: dict, same: bool) -> dict:
    """The rule on one comparison (candidate first, tuned tripod second)."""
    s1, s2 = c["successes"]
    x1, x2 = c["mean_cross_track_m"]
    lower = c["success_difference"]["ci95"][0]
    beats = s1 > s2 and c["mcnemar_p"] < BEATS_P
    non_inferior = lower is not None and lower > NON_INFERIORITY_MARGIN
    smaller = x1 < x2
    ratio = c["cross_track_ratio"]["value"]
    return {"identical_to_baseline": same, "beats": beats, "non_inferior": non_inferior,
            "smaller_cross_track": smaller,
            # The held-out goal (docs/protocol.md section 4): beats, cross-track at most 1.2x.
            "beats_within_cross_track_bound": beats and ratio is not None and ratio <= CROSS_TRACK_BOUND,
            "goes_held_out": (not same) and (beats or (non_inferior and smaller))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, help="LABEL=FILE:CONTROLLER (the tuned tripod)")
    ap.add_argument("--candidate", action="append", required=True, help="LABEL=FILE:CONTROLLER, repeated")
    ap.add_argument("--episodes", required=True, help="what the episodes are (recorded in the output)")
    ap.add_argument("--command", default=None, help="the commands that made the files (recorded)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    lb, pb, cb = side(a.baseline)
    tb, eb = episodes(pb, cb)
    keys = ("episodes", "successes", "falls", "timeouts", "mean_cross_track_m")
    base = {"label": lb, "file": pb, "controller": cb, **{k: _core.episode_totals(tb, "", eb)[k] for k in keys}}
    rows = []
    for spec in a.candidate:
        la, pa, ca = side(spec)
        ta, ea = episodes(pa, ca)
        if ta != tb or sorted(e[:2] for e in ea) != sorted(e[:2] for e in eb):
            print(f"error: {spec}: not the baseline's episodes", file=sys.stderr)
            return 2
        c = _core.compare_episodes(ta, la, ea, lb, eb)
        same = sorted(ea) == sorted(eb)
        rows.append({"label": la, "file": pa, "controller": ca,
                     **{k: _core.episode_totals(ta, "", ea)[k] for k in keys},
                     "paired": {k: c[k] for k in ("episodes", "first_only", "second_only", "mcnemar_p",
                                                  "mcnemar_mid_p", "success_difference", "cross_track_ratio")},
                     "rule": verdict(c, same)})
    out = {"episodes": a.episodes, "terrain": tb, "command": a.command,
           "rule": {"beats_p": BEATS_P, "non_inferiority_margin": NON_INFERIORITY_MARGIN,
                    "cross_track_bound": CROSS_TRACK_BOUND},
           "baseline": base, "candidates": rows}
    Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
    for r in rows:
        p, d = r["paired"], r["paired"]["success_difference"]
        print(f"{r['label']} {r['successes']} vs {lb} {base['successes']} of {p['episodes']}: "
              f"b {p['first_only']}, c {p['second_only']}, p {p['mcnemar_p']:.3g}, "
              f"difference {d['value']:+.3f} [{d['ci95'][0]:+.3f}, {d['ci95'][1]:+.3f}], cross-track "
              f"{r['mean_cross_track_m']:.3f} vs {base['mean_cross_track_m']:.3f} m -> "
              f"{'passes to held out' if r['rule']['goes_held_out'] else 'does not pass'}"
              f"{'; beats within 1.2x cross-track' if r['rule']['beats_within_cross_track_bound'] else ''}")
    print(f"-> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
