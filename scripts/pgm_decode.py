#!/usr/bin/env python3
"""How closely a PGM model reproduces the records it was trained on: at each record's context
(its commanded curvature ``B``, robot model ``M``, roughness ``E`` and obstacle height as ``H``)
the model's most probable parameter set (``hexcpg.PGMPolicy.distribution(obs, 1)``, the beam
search the controller runs) against the record's parameters. Per parameter the mean and largest
absolute difference, and a few contexts side by side. For information: it chooses nothing.

    .venv/bin/python scripts/pgm_decode.py --model work/table-selection/pgm_table.json \\
        --dataset work/table-selection/table_records.json --label pgm-table --out OUT.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hexcpg import PGMPolicy, _core

SHOWN = [(0.0, -0.5), (0.0, 0.0), (0.0, 0.1), (0.0, 0.5), (0.08, 0.0), (0.08, 0.5)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--label", required=True)
    ap.add_argument("--only-table-play", action="store_true", help="only the records with table_play")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    names = list(_core.obs_names(1))
    at = {n: names.index(n) for n in ("curvature_cmd", "roughness_E", "obstacle_ahead_H")}
    m0 = names.index("M_leg_scale")
    pol = PGMPolicy(a.model)
    recs = json.loads(Path(a.dataset).read_text())["records"]
    if a.only_table_play:
        recs = [r for r in recs if "table_play" in r]
    obs = np.zeros((len(recs), len(names)), dtype=np.float32)
    for i, r in enumerate(recs):
        obs[i, at["curvature_cmd"]] = r["curvature"]
        obs[i, at["roughness_E"]] = r["roughness"]
        obs[i, at["obstacle_ahead_H"]] = r["obstacle_height"]
        obs[i, m0:m0 + 4] = r["model"]
    tops = [d[0]["params"] for d in pol.distribution(obs, 1)]
    keys = ["a1", "a2", "b", "h"] + [f"k{i + 1}" for i in range(5)]

    def value(r, k):
        return r["pgm"]["k"][int(k[1]) - 1] if k.startswith("k") else r["pgm"][k]

    def gap(k, t, r):
        d = abs(t[k] - value(r, k))
        return min(d, 2 * np.pi - d) if k.startswith("k") else d

    diff = {k: [gap(k, t, r) for t, r in zip(tops, recs)] for k in keys}
    shown = [{"H": r["obstacle_height"], "B": r["curvature"],
              "pgm": {k: round(t[k], 4) for k in keys[:4]}, "record": {k: round(value(r, k), 4) for k in keys[:4]}}
             for t, r in zip(tops, recs) if (r["obstacle_height"], r["curvature"]) in SHOWN]
    out = {"label": a.label, "model": a.model, "dataset": a.dataset, "records": len(recs),
           "abs_difference": {k: {"mean": float(np.mean(v)), "max": float(np.max(v))} for k, v in diff.items()},
           "shown": shown}
    Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
    print(a.label, {k: f"{v['mean']:.4f} / {v['max']:.4f}" for k, v in out["abs_difference"].items()})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
