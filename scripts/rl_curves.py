#!/usr/bin/env python3
"""Learning curves of the RL runs against compute: every checkpoint of every run that
``scripts/train_rl.py`` wrote under ``--runs`` (``<algo>-seed<seed>/checkpoints/step<N>.zip``)
is evaluated on a fixed validation set of course episodes, and its success rate and mean
cross-track error are drawn against the CPU seconds and env steps it had used; the PGM
pipeline's cost and result are a point on the same axes, the fixed tripod (no training) a line.

Validation set: ``hexcpg evaluate``'s episodes of selection seed 1 (docs/protocol.md: a
selection seed, never a held-out one), paths 1-3 of the course, ``--val-runs`` runs each (10:
30 episodes). The RL checkpoints run in Python (``hexcpg.benchmarking.run_episodes``, the
evaluation's own meter); the PGM and the tripod through ``hexcpg evaluate`` on the same
episodes. The PGM point's CPU seconds are its pipeline's (GA + validation + training,
``train_rl.pipeline_cpu_seconds``) and its env steps the simulated seconds of its GA rollouts and
validation divided by the 0.5 s control period. Each checkpoint's evaluation is kept beside it
(``step<N>.eval.json``), so a rerun evaluates only new checkpoints.

    .venv/bin/python scripts/rl_curves.py --runs results/rl --json docs/data/rl_curves.json --png docs/data/rl_curves.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

VALIDATION_SEED = 1


def validation_specs(runs: int):
    from benchmark import protocol_episodes

    return protocol_episodes(VALIDATION_SEED, [1, 2, 3], ["nonflat"], runs)


def summarize(successes: int, falls: int, episodes: int, cross_track: float) -> dict:
    from hexcpg import _core

    lo, hi = _core.wilson(successes, episodes)
    return {"episodes": episodes, "successes": successes, "success_rate": successes / episodes,
            "success_ci95": [lo, hi], "falls": falls, "mean_cross_track_m": cross_track}


def evaluate_checkpoint(zip_path: Path, specs, threads: int) -> dict:
    from hexcpg.benchmarking import load_policy, run_episodes

    res = run_episodes(load_policy(f"sb3:{zip_path}"), specs, threads=threads)
    n = len(res)
    return summarize(sum(r.success for r in res), sum(r.fell for r in res), n,
                     sum(r.mean_cross_track for r in res) / n)


def rust_point(controllers: str, runs: int, threads: int) -> dict:
    from benchmark import hexcpg

    out = json.loads(hexcpg("evaluate", "--seed", str(VALIDATION_SEED), "--runs", str(runs), "--paths", "1,2,3",
                            "--terrains", "nonflat", "--controllers", controllers, "--threads", str(threads),
                            "--json").stdout)
    pts = {}
    for t in out["totals"]:
        if t["terrain"] == "nonflat":
            pts[t["controller"]] = summarize(t["successes"], t["falls"], t["episodes"], t["mean_cross_track_m"])
    return pts


def pgm_cost() -> dict:
    import train_rl

    cpu = train_rl.pipeline_cpu_seconds()
    docs = ROOT / "docs" / "data"
    ga = json.loads((docs / "ga_report.json").read_text())
    ds = json.loads((ROOT / "policy/data/ga_dataset.json").read_text())
    val = json.loads((docs / "validate_report.json").read_text())
    ga_sim = ga["rollouts"] * float(ds["config"]["seconds"])
    val_sim = val["rollouts"] * float(val.get("seconds", 20.0)) if "rollouts" in val else 0.0
    return {"cpu_seconds": cpu["total"], "cpu_seconds_parts": cpu, "sim_seconds": ga_sim + val_sim,
            "env_steps_equivalent": (ga_sim + val_sim) / 0.5}


def run_curves(runs_dir: Path, val_runs: int, threads: int, progress: bool) -> dict:
    import train_rl
    from tqdm import tqdm

    specs = validation_specs(val_runs)
    folders = sorted(p for p in runs_dir.glob("*-seed*") if (p / "checkpoints").is_dir())
    missing = sum(not (f / "checkpoints" / f"step{c['env_steps']}.eval.json").is_file()
                  for f in folders for c in train_rl.checkpoints(f))
    bar = tqdm(total=missing, desc="checkpoints", disable=not progress, file=sys.stderr)
    out_runs = []
    for f in folders:
        algo, seed = f.name.rsplit("-seed", 1)
        meta_path = f / "model.json"
        meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
        points = []
        for c in train_rl.checkpoints(f):
            ev_path = f / "checkpoints" / f"step{c['env_steps']}.eval.json"
            if not ev_path.is_file():
                ev_path.write_text(json.dumps(evaluate_checkpoint(Path(c["model"]), specs, threads)) + "\n")
                bar.update(1)
            ev = json.loads(ev_path.read_text())
            points.append(dict(env_steps=c["env_steps"], cpu_seconds=c["cpu_seconds"], wall_seconds=c["wall_seconds"],
                               **ev))
        out_runs.append({"algo": algo, "seed": int(seed), "engine": meta.get("engine", "sb3"),
                         "cpu_budget": meta.get("cpu_budget"), "finished": bool(meta), "points": points})
    bar.close()
    fixed = rust_point("pgm,tripod", val_runs, threads)
    return {"validation": {"seed": VALIDATION_SEED, "paths": [1, 2, 3], "terrain": "nonflat", "runs": val_runs,
                           "episodes": len(specs)},
            "runs": out_runs, "pgm": dict(fixed["pgm"], **pgm_cost()), "tripod": fixed["tripod"]}


def plot(res: dict, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    colours = {"ppo": "tab:blue", "sac": "tab:green"}
    for (row, metric, label) in ((0, "success_rate", "success rate (course, validation)"),
                                 (1, "mean_cross_track_m", "mean cross-track error (m)")):
        for col, x, xlabel in ((0, "cpu_seconds", "CPU seconds"), (1, "env_steps", "env steps")):
            ax = axes[row][col]
            for r in res["runs"]:
                pts = r["points"]
                if not pts:
                    continue
                ax.plot([p[x] for p in pts], [p[metric] for p in pts], "-o", ms=3, color=colours.get(r["algo"]),
                        alpha=1.0 if r["seed"] == 0 else 0.55, label=f"{r['algo'].upper()} seed {r['seed']}")
            pg = res["pgm"]
            px = pg["cpu_seconds"] if x == "cpu_seconds" else pg["env_steps_equivalent"]
            ax.plot([px], [pg[metric]], "*", ms=16, color="tab:red", label="PGM pipeline (GA + validation + training)")
            ax.axhline(res["tripod"][metric], color="grey", ls="--", label="fixed tripod (no training)")
            ax.set_xlabel(xlabel + ("" if x == "cpu_seconds" else " (PGM: simulated s / 0.5 s)"))
            ax.set_ylabel(label)
            if metric == "mean_cross_track_m":
                ax.set_yscale("log")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="best")
    v = res["validation"]
    fig.suptitle(f"RL learning curves at equal compute: {v['episodes']} validation course episodes (selection seed "
                 f"{v['seed']})", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default="results/rl", help="train_rl.py's --out")
    ap.add_argument("--val-runs", type=int, default=10, help="runs per path of the validation set (default 10)")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--json", default="docs/data/rl_curves.json")
    ap.add_argument("--png", default="docs/data/rl_curves.png")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    if not 1 <= args.val_runs <= 1000:
        ap.error(f"--val-runs must be in [1, 1000], got {args.val_runs}")
    res = run_curves(Path(args.runs), args.val_runs, args.threads, not args.quiet)
    res["command"] = " ".join(["scripts/rl_curves.py"] + (argv if argv is not None else sys.argv[1:]))
    Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
    plot(res, Path(args.png))
    print(f"wrote {args.json} and {args.png}")


if __name__ == "__main__":
    main()
