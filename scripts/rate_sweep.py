#!/usr/bin/env python3
"""Issue 36, lever 1: the physics rate, alone (``--rates``: today's solver settings) or with each
rate's own solver settings (``--settings RATE:ITERATIONS:PGS:STABILIZATION,...``, the first the
baseline). The selection episodes (seeds 1-4 x 50 runs x paths 1-3, course) for the tuned
tripod and the shipped PGM, each episode's config with only ``physics`` changed, run by the
evaluation's own runner (``hexcpg._core.EvalController.run_episode``, the GIL released, 2
threads); per rate the outcomes paired with 240 Hz on the same episodes (``compare_episodes``:
McNemar exact), the wall time, and the worst joint-anchor error over a smaller battery (seed 1 x
4 runs x paths 1-3, the tuned tripod stepped through ``EpisodeHandle``).

    .venv/bin/python scripts/rate_sweep.py --rates 240,200,160,120 --out docs/data/rate_sweep.json
    .venv/bin/python scripts/rate_sweep.py --settings 240:1:4:1,200:1:5:1 --out OUT.json
    .venv/bin/python scripts/rate_sweep.py --settings 120:2:4:1,120:2:4:1:2 --out OUT.json  # a reuse bound
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from hexcpg import _core


KEYS = ("rate_hz", "solver_iterations", "pgs_iterations", "stabilization_iterations")


def with_rate(ep: dict, rate) -> dict:
    """The episode with physics.rate_hz = `rate`, or with every field of a setting dict."""
    cfg = json.loads(ep["config_json"])
    cfg["physics"].update(rate if isinstance(rate, dict) else {"rate_hz": rate})
    return {**ep, "config_json": json.dumps(cfg)}


def parse_setting(text: str, flag: str = "--settings") -> dict:
    """RATE:ITERATIONS:PGS:STABILIZATION[:REUSE_DEG] as a physics dict (the optional fifth field is
    ``joint_row_reuse_deg``, the joint-row reuse bound in degrees); the error names `flag`."""
    parts = text.split(":")
    try:
        if len(parts) not in (4, 5):
            raise ValueError
        out = {"rate_hz": float(parts[0]), **{k: int(v) for k, v in zip(KEYS[1:], parts[1:4])}}
        if len(parts) == 5:
            out["joint_row_reuse_deg"] = float(parts[4])
        return out
    except ValueError:
        print(f"error: {flag}: {text!r} is not RATE:ITERATIONS:PGS:STABILIZATION[:REUSE_DEG] "
              "(a rate in Hz, three whole numbers and an optional bound in degrees, e.g. 120:2:4:1)", file=sys.stderr)
        sys.exit(2)


def label(rate) -> str:
    if isinstance(rate, dict):
        return (f"{rate['rate_hz']:g} Hz {rate['solver_iterations']}x{rate['pgs_iterations']} PGS "
                f"stab {rate['stabilization_iterations']}"
                + (f" reuse {rate['joint_row_reuse_deg']:g} deg" if rate.get("joint_row_reuse_deg") else ""))
    return f"{rate:g} Hz"


def outcomes(controller: str, eps: list[dict], rate: float, threads: int) -> tuple[list[tuple], float]:
    c = _core.EvalController(controller)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(threads) as pool:
        rows = list(pool.map(lambda e: c.run_episode(with_rate(e, rate))["result"], eps))
    wall = time.perf_counter() - t0
    return [(r["path"], r["episode_seed"], r["success"], r["fell"], r["mean_cross_track_m"]) for r in rows], wall


def joint_error_mm(ep: dict, rate: float) -> float:
    """The tuned tripod's episode stepped period by period; the summary's worst joint error."""
    ep = with_rate(ep, rate)
    c = _core.EvalController("tuned-tripod")
    h = _core.EpisodeHandle(ep["episode_seed"], ep["config_json"], 0)
    obs, hist, done, n = h.observe(), [], False, 0
    while not done and n < ep["max_steps"]:
        hist.append(np.asarray(obs, np.float64))
        obs, _, done, _ = h.step_params(np.asarray(c.decisions(np.array(hist))[-1], np.float64))
        n += 1
    return float(json.loads(h.summary_json())["max_joint_error_mm"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rates", default="240,200,160,120")
    ap.add_argument("--settings", help="RATE:ITERATIONS:PGS:STABILIZATION,... instead of --rates")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    rates = ([parse_setting(t) for t in a.settings.split(",")] if a.settings
             else [float(r) for r in a.rates.split(",")])
    eps = [e for s in (1, 2, 3, 4) for e in _core.evaluation_episodes(s, [1, 2, 3], ["nonflat"], 50)]
    battery = _core.evaluation_episodes(1, [1, 2, 3], ["nonflat"], 4)
    keys = ("episodes", "successes", "falls", "timeouts", "mean_cross_track_m")
    out = {"episodes": "selection: seeds 1-4 x 50 runs x paths 1-3, course (600)",
           "joint_error_battery": "seed 1 x 4 runs x paths 1-3, course, the tuned tripod",
           "solver": json.loads(eps[0]["config_json"])["physics"], "rates": []}
    base = {}
    for rate in rates:
        row = {**(rate if isinstance(rate, dict) else {"rate_hz": rate}), "controllers": {}}
        for ctl in ("tuned-tripod", "pgm"):
            ep, wall = outcomes(ctl, eps, rate, a.threads)
            tot = _core.episode_totals("nonflat", "", ep)
            entry = {**{k: tot[k] for k in keys}, "wall_seconds": wall}
            if ctl in base:
                cmp = _core.compare_episodes("nonflat", label(rate), ep, label(rates[0]), base[ctl])
                entry["paired_with_first_rate"] = {k: cmp[k] for k in ("first_only", "second_only", "mcnemar_p")}
            else:
                base[ctl] = ep
            row["controllers"][ctl] = entry
            print(f"{label(rate)} {ctl}: {entry['successes']} / {entry['falls']} / {entry['timeouts']}, "
                  f"cross-track {entry['mean_cross_track_m']:.3f} m, {wall:.0f} s"
                  + (f", vs {label(rates[0])} b {entry['paired_with_first_rate']['first_only']} c "
                     f"{entry['paired_with_first_rate']['second_only']} p {entry['paired_with_first_rate']['mcnemar_p']:.3g}"
                     if "paired_with_first_rate" in entry else ""), flush=True)
        row["max_joint_error_mm"] = max(joint_error_mm(e, rate) for e in battery)
        print(f"{label(rate)}: worst joint error {row['max_joint_error_mm']:.1f} mm", flush=True)
        out["rates"].append(row)
    Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
    print(f"-> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
