#!/usr/bin/env python3
"""Evaluates policies over a grid of terrains, paths, robot models and seeds.

Grid: every combination of ``--policies`` x ``--heights`` x ``--densities`` x ``--paths`` x
``--robots`` is one cell; a cell's ``--seeds`` run together in the native batch (Rust threads,
one ``HexCPGEnv`` episode per seed: ``HexCPGEnv(task="path", path=P, terrain=T,
obstacle_height=H, density=D, robot=R).reset(seed=s)``, so the same seed gives every policy the
same terrain), with the evaluation's dynamics (``hexcpg evaluate``: parameters blend in over
``--param-ramp`` seconds, by default the evaluation's, and the CPG starts at a seeded random
phase; ``hexcpg.benchmarking.evaluation_dynamics()``). Height 0
means flat ground; otherwise Poisson boxes of that height and density.
With ``--address`` the cells run as Ray tasks on that cluster (``ray`` imported only then).

Policies: ``pgm`` (the shipped PGM), ``pgm:MODEL.json``, ``tripod`` (the fixed tripod steered by
Pure Pursuit), ``oracle:DATASET.json`` (the GA-dataset lookup), ``sb3:MODEL.zip`` and
``mblind:SPEC`` (SPEC shown the standard robot's model features: "ignores M") (any stable-baselines3 model, e.g. from
``scripts/train_rl.py``). Metrics per episode: success (reached the path's end), fell, mean
absolute cross-track error at 1 Hz, time to goal, return, steps (no timings: the rows are
deterministic).

Outputs under ``--out`` (default ``results/batch_eval``): ``results.csv`` (one row per episode),
``results.json`` (the grid, the rows and per-cell means) and ``<metric>_vs_height.png`` plots
(mean over densities, paths and seeds; one line per policy and robot model). Same grid and
seeds, same rows.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

COLUMNS = ("policy", "obstacle_height", "density", "path", "robot", "seed", "success", "fell", "mean_cross_track",
           "time_to_goal", "return", "steps", "sim_time")
PLOTS = {"mean_cross_track": "mean cross-track error (m)", "success_rate": "success rate",
         "fall_rate": "fall rate", "time_to_goal": "time to goal (s, successful runs)"}


def _floats(name, text, lo, hi):
    try:
        vals = [float(t) for t in str(text).split(",") if t.strip()]
    except ValueError:
        raise ValueError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise ValueError(f"{name}: at least one value needed")
    for v in vals:
        if not np.isfinite(v) or v < lo or v > hi:
            raise ValueError(f"{name}: each value must be in [{lo}, {hi}], got {v}")
    return vals


def _seeds(text):
    out = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part[1:]:
                a, b = part.split("-", 1)
                a, b = int(a), int(b)
                if b < a:
                    raise ValueError
                out += list(range(a, b + 1))
            else:
                out.append(int(part))
        except ValueError:
            raise ValueError(f"--seeds: expected integers or ranges like 0-9, got {part!r}") from None
    if not out or any(s < 0 for s in out):
        raise ValueError(f"--seeds: need at least one seed, each >= 0, got {text!r}")
    if len(set(out)) != len(out):
        raise ValueError(f"--seeds: repeated seeds in {text!r}")
    return out


def parse_grid(args) -> dict:
    """The grid from the arguments; ``ValueError`` naming the field and its allowed range."""
    from hexcpg.benchmarking import POLICY_KINDS

    policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    if not policies:
        raise ValueError(f"--policies: at least one of {', '.join(POLICY_KINDS)}")
    paths = []
    for p in args.paths.split(","):
        p = p.strip()
        if p == "random":
            paths.append("random")
        elif p in ("1", "2", "3"):
            paths.append(int(p))
        elif p:
            raise ValueError(f"--paths: each must be 1, 2, 3 or random, got {p!r}")
    if not paths:
        raise ValueError("--paths: at least one of 1, 2, 3, random")
    from hexcpg import _core

    robots = [r.strip() for r in args.robots.split(",") if r.strip()]
    if not robots or any(r not in _core.ROBOT_PRESETS for r in robots):
        raise ValueError(f"--robots: each must be one of {', '.join(_core.ROBOT_PRESETS)}, got {args.robots!r}")
    if args.max_steps < 1 or args.max_steps > 10_000:
        raise ValueError(f"--max-steps must be in [1, 10000], got {args.max_steps}")
    if args.param_ramp is None:
        from hexcpg.benchmarking import evaluation_dynamics

        args.param_ramp = evaluation_dynamics()["param_ramp_seconds"]
    if not (np.isfinite(args.param_ramp) and 0.0 <= args.param_ramp <= 10.0):
        raise ValueError(f"--param-ramp must be in [0, 10] s, got {args.param_ramp}")
    return {
        "policies": policies,
        "heights": _floats("--heights", args.heights, 0.0, 0.15),
        "densities": _floats("--densities", args.densities, 0.0, 20.0),
        "paths": paths,
        "robots": robots,
        "seeds": _seeds(args.seeds),
        "max_steps": int(args.max_steps),
        "param_ramp": float(args.param_ramp),
    }


def cells(grid: dict) -> list[dict]:
    out = []
    for pol in grid["policies"]:
        for h in grid["heights"]:
            for d in grid["densities"]:
                for p in grid["paths"]:
                    for r in grid["robots"]:
                        out.append(dict(policy=pol, obstacle_height=h, density=d, path=p, robot=r))
    return out


def run_cell(cell: dict, seeds: list[int], max_steps: int, threads: int = 0, policy=None,
             param_ramp: float | None = None) -> list[dict]:
    """One cell: its seeds together in the native batch; one row per seed (``param_ramp``:
    ``None`` = the evaluation's)."""
    from hexcpg.benchmarking import env_episode_specs, evaluation_dynamics, load_policy, run_episodes

    pol = policy if policy is not None else load_policy(cell["policy"])
    h = cell["obstacle_height"]
    dynamics = evaluation_dynamics()
    if param_ramp is not None:
        dynamics["param_ramp_seconds"] = float(param_ramp)
    kw = dict(task="path", path=cell["path"], terrain="flat" if h == 0 else "obstacles",
              obstacle_height=h, density=cell["density"], robot=cell["robot"], config=dynamics)
    specs = env_episode_specs(kw, seeds, max_steps, meta=dict(cell))
    rows = []
    for r in run_episodes(pol, specs, threads=threads):
        d = r.to_dict()
        rows.append({k: d[k] for k in COLUMNS})
    return rows


def evaluate(grid: dict, address: str | None = None, threads: int = 0, progress: bool = True) -> list[dict]:
    from tqdm import tqdm

    from hexcpg.benchmarking import load_policy

    todo = cells(grid)
    # Load every policy first: a bad spec or model file fails before any episode runs.
    policies = {p: load_policy(p) for p in grid["policies"]}
    rows: list[dict] = []
    bar = tqdm(total=len(todo), desc="cells", unit="cell", disable=not progress, file=sys.stderr)
    if address:
        import ray

        ray.init(address=address, ignore_reinit_error=True)
        remote = ray.remote(run_cell)
        futures = [remote.remote(c, grid["seeds"], grid["max_steps"], threads, None, grid["param_ramp"]) for c in todo]
        for f in futures:  # in grid order, so the rows do not depend on the finishing order
            rows += ray.get(f)
            bar.update(1)
    else:
        for c in todo:
            rows += run_cell(c, grid["seeds"], grid["max_steps"], threads, policies[c["policy"]], grid["param_ramp"])
            bar.update(1)
    bar.close()
    return rows


def summarise(rows: list[dict]) -> list[dict]:
    keyf = ("policy", "obstacle_height", "density", "path", "robot")
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keyf), []).append(r)
    out = []
    for key, rs in groups.items():
        succ = [r for r in rs if r["success"]]
        out.append({**dict(zip(keyf, key)), "runs": len(rs), "success_rate": len(succ) / len(rs),
                    "fall_rate": sum(r["fell"] for r in rs) / len(rs),
                    "mean_cross_track": float(np.mean([r["mean_cross_track"] for r in rs])),
                    "time_to_goal": float(np.mean([r["time_to_goal"] for r in succ])) if succ else None})
    return out


def plot(rows: list[dict], grid: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import os

    files = []
    hs = grid["heights"]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    short = lambda spec: ":".join(os.path.basename(x) if "/" in x else x for x in spec.split(":"))  # noqa: E731
    for metric, label in PLOTS.items():
        fig, ax = plt.subplots(figsize=(9, 4.5))
        for k, pol in enumerate(grid["policies"]):
            for robot in grid["robots"]:
                ys = []
                for h in hs:
                    rs = [r for r in rows if r["policy"] == pol and r["robot"] == robot and r["obstacle_height"] == h]
                    if metric == "success_rate":
                        ys.append(np.mean([r["success"] for r in rs]))
                    elif metric == "fall_rate":
                        ys.append(np.mean([r["fell"] for r in rs]))
                    else:
                        vs = [r[metric] for r in rs if r[metric] is not None]
                        ys.append(np.mean(vs) if vs else np.nan)
                ax.plot(hs, ys, "o-" if robot == "standard" else "s--", color=colors[k % len(colors)],
                        label=f"{short(pol)} ({robot})")
        ax.set_xlabel("obstacle height (m)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.set_title(f"{label} vs obstacle height", fontsize=10)
        fig.tight_layout()
        name = f"{metric}_vs_height.png"
        fig.savefig(out / name, dpi=80)
        plt.close(fig)
        files.append(name)
    return files


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policies", default="tripod",
                    help="comma-separated: pgm, pgm:MODEL.json, tripod, oracle:DATASET.json, sb3:MODEL.zip, "
                    "mblind:SPEC")
    ap.add_argument("--heights", default="0,0.025,0.05,0.1", help="obstacle heights (m), each in [0, 0.15]")
    ap.add_argument("--densities", default="2", help="obstacles per m^2, each in [0, 20]")
    ap.add_argument("--paths", default="1,2,3", help="1, 2, 3 and/or random")
    ap.add_argument("--robots", default="standard", help="standard and/or weak-leg")
    ap.add_argument("--seeds", default="0-4", help="seeds: integers and ranges (0-9), each >= 0")
    ap.add_argument("--max-steps", type=int, default=200, help="control periods per episode at most")
    ap.add_argument("--threads", type=int, default=0, help="Rust threads per cell (0 = one per core)")
    ap.add_argument("--param-ramp", type=float, default=None,
                    help="seconds over which parameters blend in, [0, 10] (default: the evaluation's)")
    ap.add_argument("--address", default=None, help="Ray cluster address: run the cells as Ray tasks")
    ap.add_argument("--out", default="results/batch_eval")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    try:
        grid = parse_grid(args)
        t0 = time.perf_counter()
        rows = evaluate(grid, args.address, args.threads, progress=not args.quiet)
    except (ValueError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    summary = summarise(rows)
    plots = plot(rows, grid, out)
    (out / "results.json").write_text(json.dumps({"grid": grid, "rows": rows, "cells": summary,
                                                  "plots": plots, "wall_seconds": wall}, indent=1) + "\n")
    print(f"{len(rows)} episodes in {len(summary)} cells, {wall:.1f} s; wrote {out}/results.csv, results.json, "
          + ", ".join(plots))
    for c in summary:
        print(f"  {c['policy']:>12} h={c['obstacle_height']:<5} d={c['density']:<4} path={c['path']!s:<6} "
              f"{c['robot']:<8} success {c['success_rate']:.2f} falls {c['fall_rate']:.2f} "
              f"cross-track {c['mean_cross_track']:.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
