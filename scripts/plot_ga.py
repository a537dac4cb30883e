#!/usr/bin/env python3
"""Fitness curves and the summary table of a GA dataset (``hexcpg ga --out``).

Writes one PNG per GA run (best and mean fitness per generation, the tripod's fitness on the
same fields as a dashed line), an overview grid of every run, and prints the summary table
(best vs tripod per (robot, height, curvature), realized curvature, falls, records), also
written as ``summary.md``.

    .venv/bin/python scripts/plot_ga.py policy/data/ga_dataset.json --out results/ga
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tqdm import tqdm  # noqa: E402


def summary_rows(d: dict) -> list[dict]:
    counts: dict[int, int] = {}
    for r in d["records"]:
        counts[r["provenance"]["run"]] = counts.get(r["provenance"]["run"], 0) + 1
    rows = []
    for i, run in enumerate(d["runs"]):
        best = run["best_fitness"][-1]
        rows.append({
            "robot": run["robot"], "height": run["obstacle_height"], "curvature": run["curvature"],
            "best": best, "tripod": run["tripod_fitness"], "gain": best - run["tripod_fitness"],
            "realized": run["best_realized_curvature"], "fell": run["best_fell_fraction"],
            "records": counts.get(i, 0), "rollouts": run["rollouts"],
        })
    return rows


def table(rows: list[dict]) -> str:
    head = ("| robot | height (m) | c (1/m) | best fitness (m) | tripod (m) | gain (m) | "
            "realized c of best (1/m) | best fell on | records |")
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['height']:.3f} | {r['curvature']:+.3f} | {r['best']:.3f} | "
            f"{r['tripod']:.3f} | {r['gain']:+.3f} | {r['realized']:+.3f} | {100 * r['fell']:.0f} % | "
            f"{r['records']} |"
        )
    beats = sum(r["gain"] > 0 for r in rows)
    lines.append("")
    lines.append(f"best beats the tripod in {beats}/{len(rows)} runs")
    flat = [r for r in rows if r["height"] == 0 and r["curvature"] in (0.2, 0.4, 1.0)]
    for r in flat:
        err = (r["realized"] - r["curvature"]) / r["curvature"]
        lines.append(f"flat, {r['robot']}, c = {r['curvature']}: realized {r['realized']:.3f} "
                     f"({100 * err:+.0f} %, {'within' if abs(err) <= 0.25 else 'NOT within'} 25 %)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dataset")
    p.add_argument("--out", default="results/ga", help="folder for the PNGs and summary.md")
    args = p.parse_args(argv)
    with open(args.dataset) as f:
        d = json.load(f)
    os.makedirs(args.out, exist_ok=True)
    runs = d["runs"]
    for i, run in enumerate(tqdm(runs, desc="fitness curves", unit="run")):
        fig, ax = plt.subplots(figsize=(5, 3.2))
        g = range(1, len(run["best_fitness"]) + 1)
        ax.plot(g, run["best_fitness"], label="best", color="tab:blue")
        ax.plot(g, run["mean_fitness"], label="mean", color="tab:orange")
        ax.axhline(run["tripod_fitness"], ls="--", color="gray", label="tripod")
        ax.set_xlabel("generation")
        ax.set_ylabel("fitness: line integral (m)")
        ax.set_title(f"{run['robot']}, h = {run['obstacle_height']} m, c = {run['curvature']} 1/m")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, f"run{i:03d}_{run['robot']}_h{run['obstacle_height']}_c{run['curvature']}.png"), dpi=90)
        plt.close(fig)
    heights = sorted({r["obstacle_height"] for r in runs})
    curvs = sorted({r["curvature"] for r in runs})
    robots = sorted({r["robot"] for r in runs})
    for robot in robots:
        fig, axes = plt.subplots(len(heights), len(curvs), figsize=(2.6 * len(curvs), 1.9 * len(heights)),
                                 squeeze=False, sharex=True)
        for run in runs:
            if run["robot"] != robot:
                continue
            ax = axes[heights.index(run["obstacle_height"])][curvs.index(run["curvature"])]
            ax.plot(run["best_fitness"], color="tab:blue")
            ax.plot(run["mean_fitness"], color="tab:orange")
            ax.axhline(run["tripod_fitness"], ls="--", color="gray")
            ax.set_title(f"h {run['obstacle_height']}, c {run['curvature']}", fontsize=8)
            ax.tick_params(labelsize=7)
        fig.suptitle(f"GA fitness per generation ({robot}): best (blue), mean (orange), tripod (dashed)")
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, f"overview_{robot}.png"), dpi=90)
        plt.close(fig)
    text = table(summary_rows(d))
    with open(os.path.join(args.out, "summary.md"), "w") as f:
        f.write(text + "\n")
    print(text)
    print(f"\n{len(d['records'])} records from {len(runs)} runs; plots in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
