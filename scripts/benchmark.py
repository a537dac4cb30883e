#!/usr/bin/env python3
"""The PGM against reinforcement learning and the baselines, on the paper's evaluation protocol.

Protocol: the episodes of ``hexcpg evaluate`` (3 evaluation paths x 2 terrains, flat and the
non-flat course of rising obstacles, x 10 runs, the same episode seeds and step limits, from
``hexcpg._core.evaluation_episodes``). Controllers:

- ``pgm``     the shipped PGM (``hexcpg.PGMPolicy.default()``, or ``--pgm-model``) inferring the 18
              CPG parameters from (E, B, M) every control period;
- ``ppo``, ``sac``  stable-baselines3 policies trained by ``scripts/train_rl.py`` on random
              paths and terrains (``--ppo-model``/``--sac-model``; ``--train`` trains them first);
- ``tripod``  the fixed tripod gait steered by Pure Pursuit;
- ``oracle``  the GA-lookup controller: the dataset's parameters nearest to (E, B).

``pgm``, ``tripod`` and ``oracle`` are the Rust controllers of ``hexcpg evaluate``: the
script runs ``hexcpg evaluate --controllers ... --out DIR`` and takes its per-episode report
(``DIR/results.json``), so those rows are exactly what ``hexcpg evaluate`` measures. ``ppo``
and ``sac`` run in Python on the same episodes (``_core.evaluation_episodes``: the seeds,
configurations and step limits of ``hexcpg evaluate``; checked episode by episode), all runs
of a (terrain, path) together in the native batch, with the same measures
(``hexcpg.benchmarking``, measured by ``policy/src/eval/``'s meter): mean cross-track error
(distance to the nearest point of the path at 1 Hz), successes (reached the path's end),
time to goal (successful runs), falls. The cost table gives the offline compute (GA rollouts
or RL env steps, both also in simulated seconds, and CPU seconds where recorded) and the
online compute per control step: ``hexcpg bench --pgm --json``'s ``controller_ms_per_period``
for the PGM, the median ``predict`` latency on one observation (fastest of 3 chunks) for the others (the tripod and
oracle through ``hexcpg.benchmarking``'s wrappers of the same Rust controllers), and its share of the 0.5 s
control period.

Outputs under ``--out`` (default ``results/benchmark``): ``benchmark.json`` (everything the
tables print, plus per-episode rows), ``benchmark.png`` (bar charts per cell) and
``comparison.png`` (per terrain: success rates with their Wilson intervals, cross-track errors
with the paired interval of the difference to the PGM). ``--docs docs/NAME.json`` also writes
the docs' copy (and ``docs/NAME.png``) and regenerates docs/results.md and the README's block;
``--rescore FILE`` recomputes a stored result's comparison, tables and offline costs from its
rows and the reports its command named, running no episode; ``--merge BASE.json`` adds this
run's controllers to a result on the same episodes (a retrained model's rows replace its old
ones; identical rows are reported as reproduced). ``--smoke`` runs a tiny
version (tiny RL budgets trained on the spot, 1 path, 1 run per terrain) for the test suite.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

CONTROLLERS = ("pgm", "ppo", "sac", "tripod", "tuned-tripod", "oracle")
METRICS = {
    "mean_cross_track_m": ("mean cross-track error (m), mean over runs", "{:.3f}"),
    "successes": ("successes (reached the path's end) / runs", "{}"),
    "time_to_goal_s": ("time to goal (s), mean over successful runs", "{:.1f}"),
    "falls": ("falls / runs", "{}"),
}


def _int_list(name, text, lo, hi):
    try:
        vals = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ValueError(f"{name}: expected comma-separated integers, got {text!r}") from None
    if not vals or any(v < lo or v > hi for v in vals):
        raise ValueError(f"{name}: each value must be in [{lo}, {hi}], got {text!r}")
    return vals


RUST_CONTROLLERS = ("pgm", "tripod", "tuned-tripod", "oracle")
HEXCPG = ROOT / "target" / "release" / "hexcpg"
DEFAULT_DATASET = ROOT / "policy" / "data" / "ga_dataset.json"
DEFAULT_MODEL = ROOT / "policy" / "data" / "pgm_model.json"


def smoke_data(args, out: Path):
    """For ``--smoke`` without a shipped dataset or model: a tiny GA dataset (``hexcpg ga``, 2
    runs of 4 individuals x 1 generation) and a PGM trained on it for a few epochs."""
    out.mkdir(parents=True, exist_ok=True)
    if not args.dataset and not DEFAULT_DATASET.is_file():
        ds = out / "ga_dataset.json"
        hexcpg("ga", "--heights", "0", "--curvatures", "0,0.4", "--population", "4", "--generations", "1",
               "--fields", "1", "--seconds", "3", "--keep", "4", "--elite", "1", "--seed", str(args.seed),
               "--out", str(ds), "--json", "--quiet")
        args.dataset = str(ds)
    if not args.pgm_model and not DEFAULT_MODEL.is_file():
        model = out / "pgm_model.json"
        hexcpg("train", "--dataset", args.dataset or str(DEFAULT_DATASET), "--out", str(model), "--epochs", "20",
               "--seed", str(args.seed), "--json")
        args.pgm_model = str(model)


def protocol_episodes(seed, paths: list[int], terrains: list[str], runs: int, robot: str = "standard"):
    """The episodes of ``hexcpg evaluate`` as ``EpisodeSpec``s (meta: terrain, path, seed, run): of
    ``seed`` (an int, a list of seeds, or a dict terrain -> list of seeds), terrain by terrain."""
    if isinstance(seed, dict):
        return [s for t in terrains for s in protocol_episodes(seed[t], paths, [t], runs, robot)]
    if isinstance(seed, (list, tuple)):
        return [s for x in seed for s in protocol_episodes(int(x), paths, terrains, runs, robot)]
    from hexcpg import _core
    from hexcpg.benchmarking import EpisodeSpec

    if not hasattr(_core, "evaluation_episodes"):
        raise SystemExit("error: this build of hexcpg has no _core.evaluation_episodes; reinstall the package "
                         "(.venv/bin/python -m pip install --no-build-isolation -e .)")
    rows = _core.evaluation_episodes(seed, paths, terrains, runs, robot=robot)
    return [EpisodeSpec(int(r["episode_seed"]), r["config_json"], int(r["max_steps"]),
                        {"terrain": r["terrain"], "path": int(r["path"]), "seed": int(seed), "run": int(r["run"]),
                         "episode_seed": int(r["episode_seed"])}) for r in rows]


def hexcpg(*args: str, capture=True) -> subprocess.CompletedProcess:
    if not HEXCPG.is_file():
        raise SystemExit(f"error: {HEXCPG} not found; build it with `cargo build --release`")
    r = subprocess.run([str(HEXCPG), *args], capture_output=capture, text=True)
    if r.returncode != 0:
        raise SystemExit(f"error: hexcpg {' '.join(args)} failed ({r.returncode}): {(r.stderr or '').strip()[-2000:]}")
    return r


def run_rust_controllers(names: list[str], args, specs, out: Path) -> tuple[dict[str, list[dict]], dict]:
    """``hexcpg evaluate`` for the Rust controllers (once per distinct seed list of the terrains);
    its per-episode rows, checked against ``specs``."""
    out.mkdir(parents=True, exist_ok=True)
    model = args.pgm_model or (str(DEFAULT_MODEL) if DEFAULT_MODEL.is_file() else None)
    dataset = args.dataset or (str(DEFAULT_DATASET) if DEFAULT_DATASET.is_file() else None)
    groups: dict[tuple, list[str]] = {}
    for t in args.terrains:
        groups.setdefault(tuple(args.seeds_of[t]), []).append(t)
    want = {(s.meta["terrain"], s.meta["path"], s.meta["seed"], s.meta["run"]): s.episode_seed for s in specs}
    rows: dict[str, list[dict]] = {n: [] for n in names}
    commands, wall, cpu = [], 0.0, 0.0
    for k, (seeds, terrains) in enumerate(groups.items()):
        sub = out / f"group{k}"
        sub.mkdir(parents=True, exist_ok=True)
        cmd = ["evaluate", "--controllers", ",".join(names), "--paths", ",".join(map(str, args.paths)),
               "--terrains", ",".join(terrains), "--runs", str(args.runs), "--seeds", ",".join(map(str, seeds)),
               "--robot", args.robot, "--threads", str(args.threads), "--json", "--out", str(sub)]
        # The files themselves (not the build's embedded copies), so that Rust and the Python side
        # (oracle wrapper, cost table) read the same ones.
        if model and "pgm" in names:
            cmd += ["--model", model]
        if dataset and "oracle" in names:
            cmd += ["--dataset", dataset]
        t0, c0 = time.perf_counter(), _children_cpu()
        hexcpg(*cmd)
        wall, cpu = wall + time.perf_counter() - t0, cpu + _children_cpu() - c0
        commands.append("hexcpg " + " ".join(cmd))
        report = json.loads((sub / "results.json").read_text())
        for e in report["episodes"]:
            key = (e["terrain"], int(e["path"]), int(e["seed"]), int(e["run"]))
            if want.get(key) != int(e["episode_seed"]):
                raise SystemExit(f"error: hexcpg evaluate's episode {key} has seed {e['episode_seed']}, "
                                 f"_core.evaluation_episodes says {want.get(key)}")
            rows[e["controller"]].append({
                "terrain": e["terrain"], "path": int(e["path"]), "seed": int(e["seed"]), "run": int(e["run"]),
                "episode_seed": int(e["episode_seed"]), "success": bool(e["success"]), "fell": bool(e["fell"]),
                "sim_time": float(e["time_s"]), "time_to_goal": float(e["time_s"]) if e["success"] else None,
                "mean_cross_track": float(e["mean_cross_track_m"]), "progress": float(e["progress"]),
            })
    order = {key: i for i, key in enumerate(want)}
    for n in names:
        rows[n].sort(key=lambda r: order[(r["terrain"], r["path"], r["seed"], r["run"])])
        if len(rows[n]) != len(specs):
            raise SystemExit(f"error: hexcpg evaluate returned {len(rows[n])} episodes for {n}, expected {len(specs)}")
    return rows, {"wall_s": wall, "cpu_s": cpu, "command": " ; ".join(commands)}


def _children_cpu() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def make_policy(name: str, args):
    """A Python policy for ``ppo``/``sac`` (the models) and the Python wrappers of the Rust
    controllers (used for their online latency)."""
    from hexcpg.benchmarking import load_policy

    if name in args.rl_models:
        path = args.rl_models[name]
        if not os.path.isfile(path):
            algo = name.split("-")[0]
            raise SystemExit(f"error: --{algo}-model {path}: no such file; run scripts/train_rl.py first or pass --train")
        return load_policy("sb3:" + path)
    if name in ("tripod", "tuned-tripod"):
        return load_policy(name)
    if name == "oracle":
        path = args.dataset or (str(DEFAULT_DATASET) if DEFAULT_DATASET.is_file() else None)
        return load_policy("oracle:" + path) if path else None
    return None


def aggregate(rows: list[dict]) -> dict:
    runs = len(rows)
    succ = [r for r in rows if r["success"]]
    return {
        "runs": runs,
        "mean_cross_track_m": float(np.mean([r["mean_cross_track"] for r in rows])) if rows else None,
        "successes": len(succ),
        "time_to_goal_s": float(np.mean([r["time_to_goal"] for r in succ])) if succ else None,
        "falls": sum(1 for r in rows if r["fell"]),
    }


def compare(rows_of: dict[str, list[dict]], names: list[str], terrains: list[str]) -> dict:
    """Per terrain: every controller's successes with their Wilson 95 % interval, falls,
    time-outs and mean cross-track error; and against the PGM on the same episodes (paired by
    path and episode seed): McNemar's exact test of the successes (``b`` only the PGM, ``c`` only
    the other), the paired success-rate difference and the paired mean cross-track difference
    (both other - PGM) with their 95 % t intervals.
    Computed by ``hexcpg evaluate``'s own totals and comparison (``policy/src/eval/report.rs``
    through ``_core``), with the other controller first so that its differences are other - PGM."""
    from hexcpg import _core

    def tuples(rows):
        return [(r["path"], r["episode_seed"], bool(r["success"]), bool(r["fell"]), r["mean_cross_track"])
                for r in rows]

    out = {}
    for t in terrains:
        eps = {n: tuples([r for r in rows_of[n] if r["terrain"] == t]) for n in names}
        summary = {}
        for n in names:
            if not eps[n]:
                summary[n] = {"episodes": 0, "successes": 0, "success_ci95": list(_core.wilson(0, 0)), "falls": 0,
                              "timeouts": 0, "mean_cross_track_m": None}
                continue
            tot = _core.episode_totals(t, n, eps[n])
            summary[n] = {k: tot[k] for k in ("episodes", "successes", "success_ci95", "falls", "timeouts",
                                              "mean_cross_track_m")}
        vs = {}
        if "pgm" in names:
            for n in names:
                if n == "pgm":
                    continue
                c = _core.compare_episodes(t, n, eps[n], "pgm", eps["pgm"])
                vs[n] = {"episodes": c["episodes"], "pgm_only": c["second_only"], "other_only": c["first_only"],
                         "mcnemar_p": c["mcnemar_p"], "mcnemar_mid_p": c["mcnemar_mid_p"],
                         "success_difference": c["success_difference"],
                         "cross_track_difference_m": c["cross_track_difference_m"]}
        out[t] = {"summary": summary, "vs_pgm": vs}
    return out


def cells_of(specs):
    seen = []
    for s in specs:
        c = (s.meta["terrain"], s.meta["path"])
        if c not in seen:
            seen.append(c)
    return seen


def print_tables(result: dict) -> str:
    text = render_tables(result)
    print(text, flush=True)
    return text


def render_tables(result: dict) -> str:
    """The metric and cost tables (markdown) of a result, as printed."""
    lines = []
    cells = [tuple(c) for c in result["cells"]]
    names = [c for c in result["controllers"]]
    head = "| controller | " + " | ".join(f"{t} p{p}" for t, p in cells) + " | all |"
    sep = "|---" * (len(cells) + 2) + "|"
    for key, (title, fmt) in METRICS.items():
        lines.append(f"\n{title}:\n")
        lines.append(head)
        lines.append(sep)
        for name in names:
            agg = result["aggregates"][name]
            vals = []
            for t, p in cells + [("all", 0)]:
                a = agg[f"{t}/{p}"] if t != "all" else agg["all"]
                v = a[key]
                if v is None:
                    vals.append("n/a")
                elif key in ("successes", "falls"):
                    vals.append(f"{v}/{a['runs']}")
                else:
                    vals.append(fmt.format(v))
            lines.append(f"| {name} | " + " | ".join(vals) + " |")
    for t, comp in (result.get("comparison") or {}).items():
        lines.append(f"\n{t}: successes with Wilson 95 % intervals, and each controller against the PGM on the same "
                     "episodes (b = only the PGM succeeded, c = only the other; McNemar's exact p; cross-track "
                     "difference other - PGM with its paired 95 % t interval; the success-rate difference, "
                     "likewise, where recorded):\n")
        rate = any("success_difference" in v for v in comp["vs_pgm"].values())
        lines.append("| controller | successes | 95 % CI | falls | time-outs | mean cross-track (m) | b | c | p "
                     "| cross-track difference (m) |" + (" success-rate difference |" if rate else ""))
        lines.append("|---|---|---|---|---|---|---|---|---|---|" + ("---|" if rate else ""))
        for name in names:
            sm = comp["summary"][name]
            v = comp["vs_pgm"].get(name)
            ct = "n/a" if sm["mean_cross_track_m"] is None else f"{sm['mean_cross_track_m']:.3f}"
            est = lambda e: f"{e['value']:+.3f} [{e['ci95'][0]:+.3f}, {e['ci95'][1]:+.3f}]"  # noqa: E731
            tail = "| - | - | - | - |" if v is None else (
                f"| {v['pgm_only']} | {v['other_only']} | {v['mcnemar_p']:.2g} | {est(v['cross_track_difference_m'])} |")
            if rate:
                sd = None if v is None else v.get("success_difference")
                tail += " - |" if sd is None else f" {est(sd)} |"
            lines.append(f"| {name} | {sm['successes']}/{sm['episodes']} | [{sm['success_ci95'][0]:.3f}, "
                         f"{sm['success_ci95'][1]:.3f}] | {sm['falls']} | {sm['timeouts']} | {ct} " + tail)
    lines.append("\ncost (offline: compute to build the controller; online: per 0.5 s control step):\n")
    lines.append("| controller | offline work | offline simulated s | offline wall s | offline CPU s "
                 "| online ms / step | % of period |")
    lines.append("|---|---|---|---|---|---|---|")
    for name in names:
        c = result["cost"][name]
        fmt = lambda k: "n/a" if c.get(k) is None else f"{c[k]:.0f}"  # noqa: E731
        cpu = fmt("offline_cpu_s") + (" (wall x threads)" if c.get("offline_cpu_note") else "")
        lines.append(f"| {name} | {c['offline_work']} | {fmt('offline_sim_s')} | {fmt('offline_wall_s')} | {cpu} "
                     f"| {c['online_ms']:.3f} | "
                     f"{100 * c['online_ms'] / 1000 / c['control_period_s']:.3f} |")
    return "\n".join(lines)


def plot(result: dict, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = [tuple(c) for c in result["cells"]]
    names = result["controllers"]
    fig, axes = plt.subplots(1, 4, figsize=(18, 4.2))
    x = np.arange(len(cells))
    w = 0.8 / max(1, len(names))
    for ax, (key, (title, _)) in zip(axes, METRICS.items()):
        for k, name in enumerate(names):
            vals = [result["aggregates"][name][f"{t}/{p}"][key] for t, p in cells]
            vals = [np.nan if v is None else v for v in vals]
            ax.bar(x + (k - (len(names) - 1) / 2) * w, vals, w, label=name)
        ax.set_xticks(x, [f"{t}\npath {p}" for t, p in cells])
        ax.set_title(title, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(names), fontsize=9)
    fig.suptitle(f"HexCPG benchmark ({_episodes_text(result['protocol'])}, "
                 f"robot {result['protocol'].get('robot', 'standard')})")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _episodes_text(proto: dict) -> str:
    seeds = proto.get("seeds") or {}
    if any(len(v) > 1 for v in seeds.values()):
        return f"{proto['runs']} runs x seeds " + ", ".join(f"{t} {min(v)}-{max(v)}" for t, v in seeds.items())
    return f"{proto['runs']} runs per cell, seed {proto['seed']}"


def plot_comparison(result: dict, path: Path):
    """The comparison per terrain: each controller's success rate with its Wilson 95 % interval,
    and its mean cross-track error with the paired 95 % interval of its difference to the PGM's
    (drawn around its own mean)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    comp, names = result["comparison"], result["controllers"]
    fig, axes = plt.subplots(2, len(comp), figsize=(6.5 * len(comp), 7.5), squeeze=False)
    y = np.arange(len(names))[::-1]
    colors = ["tab:blue" if n == "pgm" else "tab:orange" if n.startswith(("ppo", "sac")) else "tab:gray"
              for n in names]
    for j, (t, c) in enumerate(comp.items()):
        sm = c["summary"]
        rate = np.array([sm[n]["successes"] / sm[n]["episodes"] if sm[n]["episodes"] else np.nan for n in names])
        lo = np.array([sm[n]["success_ci95"][0] for n in names])
        hi = np.array([sm[n]["success_ci95"][1] for n in names])
        ax = axes[0, j]
        ax.barh(y, rate, color=colors, xerr=np.maximum(0.0, [rate - lo, hi - rate]), capsize=3)
        ax.set_yticks(y, [f"{n} ({sm[n]['successes']}/{sm[n]['episodes']})" for n in names], fontsize=8)
        ax.set_xlim(0, 1.02)
        ax.set_title(f"{t}: success rate, Wilson 95 % interval", fontsize=10)
        ax.grid(axis="x", alpha=0.3)
        ax = axes[1, j]
        ct = np.array([np.nan if sm[n]["mean_cross_track_m"] is None else sm[n]["mean_cross_track_m"] for n in names])
        err = []
        for n in names:
            v = c["vs_pgm"].get(n)
            d = None if v is None else v["cross_track_difference_m"]
            err.append([0.0, 0.0] if d is None or not np.all(np.isfinite(d["ci95"]))
                       else [d["value"] - d["ci95"][0], d["ci95"][1] - d["value"]])
        err = np.maximum(0.0, np.array(err).T)
        ax.barh(y, ct, color=colors, xerr=err, capsize=3)
        ax.set_yticks(y, names, fontsize=8)
        ax.set_xscale("log")
        ax.set_title(f"{t}: mean cross-track error (m); whiskers: paired 95 % CI of the difference to the PGM",
                     fontsize=8)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"HexCPG: every controller on the same episodes ({_episodes_text(result['protocol'])}, "
                 f"robot {result['protocol'].get('robot', 'standard')}); blue PGM, orange RL, gray baselines")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _json_file(path):
    if not path:
        return {}
    p = Path(path)
    if not p.exists() and p.parent == Path("docs") and (Path("docs") / "data" / p.name).exists():
        # A result recorded before the generated files moved to docs/data/ names docs/NAME.json.
        path = Path("docs") / "data" / p.name
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise SystemExit(f"error: cannot read {path}: {e}") from None


def offline_cost(name: str, args, rl_meta: dict) -> dict:
    """Offline compute: RL env steps with wall and CPU seconds (``model.json``), or the GA's
    rollouts (dataset) with the wall seconds of ``hexcpg ga --json`` (``--ga-report``; CPU seconds
    from its ``cpu_seconds`` when present, else wall x threads), those of the dataset's validation
    (``--validate-report``) and, for the PGM, those of ``hexcpg train --json``
    (``--pgm-train-report``)."""
    if name in args.rl_models:
        m = rl_meta.get(name) or {}
        steps = m.get("env_steps")
        return {"offline_work": f"{steps} RL env steps" if steps else "RL training (unrecorded)",
                "offline_sim_s": steps * 0.5 if steps else None, "offline_wall_s": m.get("wall_seconds"),
                "offline_cpu_s": m.get("cpu_seconds")}
    if name == "tripod":
        return {"offline_work": "none (hand-set gait)", "offline_sim_s": 0.0, "offline_wall_s": 0.0,
                "offline_cpu_s": 0.0}
    if name == "tuned-tripod":
        t = json.loads((ROOT / "policy/data/tuned_tripod.json").read_text())
        n = sum(int(p.get("episodes", 0)) for p in t.get("points", []))
        return {"offline_work": f"grid search, {n} selection episodes" if n else "grid search",
                "offline_sim_s": None, "offline_wall_s": None, "offline_cpu_s": None}
    ga = ga_cost(args)
    rep = _json_file(args.ga_report)
    work = f"{ga['rollouts']} GA rollouts" if ga.get("rollouts") is not None else "GA dataset (size unrecorded)"
    wall = rep.get("wall_seconds")
    # CPU seconds when the report has them (added from `time`), else wall x threads (an upper bound).
    cpu = rep.get("cpu_seconds", wall * rep.get("threads", 1) if wall is not None else None)
    note = None if "cpu_seconds" in rep or cpu is None else "wall x threads (upper bound)"
    sim = ga.get("sim_s")
    val = _json_file(getattr(args, "validate_report", None))
    if val and cpu is not None and val.get("cpu_seconds") is not None:
        work += f" + validation ({val.get('rollouts', '?')} rollouts)"
        cpu += val["cpu_seconds"]
        wall = wall + val["wall_seconds"] if wall is not None and val.get("wall_seconds") is not None else None
        words = shlex.split(val.get("command", ""))
        secs = words[words.index("--seconds") + 1] if "--seconds" in words[:-1] else None
        sim = sim + int(val.get("rollouts", 0)) * float(secs) if sim is not None and secs else None
    if name == "pgm":
        tr = _json_file(args.pgm_train_report)
        work += " + PGM training"
        if wall is not None and tr.get("wall_seconds") is not None:
            wall += tr["wall_seconds"]
            cpu += tr.get("cpu_seconds", tr["wall_seconds"])
        else:
            wall = cpu = None
    return {"offline_work": work, "offline_sim_s": sim, "offline_wall_s": wall,
            "offline_cpu_s": cpu, "offline_cpu_note": note}


def ga_cost(args) -> dict:
    """GA rollouts (and simulated seconds) of the dataset behind the PGM and the oracle: the
    dataset file's run summaries (``rollouts``) and its GA config (``seconds`` per rollout)."""
    path = args.dataset or (str(DEFAULT_DATASET) if DEFAULT_DATASET.is_file() else None)
    if not path:
        return {}
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}
    rollouts = sum(int(r.get("rollouts", 0)) for r in d.get("runs", []))
    cfg = d.get("config") or {}

    def find(obj, key):
        if isinstance(obj, dict):
            if key in obj and isinstance(obj[key], (int, float)):
                return obj[key]
            for v in obj.values():
                got = find(v, key)
                if got is not None:
                    return got
        return None

    secs = find(cfg, "seconds")
    return {"rollouts": rollouts, "sim_s": rollouts * float(secs) if secs else None,
            "cpu_s": find(cfg, "cpu_seconds")}


def pgm_online_ms(args) -> tuple[float, str]:
    model = args.pgm_model or (str(DEFAULT_MODEL) if DEFAULT_MODEL.is_file() else None)
    cmd = ["bench", "--pgm", "--json"] + (["--model", model] if model else [])
    b = json.loads(hexcpg(*cmd).stdout)
    return float(b["controller_ms_per_period"]), "hexcpg bench --pgm: controller_ms_per_period (Rust)"


def run(args) -> dict:
    from tqdm import tqdm

    from hexcpg.benchmarking import policy_latency_ms, run_episodes

    t_start = time.perf_counter()
    out = Path(args.out)
    rl_meta = {}
    if args.smoke:
        smoke_data(args, out / "smoke-data")
    if args.train:
        import train_rl

        for algo in ("ppo", "sac"):
            if algo in args.controllers:
                steps = args.ppo_steps if algo == "ppo" else args.sac_steps
                tiny = {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 2},
                        "sac": {"learning_starts": 64, "batch_size": 64}}[algo] if args.smoke else None
                meta = train_rl.train(algo, steps, seed=args.seed, out=args.rl_out, progress=not args.quiet,
                                      checkpoint_every=0 if args.smoke else 10_000,
                                      max_episode_steps=args.rl_max_episode_steps, hyper=tiny)
                setattr(args, f"{algo}_model", meta["model"])
    # Every RL model: the first of each algorithm is named after it (`ppo`), the others after
    # their training seed (`ppo-seed1`).
    args.rl_models = {}
    controllers = []
    for name in args.controllers:
        if name not in ("ppo", "sac"):
            controllers.append(name)
            continue
        for k, path in enumerate(p for p in getattr(args, f"{name}_model").split(",") if p):
            meta_path = Path(path).with_suffix(".json")
            meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
            rl_name = name if k == 0 else f"{name}-seed{meta.get('seed', k)}"
            args.rl_models[rl_name] = path
            controllers.append(rl_name)
            if meta:
                rl_meta[rl_name] = meta
    args.controllers = controllers

    specs = protocol_episodes(args.seeds_of, args.paths, args.terrains, args.runs, args.robot)
    cells = cells_of(specs)
    result = {"protocol": {"seed": args.seed, "seeds": args.seeds_of, "paths": args.paths, "terrains": args.terrains,
                           "runs": args.runs,
                           "robot": args.robot, "episodes": len(specs),
                           "source": "hexcpg._core.evaluation_episodes = hexcpg evaluate's episodes"},
              "controllers": list(args.controllers), "cells": [list(c) for c in cells],
              "aggregates": {}, "cost": {}, "episodes": {}, "rl_training": rl_meta}
    rows_of: dict[str, list[dict]] = {}
    rust = [c for c in args.controllers if c in RUST_CONTROLLERS]
    if rust:
        got, info = run_rust_controllers(rust, args, specs, out / "evaluate")
        rows_of.update(got)
        result["hexcpg_evaluate"] = info
    py = [c for c in args.controllers if c not in RUST_CONTROLLERS]
    bar = tqdm(total=len(py) * sum(s.max_steps for s in specs), desc="benchmark (RL)", unit="step",
               disable=args.quiet or not py, file=sys.stderr)
    policies = {}
    for name in py:
        policy = policies[name] = make_policy(name, args)
        t0 = time.perf_counter()
        res = []
        for cell in cells:  # each cell's runs together in the native batch
            cell_specs = [s for s in specs if (s.meta["terrain"], s.meta["path"]) == cell]
            start = bar.n
            res += run_episodes(policy, cell_specs, threads=args.threads, progress=bar.update)
            bar.update(start + sum(s.max_steps for s in cell_specs) - bar.n)
        rows = []
        for r in res:
            d = r.to_dict()
            rows.append({k: d[k] for k in ("terrain", "path", "seed", "run", "episode_seed", "success", "fell", "sim_time",
                                           "time_to_goal", "mean_cross_track", "steps", "return")})
        rows_of[name] = rows
        result.setdefault("python_eval_wall_s", {})[name] = time.perf_counter() - t0
    bar.close()
    from hexcpg import _core

    # One observation to time the policies on: the first protocol episode's at its reset.
    obs0 = _core.EpisodeHandle(specs[0].episode_seed, specs[0].config_json).observe()
    for name in args.controllers:
        rows = rows_of[name]
        result["episodes"][name] = rows
        agg = {f"{t}/{p}": aggregate([r for r in rows if (r["terrain"], r["path"]) == (t, p)]) for t, p in cells}
        agg["all"] = aggregate(rows)
        result["aggregates"][name] = agg
        cost = offline_cost(name, args, rl_meta)
        if name == "pgm":
            ms, src = pgm_online_ms(args)
        else:
            pol = policies.get(name) or make_policy(name, args)
            if pol is None:
                ms, src = float("nan"), "n/a (no dataset file for the Python wrapper)"
            else:
                ms = policy_latency_ms(pol, obs0, repeats=50 if args.smoke else 300)
                src = "predict on one observation (Python)" + (" wrapper of the Rust controller" if name in rust else "")
        cost.update(online_ms=ms, online_source=src, control_period_s=0.5)
        result["cost"][name] = cost
    result["comparison"] = compare(rows_of, args.controllers, args.terrains)
    result["wall_seconds"] = time.perf_counter() - t_start
    return result


def rescore(path: Path, args, ap) -> None:
    """`--rescore`: the aggregates, comparison and tables of `path` recomputed from its per-episode rows, and
    its offline costs from the reports its own command named (plus this call's
    ``--validate-report``); the measured online latencies are kept."""
    try:
        result = json.loads(path.read_text())
        rows_of, names, terrains = result["episodes"], result["controllers"], result["protocol"]["terrains"]
        result["comparison"] = compare(rows_of, names, terrains)
        cells = [tuple(c) for c in result["cells"]]
        for name in names:
            rows = rows_of[name]
            agg = {f"{t}/{p}": aggregate([r for r in rows if (r["terrain"], r["path"]) == (t, p)]) for t, p in cells}
            agg["all"] = aggregate(rows)
            result["aggregates"][name] = agg
        old = ap.parse_args(shlex.split(result["command"])[1:])
        rl_meta = result.get("rl_training") or {}
    except (OSError, ValueError, KeyError, TypeError) as e:
        ap.error(f"--rescore: {path} is not a benchmark.json with per-episode rows of (path, seed, run) "
                 f"({type(e).__name__}: {e})")
    old.validate_report = args.validate_report or old.validate_report
    old.rl_models = {n: None for n in names if n.partition("-seed")[0] in ("ppo", "sac")}
    for name in names if not args.keep_costs else []:
        online = {k: v for k, v in result["cost"][name].items() if k.startswith("online") or k == "control_period_s"}
        result["cost"][name] = {**offline_cost(name, old, rl_meta), **online}
    result["tables"] = render_tables(result)
    result["rescore_command"] = " ".join(["scripts/benchmark.py"] + (args.argv if args.argv is not None else sys.argv[1:]))
    path.write_text(json.dumps(result, indent=1) + "\n")
    print(result["tables"])
    png = path.with_name("comparison.png")
    plot_comparison(result, png)
    print(f"rescored {path}; wrote {png}")
    if args.docs:
        write_docs(path, png, args.docs)


def parser() -> argparse.ArgumentParser:
    """The command line (the module docstring is its help)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--controllers", default=",".join(CONTROLLERS), help=f"subset of {','.join(CONTROLLERS)}")
    ap.add_argument("--paths", default="1,2,3")
    ap.add_argument("--terrains", default="flat,nonflat")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", default=None, help="evaluation seeds of every terrain instead of --seed, "
                    "comma-separated numbers or ranges (100-107)")
    ap.add_argument("--flat-seeds", default=None, help="the flat terrain's seeds instead of --seeds")
    ap.add_argument("--heldout", action="store_true", help="the protocol's held-out report (docs/protocol.md): "
                    "course seeds 100-107, flat seeds 100-103, 30 runs, paths 1-3")
    ap.add_argument("--threads", type=int, default=0, help="Rust threads (0 = one per core)")
    ap.add_argument("--robot", default="standard", help="robot model of every episode: standard or weak-leg")
    ap.add_argument("--pgm-model", default=None, help="PGM model JSON (default: the shipped model)")
    ap.add_argument("--dataset", default=None, help="GA dataset JSON of the oracle and the GA cost "
                    "(default: the shipped dataset)")
    ap.add_argument("--ga-report", default=None, help="`hexcpg ga --json` output of the dataset (its wall "
                    "seconds and threads, for the cost table)")
    ap.add_argument("--pgm-train-report", default=None, help="`hexcpg train --json` output of the model (cost table)")
    ap.add_argument("--validate-report", default=None,
                    help="`scripts/cpu_time.py ... hexcpg validate` output for the dataset "
                         "(docs/data/validate_report.json): its CPU seconds join the PGM's and the oracle's offline cost")
    ap.add_argument("--ppo-model", default="results/rl/ppo-seed0/model.zip",
                    help="PPO model(s), comma-separated: the first is the row `ppo`, the others `ppo-seed<N>`")
    ap.add_argument("--sac-model", default="results/rl/sac-seed0/model.zip", help="SAC model(s), as --ppo-model")
    ap.add_argument("--train", action="store_true", help="train PPO and SAC first (scripts/train_rl.py budget)")
    ap.add_argument("--ppo-steps", type=int, default=None)
    ap.add_argument("--sac-steps", type=int, default=None)
    ap.add_argument("--rl-out", default="results/rl")
    ap.add_argument("--rl-max-episode-steps", type=int, default=200)
    ap.add_argument("--out", default="results/benchmark")
    ap.add_argument("--smoke", action="store_true", help="tiny version: PPO and SAC trained on 128 env steps, path 1, 1 run per terrain")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--rescore", default=None, metavar="BENCHMARK.json",
                    help="run nothing: recompute the comparison and the tables of a benchmark.json from its "
                         "stored per-episode rows (after a change to the statistics) and write it back; with "
                         "--docs, the docs' copy too")
    ap.add_argument("--keep-costs", action="store_true",
                    help="with --rescore: keep the stored offline costs instead of recomputing them from the "
                         "reports the result's command named (for a result whose reports are not kept)")
    ap.add_argument("--merge", default=None, metavar="BASE.json",
                    help="after the run, merge its controllers into BASE.json (a result on the same episodes; "
                         "rewritten in place): identical rows are reported as reproduced, differing rows (a "
                         "retrained model) replace the base's; with --docs, the docs' copy is the merged result")
    ap.add_argument("--docs", default=None, metavar="FILE.json",
                    help="also write benchmark.json to FILE.json (docs/data/benchmark.json, docs/data/benchmark_heldout.json, "
                         "docs/data/benchmark_heldout_weakleg.json) and regenerate docs/results.md and the README's "
                         "results block from it (scripts/results_md.py)")
    return ap


def check_args(args, ap) -> None:
    """Validates and normalises the parsed flags in place (an `error:` line and exit 2 on bad input):
    controllers, paths, terrains by their canonical names, robot, seeds, runs, the smoke and RL
    step settings."""
    import train_rl

    if args.merge is not None and not Path(args.merge).is_file():
        ap.error(f"--merge: {args.merge} is not a file")
    args.controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    bad = [c for c in args.controllers if c not in CONTROLLERS]
    if bad or not args.controllers:
        ap.error(f"--controllers: unknown {bad}; allowed: {','.join(CONTROLLERS)}")
    try:
        args.paths = _int_list("--paths", args.paths, 1, 3)
    except ValueError as e:
        ap.error(str(e))
    from hexcpg import _core

    terrains = [t.strip() for t in args.terrains.split(",") if t.strip()]
    try:  # the evaluation's terrains, by their canonical names
        args.terrains = [e["terrain"] for e in _core.evaluation_episodes(0, [1], terrains, 1)] if terrains else []
    except ValueError as e:
        ap.error(f"--{e}")
    if not args.terrains:
        ap.error("--terrains: give at least one terrain")
    if args.robot not in _core.ROBOT_PRESETS:
        ap.error(f"--robot must be one of {', '.join(_core.ROBOT_PRESETS)}, got {args.robot!r}")
    def seed_list(name, text):
        out = []
        for part in text.split(","):
            a, _, b = part.strip().partition("-")
            try:
                lo, hi = int(a), int(b or a)
            except ValueError:
                ap.error(f"{name}: expected numbers or ranges like 100-107, got {text!r}")
            if lo < 0 or hi < lo or hi - lo > 10_000:
                ap.error(f"{name}: bad range {part!r}")
            out += list(range(lo, hi + 1))
        return out

    if args.heldout:
        args.seeds, args.flat_seeds, args.runs, args.paths = "100-107", "100-103", 30, [1, 2, 3]
    seeds = seed_list("--seeds", args.seeds) if args.seeds else [args.seed]
    flat = seed_list("--flat-seeds", args.flat_seeds) if args.flat_seeds else seeds
    args.seeds_of = {t: (flat if t == "flat" else seeds) for t in args.terrains}
    if args.runs < 1 or args.runs > 1000:
        ap.error(f"--runs must be in [1, 1000], got {args.runs}")
    if args.smoke:
        args.train = True
        args.paths, args.runs = args.paths[:1], 1
        args.ppo_steps = args.ppo_steps or 128
        args.sac_steps = args.sac_steps or 128
        args.rl_max_episode_steps = 16
        if args.rl_out == "results/rl":
            args.rl_out = str(Path(args.out) / "rl")
    args.ppo_steps = args.ppo_steps or train_rl.DEFAULT_STEPS["ppo"]
    args.sac_steps = args.sac_steps or train_rl.DEFAULT_STEPS["sac"]
    if args.ppo_steps < 1 or args.sac_steps < 1:
        ap.error("--ppo-steps and --sac-steps must be >= 1")


def write_outputs(result: dict, args, argv) -> None:
    """benchmark.json, its figures and tables under ``--out``; then ``--merge`` and ``--docs``."""
    result["command"] = " ".join(["scripts/benchmark.py"] + (argv if argv is not None else sys.argv[1:]))
    text = print_tables(result)
    result["tables"] = text
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "benchmark.json").write_text(json.dumps(result, indent=1) + "\n")
    plot(result, out / "benchmark.png")
    plot_comparison(result, out / "comparison.png")
    print(f"\nwall time {result['wall_seconds']:.1f} s; wrote {out / 'benchmark.json'}, {out / 'benchmark.png'} "
          f"and {out / 'comparison.png'}")
    if args.merge:
        base_path = Path(args.merge)
        merged = merge(json.loads(base_path.read_text()), result)
        base_path.write_text(json.dumps(merged, indent=1) + "\n")
        plot_comparison(merged, base_path.with_name("comparison.png"))
        m = merged["merged"][-1]
        print(f"merged into {base_path}: reproduced {m['reproduced']}, replaced {m['replaced']}, added {m['added']}")
        if args.docs:
            write_docs(base_path, base_path.with_name("comparison.png"), args.docs)
    elif args.docs:
        write_docs(out / "benchmark.json", out / "comparison.png", args.docs)




def main(argv=None):
    ap = parser()
    args = ap.parse_args(argv)

    if args.docs is not None:
        import results_md

        known = {v[0] for k, v in results_md.INPUTS.items() if k.startswith("benchmark")}
        if args.docs not in known:
            ap.error(f"--docs must be one of {', '.join(sorted(known))} (the files docs/results.md reads), "
                     f"got {args.docs!r}")

    args.argv = argv
    if args.rescore is not None:
        return rescore(Path(args.rescore), args, ap)
    check_args(args, ap)
    result = run(args)
    write_outputs(result, args, argv)


def merge(base: dict, new: dict) -> dict:
    """`--merge`: `base` with the controllers of `new` (a run on the same episodes) in it. A
    controller in both whose rows are identical is *reproduced* (the base's rows stay: a check of
    determinism); one whose rows differ (a retrained model) is *replaced* by the new rows, costs
    and training record; one only in `new` is *added*. The comparison and tables are recomputed."""
    keys = ("seeds", "paths", "terrains", "runs", "robot", "episodes")
    if any(base["protocol"].get(k) != new["protocol"].get(k) for k in keys):
        raise SystemExit("error: --merge: the base result's protocol differs from this run's "
                         f"({ {k: base['protocol'].get(k) for k in keys} } vs { {k: new['protocol'].get(k) for k in keys} })")
    out = json.loads(json.dumps(base))
    done = {"command": new["command"], "reproduced": [], "replaced": [], "added": []}
    for name in new["controllers"]:
        if name in out["controllers"]:
            if out["episodes"][name] == new["episodes"][name]:
                done["reproduced"].append(name)
                continue
            done["replaced"].append(name)
        else:
            done["added"].append(name)
            out["controllers"].append(name)
        for part in ("episodes", "aggregates", "cost"):
            out[part][name] = new[part][name]
        if name in (new.get("rl_training") or {}):
            out.setdefault("rl_training", {})[name] = new["rl_training"][name]
        if name in (new.get("python_eval_wall_s") or {}):
            out.setdefault("python_eval_wall_s", {})[name] = new["python_eval_wall_s"][name]
    out["comparison"] = compare(out["episodes"], out["controllers"], out["protocol"]["terrains"])
    out.setdefault("merged", []).append(done)
    out["tables"] = render_tables(out)
    return out


def write_docs(json_path: Path, png: Path, docs: str) -> None:
    """`--docs`: the docs' copy of a result (and its comparison figure beside it, same stem), then
    docs/results.md and the README's block regenerated."""
    import shutil

    import results_md

    dest = results_md.ROOT / docs
    dest.write_text(json_path.read_text())
    shutil.copyfile(png, dest.with_suffix(".png"))
    print(f"wrote {docs} and {dest.with_suffix('.png').relative_to(results_md.ROOT)}")
    results_md.main([])


if __name__ == "__main__":
    main()
