#!/usr/bin/env python3
"""Issue 28, rung 4 from rung 1's table: a library of the gaits the diagnosis predicts to do at
least as well as the tuned tripod on an evaluation-length walk, and the tuned tripod itself.

Reads a dataset that holds the tuned tripod's records (``hexcpg validate --add-tripod tuned``;
its other records are the diagnosed library's, same order) and ``hexcpg diagnose``'s JSON for
that library; keeps, per diagnosed condition (robot, obstacle height, curvature ``c >= 0``), the
records whose survival score S (design.md section 12, from the diagnosis) passes ``--rule``,
each with its mirror image at ``-c``, and always the condition's tuned-tripod records:

- ``at-least-tuned``: every record with S at least the tuned tripod's;
- ``best``: the one subject with the highest S (the tuned tripod when it is highest, then only
  the tripod).

Writes the dataset with those records (runs and config unchanged). Standard library only::

    python3 scripts/select_library.py work/x/ga_v.json docs/data/diagnosis.json at-least-tuned OUT.json
"""

import json
import sys

RULES = ("at-least-tuned", "best")


def main() -> int:
    if len(sys.argv) != 5 or sys.argv[3] not in RULES:
        print(f"usage: select_library.py DATASET DIAGNOSIS {{{','.join(RULES)}}} OUT", file=sys.stderr)
        return 2
    src, diag_path, rule, out = sys.argv[1:]
    with open(src) as f:
        ds = json.load(f)
    with open(diag_path) as f:
        diag = json.load(f)
    records = ds["records"]
    library = [i for i, r in enumerate(records) if not r.get("tripod")]
    key = lambda r: (r["provenance"]["run"], r["provenance"]["rank"])  # noqa: E731
    twins: dict[tuple, list[int]] = {}
    for i in library:
        twins.setdefault(key(records[i]), []).append(i)
    keep: set[int] = set()
    for cond in diag["conditions"]:
        tuned = next(s for s in cond["subjects"] if s["kind"] == "tuned-tripod")
        recs = [s for s in cond["subjects"] if s["kind"] == "record"]
        if rule == "best":
            best = max([tuned] + recs, key=lambda s: s["survival"])
            chosen = [] if best is tuned else [best]
        else:
            chosen = [s for s in recs if s["survival"] >= tuned["survival"]]
        for s in chosen:
            r = records[s["record"]]
            if r.get("tripod") or r["mirrored"] or r["obstacle_height"] != cond["obstacle_height"] \
                    or r["curvature"] != cond["curvature"]:
                raise SystemExit(f"error: diagnosis record {s['record']} is not that condition's record in {src}")
            keep.update(twins[key(r)])
        for i, r in enumerate(records):
            if r.get("tripod") and r["obstacle_height"] == cond["obstacle_height"] \
                    and abs(r["curvature"]) == cond["curvature"] and r["robot"] == cond["robot"]:
                keep.add(i)
    ds["records"] = [r for i, r in enumerate(records) if i in keep]
    n_tripod = sum(1 for r in ds["records"] if r.get("tripod"))
    with open(out, "w") as f:
        json.dump(ds, f)
    print(f"{rule}: kept {len(ds['records'])} of {len(records)} records ({n_tripod} tuned-tripod) -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
