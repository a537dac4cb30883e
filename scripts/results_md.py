#!/usr/bin/env python3
"""Writes docs/results.md, and the results block of README.md, from the JSON the commands produce.

Every figure in those tables is read from a committed file (docs/*.json, docs/data/robot_axis.csv, the
shipped policy/data/*.json); each table names the file and the command that reproduces it. To
refresh a table: run its command, then this script. Standard library only.

    python scripts/results_md.py           # rewrite docs/results.md and README.md's block
    python scripts/results_md.py --check   # exit 1 if either is stale (CI)
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS_MD = "docs/results.md"
README = "README.md"
BEGIN = "<!-- results:begin -->"
END = "<!-- results:end -->"
HEXCPG = "target/release/hexcpg"
PY = ".venv/bin/python"

#: Each input: the file (relative to the repository root) and the command that writes it.
INPUTS = {
    "evaluation": ("docs/data/evaluation.json", f"{HEXCPG} evaluate --json > docs/data/evaluation.json"),
    "model": ("policy/data/pgm_model.json", f"{HEXCPG} train --out policy/data/pgm_model.json"),
    "dataset": ("policy/data/ga_dataset.json", None),  # command built from the file's config
    "bench": ("docs/data/bench.json", f"{HEXCPG} bench --seconds 20 --json > docs/data/bench.json"),
    "bench_multibody": ("docs/data/bench_multibody.json",
                        f"{HEXCPG} bench --joints multibody --seconds 5 --json > docs/data/bench_multibody.json"),
    "mujoco": ("docs/data/mujoco_compare.json",
               f"{PY} scripts/mujoco_compare.py --compare {HEXCPG} --equal-accuracy docs/data/rate_settings.json "
               "--hexcpg-setting 120:2:4:1 --rounds 9 --json > docs/data/mujoco_compare.json"),
    "rate_settings": ("docs/data/rate_settings.json",
                      f"{PY} scripts/rate_settings.py --out docs/data/rate_settings.json"),
    "rate_sweep_settings": ("docs/data/rate_sweep_settings.json",
                            f"{PY} scripts/rate_sweep.py --settings 240:1:4:1,200:1:5:1,160:1:10:1,120:1:10:1 "
                            "--out docs/data/rate_sweep_settings.json"),
    "walking_rates": ("docs/data/walking_rates.json",
                      f"{PY} scripts/walking_rates.py --out docs/data/walking_rates.json"),
    "walking_rates_reuse": ("docs/data/walking_rates_reuse.json",
                            f"{PY} scripts/walking_rates.py --settings 120:2:4:1,120:2:4:1:1,120:2:4:1:2,120:2:4:1:4 "
                            "--measured-costs --out docs/data/walking_rates_reuse.json"),
    "rate_sweep_reuse": ("docs/data/rate_sweep_reuse.json",
                         f"{PY} scripts/rate_sweep.py --settings 120:2:4:1,120:2:4:1:4 --out docs/data/rate_sweep_reuse.json"),
    "rate_sweep_rates": ("docs/data/rate_sweep_rates.json",
                         f"{PY} scripts/rate_sweep.py --settings 240:1:4:1,120:2:4:1,80:3:3:1,120:2:3:1 "
                         "--out docs/data/rate_sweep_rates.json"),
    "bench_pgm": ("docs/data/bench_pgm.json", f"{HEXCPG} bench --pgm --json > docs/data/bench_pgm.json"),
    "headroom": ("docs/data/headroom.json", f"{HEXCPG} headroom --base 0.08,0.06,0.20 --json > docs/data/headroom.json"),
    "headroom_control": ("docs/data/headroom_control.json",
                         f"{HEXCPG} headroom --base 0.08,0.06,0.20 --b 0.04,0.08 --h 0.20 "
                         "--control-successes --json > docs/data/headroom_control.json"),
    "bench_render": ("docs/data/bench_render.json", f"{HEXCPG} bench --render --json > docs/data/bench_render.json"),
    "bench_env": ("docs/data/bench_env.json",
                  f"{PY} scripts/bench_env.py --steps 100 --repeats 9 --physics 240:1:4:1 --json > docs/data/bench_env.json"),
    "bench_ga": ("docs/data/bench_ga.json", f"{PY} scripts/bench_ga.py --repeats 2 --baseline OLD_HEXCPG --json "
                 "> docs/data/bench_ga.json"),
    "bench_sb3": ("docs/data/bench_sb3.json", f"{PY} scripts/bench_sb3.py --json > docs/data/bench_sb3.json"),
    "fuzz": ("docs/data/fuzz.json", f"{PY} scripts/fuzz.py --examples 1500 --json docs/data/fuzz.json"),
    "soak": ("docs/data/soak.json", f"{PY} scripts/soak.py --physics-steps 1000000 --json docs/data/soak.json"),
    "levers": ("docs/data/levers.json", f"{PY} scripts/levers_table.py long warm warm-tripod survival pooled h3 h3-tripod h3-s h3-best h3-rec h3-s-rec"),
    "load_server": ("docs/data/load_server.json", f"{PY} scripts/load_server.py"),
    "bench_server": ("docs/data/bench_server.json", f"{PY} scripts/bench_server.py"),
    "benchmark": ("docs/data/benchmark.json", None),  # the file records its own command
    "benchmark_heldout": ("docs/data/benchmark_heldout.json", None),  # the file records its own command
    "benchmark_heldout_weakleg": ("docs/data/benchmark_heldout_weakleg.json", None),  # the same, --robot weak-leg
    "rl_curves": ("docs/data/rl_curves.json", f"{PY} scripts/rl_curves.py --runs results/rl --json docs/data/rl_curves.json "
                  "--png docs/data/rl_curves.png"),
    "bench_rllib": ("docs/data/bench_rllib.json", f"{PY} scripts/bench_rllib.py --json docs/data/bench_rllib.json"),
    "benchmark_weakleg": ("docs/data/benchmark_weakleg.json", None),
    "robot_axis": ("docs/data/robot_axis.csv", None),
    "ga_report": ("docs/data/ga_report.json", None),
    "diagnosis": ("docs/data/diagnosis.json",
                  f"{HEXCPG} diagnose --out docs/data/diagnosis.json"),
    "pgm_train_report": ("docs/data/pgm_train_report.json", None),
    "tuned_tripod": ("policy/data/tuned_tripod.json", None),  # the file records its own command
    "retune_confirm": ("docs/data/retune_confirm.json", None),  # the file records its commands
    "conditions": ("docs/data/conditions.json", None),  # the file records its own command
    "fit_table": ("docs/data/fit_table.json", None),  # the table dataset records its own command
    "table_selection": ("docs/data/table_selection.json", None),  # the file records its commands
    "table_heldout": ("docs/data/table_heldout.json", None),  # the same
    "table_heldout_tripod": ("docs/data/table_heldout_tripod.json", None),  # the same
}

TERRAIN = {"flat": "flat", "nonflat": "non-flat"}
CONTROLLER = {"pgm": "PGM", "tripod": "tripod", "tuned-tripod": "tuned tripod", "oracle": "oracle", "ppo": "PPO",
              "sac": "SAC"}
BENCH_CONTROLLER = {"pgm": "PGM", "ppo": "PPO", "sac": "SAC", "tripod": "tripod + Pure Pursuit",
                    "tuned-tripod": "tuned tripod", "oracle": "GA-lookup oracle"}


def bench_label(name: str) -> str:
    """A benchmark row's name for a table: `ppo-seed1` is "PPO seed 1" (the first model, `ppo`, is seed 0)."""
    base, sep, seed = name.partition("-seed")
    if sep and base in BENCH_CONTROLLER:
        return f"{BENCH_CONTROLLER[base]} seed {seed}"
    return BENCH_CONTROLLER.get(name, name)


# ---------------------------------------------------------------------------------------------
# Loading and formatting

def load(key: str):
    """The parsed input `key`, or None when its file does not exist."""
    path = ROOT / INPUTS[key][0]
    if not path.exists():
        return None
    if path.suffix == ".csv":
        with path.open(newline="") as f:
            return list(csv.DictReader(f))
    return json.loads(path.read_text())


#: The inputs made on ``HexCPG-v0``'s physics (240 Hz, 1 x 4 PGS passes) before the default
#: physics changed (docs/protocol.md, 2026-12-24) and not re-run: each table says so. The rest
#: are either re-made on the default physics or do not depend on it.
V0_PHYSICS = {"bench_multibody", "headroom", "headroom_control", "bench_sb3", "levers", "benchmark",
              "benchmark_heldout", "benchmark_heldout_weakleg", "rl_curves", "bench_rllib", "benchmark_weakleg",
              "robot_axis", "ga_report", "diagnosis", "retune_confirm", "conditions", "fit_table", "table_selection",
              "table_heldout", "table_heldout_tripod"}
V0_NOTE = (" Made on `HexCPG-v0`'s physics (240 Hz, 1 x 4 PGS passes) before the default physics changed"
           " (docs/protocol.md, 2026-12-24); not re-run.")


def source(key: str, command: str | None = None) -> str:
    """The italic line under a table: the file it was read from and the command that wrote it
    (and, for a file of ``V0_PHYSICS``, that it was made on the old physics)."""
    path, cmd = INPUTS[key]
    cmd = command or cmd
    note = V0_NOTE if key in V0_PHYSICS else ""
    if cmd:
        return f"_From `{path}`, written by `{cmd}`.{note}_"
    return f"_From `{path}`.{note}_"


def missing(key: str) -> list[str]:
    path, cmd = INPUTS[key]
    how = f": run `{cmd}`" if cmd else ""
    return [f"_Not measured yet (`{path}` does not exist){how}, then `python scripts/results_md.py`._", ""]


def f2(x) -> str:
    return "n/a" if x is None else f"{x:.2f}"


def f3(x) -> str:
    return "n/a" if x is None else f"{x:.3f}"


def estimate(e: dict, unit: str = "") -> str:
    """A signed estimate with its interval, `{"value": v, "ci95": [lo, hi]}`: "+0.050 [+0.047, +0.054]"."""
    return f"{e['value']:+.3f}{unit} [{e['ci95'][0]:+.3f}, {e['ci95'][1]:+.3f}]"


def thousands(x, digits: int = 0) -> str:
    return "n/a" if x is None else f"{x:,.{digits}f}"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def num(x) -> str:
    """A number as given on a command line (0.1, 4, 20)."""
    return f"{x:g}"


# ---------------------------------------------------------------------------------------------
# Evaluation (hexcpg evaluate)

def eval_index(ev: dict) -> tuple[dict, list, list, list]:
    rows = {(r["terrain"], r["path"], r["controller"]): r for r in ev["results"]}
    terrains, paths = [], []
    for r in ev["results"]:
        if r["terrain"] not in terrains:
            terrains.append(r["terrain"])
        if r["path"] not in paths:
            paths.append(r["path"])
    return rows, terrains, paths, ev["settings"]["controllers"]


def paper_cells(ev: dict) -> dict[tuple[str, int], dict]:
    """The paper's figures and the "cell met" verdicts per (terrain, path), as `hexcpg evaluate
    --json` computed them (`paper_cells`, Rust's `EvalReport::paper_cells`): the paper's numbers
    and the rule live in Rust only."""
    return {(c["terrain"], c["path"]): c for c in ev.get("paper_cells", [])}


def paper_cell(ev: dict, kind: str, terrain: str, path: int) -> str:
    c = paper_cells(ev).get((terrain, path))
    if c is None:
        return ""
    if kind == "success":
        return f" [{f2(c['paper_success_m'])} ({c['paper_successes']})]"
    return f" [{f2(c['paper_all_m'] if kind == 'all' else c['paper_worst_removed_m'])}]"


def paper_cells_met(ev: dict) -> list[tuple[str, int, bool, bool, int]]:
    """Per PGM (terrain, path 1-3): error at most the paper's, successes at least required."""
    return [(t, p, c["error_met"], c["successes_met"], c["required_successes"])
            for (t, p), c in paper_cells(ev).items() if c["error_met"] is not None]


def eval_grid(ev: dict, cell) -> list[tuple[str, list[str], int, int]]:
    """One row per (terrain, controller): its label, ``cell(row, terrain, path, controller)``
    for each path ("-" where the evaluation has no row), and its falls and time-outs."""
    rows, terrains, paths, ctrls = eval_index(ev)
    out = []
    for t in terrains:
        for c in ctrls:
            have = [(p, rows.get((t, p, c))) for p in paths]
            cells = ["-" if r is None else cell(r, t, p, c) for p, r in have]
            falls = sum(r["falls"] for _, r in have if r is not None)
            touts = sum(r["timeouts"] for _, r in have if r is not None)
            out.append((f"{TERRAIN[t]}, {CONTROLLER.get(c, c)}", cells, falls, touts))
    return out


def evaluation_section(ev: dict) -> list[str]:
    rows, terrains, paths, ctrls = eval_index(ev)
    s = ev["settings"]
    out = ["## Evaluation (Tables I-III)", ""]
    out += [f"The paper's protocol (docs/design.md section 9) on the shipped model and dataset: "
            f"paths {', '.join(str(p) for p in paths)} x {', '.join(TERRAIN[t] for t in terrains)} "
            f"x {s['runs']} runs, seed {s['seed']}, controllers {', '.join(ctrls)}; beam width "
            f"{s['beam_width']}, switch margin {num(s['switch_margin'])} nats, parameter ramp "
            f"{num(s['param_ramp'])} s, roughness radius {num(s['roughness_radius'])} m, robot "
            f"{s['robot']}; time limits "
            + ", ".join(f"{num(t)} s (path {p})" for p, t in ev["time_limits_s"])
            + ". `bash scripts/evaluate.sh` runs the same evaluation (and writes the per-episode "
              "`results/evaluation/results.json` and the plots). The paper's PGM in brackets.", ""]
    src = source("evaluation")
    header = ["", *[f"path {p}" for p in paths]]
    for kind, title, key in [("all", "Table I: average cross-track error (m), all runs", "mean_cross_track_m"),
                             ("worst_removed", "Table II: worst run removed", "mean_cross_track_worst_removed_m"),
                             ("success", "Table III: successful runs only (successes)", "mean_cross_track_success_m")]:
        def cell(r, t, p, c, kind=kind, key=key):
            own = f2(r[key]) + (f" ({r['successes']})" if kind == "success" else "")
            return own + (paper_cell(ev, kind, t, p) if c == "pgm" else "")
        body = [[label, *cells] for label, cells, _, _ in eval_grid(ev, cell)]
        out += [f"**{title}**", ""] + table(["terrain, controller", *header[1:]], body)
    out += [src, ""]
    body = []
    for t in terrains:
        for c in ctrls:
            for p in paths:
                r = rows.get((t, p, c))
                if r:
                    body.append([TERRAIN[t], p, CONTROLLER.get(c, c), f"{r['successes']}/{r['runs']}",
                                 r["falls"], r["timeouts"], f"{r['mean_time_to_goal_s']:.1f}"
                                 if r["mean_time_to_goal_s"] is not None else "n/a",
                                 f2(r["mean_progress"]), f"{r['mean_phase_switches']:.1f}"])
    out += ["**Outcomes per row**", ""]
    out += table(["terrain", "path", "controller", "successes", "falls", "time-outs",
                  "time to goal (s)", "progress", "phase switches"], body)
    met = paper_cells_met(ev)
    if met:
        body = [[TERRAIN[t], p, f"{f2(rows[(t, p, 'pgm')]['mean_cross_track_m'])} vs "
                 f"{f2(paper_cells(ev)[(t, p)]['paper_all_m'])}: {'met' if e else 'NOT met'}",
                 f"{rows[(t, p, 'pgm')]['successes']} vs {need}: {'met' if ok else 'NOT met'}"]
                for t, p, e, ok, need in met]
        n = sum(1 for _, _, e, ok, _ in met if e and ok)
        out += [f"**PGM against the paper's PGM**: {n} of {len(met)} cells met (error at most the "
                f"paper's; successes at least the paper's, all runs on flat ground)", ""]
        out += table(["terrain", "path", "error (m), PGM vs paper", "successes vs required"], body)
    if "pgm" in ctrls and "tripod" in ctrls and "nonflat" in terrains:
        body, sp, st, ep, et, n = [], 0, 0, 0.0, 0.0, 0
        for p in paths:
            a, b = rows.get(("nonflat", p, "pgm")), rows.get(("nonflat", p, "tripod"))
            if not (a and b):
                continue
            sp, st, ep, et, n = sp + a["successes"], st + b["successes"], ep + a["mean_cross_track_m"], \
                et + b["mean_cross_track_m"], n + 1
            body.append([p, f"{a['successes']} vs {b['successes']} ({a['successes'] - b['successes']:+d})",
                         f"{f2(a['mean_cross_track_m'])} vs {f2(b['mean_cross_track_m'])}",
                         f"{a['falls']} / {a['timeouts']} vs {b['falls']} / {b['timeouts']}"])
        body.append(["all", f"{sp} vs {st} ({sp - st:+d})", f"{f2(ep / n)} vs {f2(et / n)} "
                     f"({100 * (ep - et) / et:+.0f} %)", ""])
        out += ["**PGM against the tripod on the non-flat course**", ""]
        out += table(["path", "successes, PGM vs tripod", "cross-track (m)", "falls / time-outs"], body)
    return out + [src, ""]


def headline(ev: dict) -> list[str]:
    """The README's one table: cross-track error and successes per (terrain, controller, path)."""
    rows, terrains, paths, ctrls = eval_index(ev)
    s = ev["settings"]
    def cell(r, t, p, c):
        text = f"{f2(r['mean_cross_track_m'])} ({r['successes']}/{r['runs']})"
        pc = paper_cells(ev).get((t, p)) if c == "pgm" else None
        if pc is not None:
            text += f" [{f2(pc['paper_all_m'])} ({pc['paper_successes']}/{pc['paper_runs']})]"
        return text
    body = [[label, *cells, f"{falls} / {touts}"] for label, cells, falls, touts in eval_grid(ev, cell)]
    out = [f"`bash scripts/evaluate.sh` (seed {s['seed']}, {s['runs']} runs per path and terrain): "
           "average cross-track error in m over all runs (successes / runs), the paper's PGM in "
           "brackets.", ""]
    out += table(["", *[f"path {p}" for p in paths], "falls / time-outs"], body)
    met = paper_cells_met(ev)
    n = sum(1 for _, _, e, ok, _ in met if e and ok)
    out += [f"{n} of {len(met)} paper cells met. {source('evaluation')} Tables II-III, the "
            "benchmark against RL and the performance figures: [docs/results.md](docs/results.md)."]
    return out


# ---------------------------------------------------------------------------------------------
# The shipped model (training report) and dataset

def training_section(model: dict) -> list[str]:
    rep = model["report"]
    cfg = rep["config"]
    out = ["## The shipped PGM: training report", ""]
    out += [f"`policy/data/pgm_model.json`: {rep['records']} records of the embedded dataset "
            f"({rep['train_records']} trained on, {rep['heldout_records']} held out); epochs "
            f"{cfg['epochs']}, held-out fraction {num(cfg['holdout'])}, seed {cfg['seed']}, "
            f"learning rate {num(cfg['learning_rate'])}, weight decay {num(cfg['weight_decay'])}, "
            f"behaviour labels `{cfg['behaviour']}`, roughness labels `{cfg.get('roughness_label', 'measured')}`, "
            f"max fell fraction {num(cfg['max_fell_fraction'])}. Joint held-out NLL "
            f"{-sum(f['heldout_log_likelihood'] for f in rep['factors']):.1f} nats.", ""]
    body = [[f["variable"], ", ".join(f["parents"]) or "-", f["bins"],
             f"{f['heldout_loss_initial']:.2f} -> {f['heldout_loss']:.2f}", f2(f["heldout_accuracy"]),
             f2(f["train_accuracy"]), f["best_epoch"]] for f in rep["factors"]]
    out += table(["factor", "parents", "bins", "held-out CE, initial -> trained (nats)",
                  "held-out accuracy", "train accuracy", "best epoch"], body)
    cmd = INPUTS["model"][1].replace(" --out", f" --seed {cfg['seed']} --out") if cfg["seed"] else INPUTS["model"][1]
    return out + [f"_From the `report` of `policy/data/pgm_model.json`, written by "
                  f"`{cmd}` (the defaults otherwise; the same bytes again; the seed chosen of 0-3 on the "
                  "selection episodes, docs/protocol.md section 5)._", ""]


def dataset_commands(ds: dict) -> str:
    c = ds["config"]
    val = next((r["validation"] for r in ds["records"] if r.get("validation")), None)
    ga = (f"{HEXCPG} ga --population {c['ga']['population']} --generations {c['ga']['generations']} "
          f"--fields {c['fields']} --seconds {num(c['seconds'])} --fall-penalty {num(c['fall_penalty'])} "
          f"--seed {c['seed']} --out D.json")
    if val is None:
        return ga
    return (f"{ga}` then `{HEXCPG} validate --dataset D.json --out policy/data/ga_dataset.json "
            f"--fields {val['fields']} --seconds {num(val['seconds'])}")


def dataset_section(ds: dict) -> list[str]:
    c = ds["config"]
    runs, recs = ds["runs"], ds["records"]
    mirrored = sum(r["mirrored"] for r in recs)
    out = ["## The shipped GA dataset", ""]
    out += [f"`policy/data/ga_dataset.json`: {len(runs)} GA runs (heights "
            f"{', '.join(num(h) for h in c['heights'])} m x curvatures "
            f"{', '.join(num(k) for k in c['curvatures'])} 1/m, robots {', '.join(c['robots'])}, "
            f"density {num(c['density'])} per m^2), {len(recs)} records ({len(recs) - mirrored} kept + "
            f"{mirrored} mirrored), {thousands(sum(r['rollouts'] for r in runs))} GA rollouts.", ""]
    heights = sorted({r["obstacle_height"] for r in recs})
    body = []
    for h in heights:
        rs = [r for r in recs if r["obstacle_height"] == h]
        val = [r["validation"]["fell_fraction"] for r in rs if r.get("validation")]
        body.append([num(h), len(rs), f2(sum(r["roughness"] for r in rs) / len(rs) * 100),
                     f2(sum(r["fell_fraction"] for r in rs) / len(rs)),
                     f2(sum(val) / len(val)) if val else "n/a",
                     sum(1 for v in val if v == 0.0) if val else "n/a",
                     f3(sum(r["pgm"]["b"] for r in rs) / len(rs))])
    out += ["**Records per obstacle height**", ""]
    out += table(["height (m)", "records", "mean E (cm)", "GA fell fraction", "validation fell fraction",
                  "never fell in validation", "mean step height b (m)"], body)
    curv = sorted({r["curvature"] for r in runs})
    robots = sorted({r["robot"] for r in runs})
    body = []
    for rob in robots:
        for h in sorted({r["obstacle_height"] for r in runs}):
            cells = []
            for k in curv:
                r = next((r for r in runs if r["robot"] == rob and r["obstacle_height"] == h
                          and r["curvature"] == k), None)
                cells.append("-" if r is None else
                             f"{r['best_fitness'][-1]:.2f} / {r['tripod_fitness']:.2f}")
            body.append([f"{num(h)}" + (f" ({rob})" if len(robots) > 1 else ""), *cells])
    beats = sum(1 for r in runs if r["best_fitness"][-1] > r["tripod_fitness"])
    out += [f"**Best individual vs the fixed tripod**, fitness (m) on the same fields and curvature: "
            f"the best beats the tripod in {beats} of {len(runs)} runs", ""]
    out += table(["height (m) \\ curvature (1/m)", *[num(k) for k in curv]], body)
    body = []
    for r in runs:
        if r["obstacle_height"] == 0.0 and r["curvature"] > 0 and r["robot"] == "standard":
            err = (r["best_realized_curvature"] - r["curvature"]) / r["curvature"]
            body.append([num(r["curvature"]), f3(r["best_realized_curvature"]), f"{100 * err:+.0f} %"])
    if body:
        out += ["**Realized curvature of the best individual on flat ground**", ""]
        out += table(["commanded (1/m)", "realized (1/m)", "error"], body)
    out += ["`policy/tests/shipped_dataset.rs` checks on the shipped file that the best beats the tripod in "
            "every run and that the realized curvatures of 0.2, 0.4 and 1 on flat ground are within 25 %.", ""]
    return out + [f"_From `policy/data/ga_dataset.json`, written by `{dataset_commands(ds)}` (the GA's runs and "
                  "fitness on `HexCPG-v0`'s physics, 240 Hz 1 x 4 PGS passes, the shipped dataset's GA kept; its "
                  "validation re-made on the default physics, docs/protocol.md 2026-12-24)._", ""]


# ---------------------------------------------------------------------------------------------
# Performance

def rate_section(settings, sweep) -> list[str]:
    """The physics rate with each rate's own solver setting (issue 36, lever 1)."""
    out = ["### The physics rate, each with its own solver setting", ""]
    if settings is None:
        return out + missing("rate_settings")
    tried = {}
    for r in settings["settings"]:
        tried.setdefault(r["rate_hz"], [0, 0])
        tried[r["rate_hz"]][0] += 1
        tried[r["rate_hz"]][1] += r["passed"]
    paired = {}
    if sweep is not None:
        for row in sweep["rates"]:
            paired[(row["rate_hz"], row.get("solver_iterations"), row.get("pgs_iterations"))] = row["controllers"]
    body = []
    for key, b in sorted(settings["best_per_rate"].items(), key=lambda kv: -float(kv[0])):
        rate = float(key)
        row = [f"{rate:g} Hz", f"{tried[rate][1]} of {tried[rate][0]}",
               f"{b['solver_iterations']} x {b['pgs_iterations']} PGS, {b['stabilization_iterations']} stab.",
               f"{b['instructions_per_sim_second'] / 1e6:.1f} M ({b['instructions_per_step']:,.0f} a step)",
               f"{b['speedup_over_default']:.2f}x", f"{b['worst_joint_error_mm']:.2f} mm"]
        for ctl in ("tuned-tripod", "pgm"):
            c = paired.get((rate, b["solver_iterations"], b["pgs_iterations"]), {}).get(ctl)
            if c is None:
                row.append("-")
            else:
                pv = c.get("paired_with_first_rate")
                row.append(f"{c['successes']} / {c['falls']} / {c['timeouts']}"
                           + (f" (p {pv['mcnemar_p']:.2g})" if pv else ""))
        body.append(row)
    out += table(["rate", "settings passing the walking checks", "cheapest passing setting",
                  "instructions per simulated second", "vs 240 Hz", "worst joint error (battery)",
                  "tuned tripod, 600 selection episodes (s / f / t, McNemar p vs 240 Hz)", "PGM, same"], body)
    out += ["", source("rate_settings")]
    if sweep is not None:
        out += [source("rate_sweep_settings")]
    return out + [""]


CHECK_SHORT = {"tripod_walks_straight_on_flat_ground": "flat tripod", "every_gait_walks_forward": "every gait",
               "unequal_step_lengths_turn_the_robot": "turns", "high_stepping_tripod_climbs_obstacle_fields": "climbs",
               "joint_error_bound": "joint error < 10 mm"}


def sweep_outcome(c) -> str:
    """A controller's row of scripts/rate_sweep.py: successes / falls / time-outs (p vs its first setting)."""
    if c is None:
        return "-"
    pv = c.get("paired_with_first_rate")
    return f"{c['successes']} / {c['falls']} / {c['timeouts']}" + (f" (p {pv['mcnemar_p']:.2g})" if pv else "")


def walking_rates_section(wr, sweep, earlier=None) -> list[str]:
    """The walking checks as rates over replicates, each rate's candidate (docs/protocol.md 2026-12-24)."""
    out = ["### The walking checks as rates: each rate's candidate", ""]
    if wr is None:
        return out + missing("walking_rates")
    n, base = wr["replicates"], wr["default"]
    paired = {}
    for sw in (earlier, sweep):  # the paired runs of either sweep (the later one wins)
        for row in (sw or {}).get("rates", []):
            paired[(row["rate_hz"], row.get("solver_iterations"), row.get("pgs_iterations"))] = row["controllers"]
    names = list(base["passes"])

    def outcome(setting, ctl):
        return sweep_outcome(paired.get(tuple(setting[:3]), {}).get(ctl))

    def label(s):
        return f"{s[0]:g} Hz, {s[1]} x {s[2]} PGS"

    body = [["reference (" + label(base["setting"]) + ", `HexCPG-v0`'s)", "1.00x"] + [f"{base['passes'][k]}" for k in names]
            + [outcome(base["setting"], "tuned-tripod"), outcome(base["setting"], "pgm")]]
    walked = {}
    for w in wr["walked"]:
        walked.setdefault(w["setting"][0], []).append(w)
    for rate in sorted(walked, reverse=True):
        cand = wr["candidates"].get(f"{rate:g}")
        tried = f"{len(walked[rate])} walked"
        if cand is None:
            body.append([f"{rate:g} Hz: none ({tried})", "-"] + ["-"] * len(names) + ["-", "-"])
            continue
        chosen = " **chosen: the default**" if cand["setting"] == wr["chosen_for_selection"] else ""
        body.append([label(cand["setting"]) + f" ({tried}){chosen}", f"{cand['speedup_over_default']:.2f}x"]
                    + [f"{cand['passes'][k]}" for k in names]
                    + [outcome(cand["setting"], "tuned-tripod"), outcome(cand["setting"], "pgm")])
    out += [f"Passes of {n} replicates per check (a replicate: the 18-run battery from the start phase of its "
            f"seed on shifted seeds); a setting passes when no check has more than {wr['margin']} fewer passes "
            "than the reference's (the default when the rule was registered), or significantly fewer (McNemar exact, p < 0.05). Per rate the cheapest passing "
            "setting of the grid, in order of instructions per simulated second:", ""]
    out += table(["setting", "instructions vs reference"] + [CHECK_SHORT.get(k, k) for k in names]
                 + ["tuned tripod, 600 selection episodes (s / f / t, p vs reference)", "PGM, same"], body)
    out += ["", source("walking_rates")]
    if sweep is not None:
        out += [source("rate_sweep_rates")]
    return out + [""]


def reuse_section(wr, sweep) -> list[str]:
    """Lever 2, the joint-row reuse bound, on the walking rates and the selection episodes
    (docs/protocol.md, 2026-12-24, second session)."""
    out = ["### The joint-row reuse bound on the default physics", ""]
    if wr is None:
        return out + missing("walking_rates_reuse")
    names = list(wr["default"]["passes"])
    paired = {}
    for row in (sweep or {}).get("rates", []):
        key = (row["rate_hz"], row["solver_iterations"], row["pgs_iterations"], row["stabilization_iterations"],
               row.get("joint_row_reuse_deg", 0.0))
        paired[key] = row["controllers"]

    def outcome(setting, ctl):
        return sweep_outcome(paired.get((*setting[:4], setting[4] if len(setting) > 4 else 0.0), {}).get(ctl))

    base = wr["default"]
    body = [[f"reference ({base['setting'][0]:g} Hz, {base['setting'][1]} x {base['setting'][2]} PGS)",
             f"{base['instructions_per_sim_second'] / 1e6:.1f} M", "1.00x"]
            + [str(base["passes"][k]) for k in names] + ["-", "-"]]
    for w in wr["walked"]:
        s = w["setting"]
        bound = (f"{s[4]:g} degree{'' if s[4] == 1 else 's'}" if len(s) > 4 else "0 (off: the default)")
        verdict = "" if w["passed"] else " (fails)"
        body.append([f"{s[0]:g} Hz, {s[1]} x {s[2]} PGS, reuse {bound}{verdict}",
                     f"{w['instructions_per_sim_second'] / 1e6:.1f} M", f"{w['speedup_over_default']:.2f}x"]
                    + [str(w["passes"][k]) for k in names]
                    + [outcome(s, "tuned-tripod"), outcome(s, "pgm")])
    out += [f"Passes of {wr['replicates']} replicates per check, judged against the reference as in the table above; "
            "instructions per simulated second by callgrind at each setting's own rate; the selection episodes "
            "paired with the default (bound 0):", ""]
    out += table(["setting", "instructions per sim s", "vs reference"] + [CHECK_SHORT.get(k, k) for k in names]
                 + ["tuned tripod, 600 selection episodes (s / f / t, p vs the default)", "PGM, same"], body)
    out += ["", source("walking_rates_reuse")]
    if sweep is not None:
        out += [source("rate_sweep_reuse")]
    return out + [""]


def physics_section(bench, multibody, mujoco, rates=None) -> list[str]:
    if bench is None:
        return ["## Performance", "", "### Physics", ""] + missing("bench")
    out = ["## Performance", "", f"### Physics (tripod on flat ground, the default {bench['rate_hz']:g} Hz)", ""]
    b = bench["batched"]
    body = [["rapier, impulse joints, 1 thread", f"{thousands(bench['physics_steps_per_s'])} physics steps/s "
             f"({bench['real_time_factor']:.0f}x real time)", "`docs/data/bench.json`"],
            [f"rapier, {b['envs']} envs on {b['threads']} threads", f"{thousands(b['physics_steps_per_s'])} "
             f"steps/s, {b['scaling']:.2f}x one thread", "same"],
            ["worst joint anchor error", f"{bench['max_joint_error_mm']:.1f} mm", "same"]]
    if "profile" in bench:
        p = bench["profile"]
        total = sum(p.values())
        body.append(["one simulated second, by part (`profile`)",
                     f"{total:.2f} ms: physics {p['physics_ms']:.2f}, CPG + IK {p['cpg_ik_ms']:.2f}, "
                     f"sensing {p['sensing_ms']:.2f}, other {p['other_ms']:.2f}", "same"])
    if multibody is not None:
        body.append(["rapier, multibody joints, 1 thread", f"{thousands(multibody['physics_steps_per_s'])} "
                     f"steps/s: impulse joints are {bench['physics_steps_per_s'] / multibody['physics_steps_per_s']:.1f}x "
                     f"faster", "`docs/data/bench_multibody.json`"])
    if mujoco is not None and "rollout_steps_per_s" in mujoco:
        body.append([f"MuJoCo {mujoco['mujoco_version']}, same robot and contacts, 1 thread, C `rollout` "
                     "with the controls precomputed",
                     f"{thousands(mujoco['rollout_steps_per_s'])} steps/s; hexcpg's bench in the same run "
                     f"{thousands(mujoco['rapier_physics_steps_per_s'])}: **{mujoco['rapier_over_rollout']:.2f}x** "
                     f"MuJoCo (rapier's step alone {mujoco['rapier_physics_only_over_rollout']:.2f}x)",
                     "`docs/data/mujoco_compare.json`"])
        body.append(["MuJoCo, Python `mj_step` loop (older figure)",
                     f"{thousands(mujoco['physics_steps_per_s'])} steps/s (bare mj_step "
                     f"{thousands(mujoco['mj_step_only_steps_per_s'])})", "same"])
    elif mujoco is not None:
        body.append([f"MuJoCo {mujoco['mujoco_version']}, same robot, 1 thread, Python control loop",
                     f"{thousands(mujoco['physics_steps_per_s'])} steps/s (mj_step alone "
                     f"{thousands(mujoco['mj_step_only_steps_per_s'])}); rapier "
                     f"{mujoco['rapier_over_mujoco']:.2f}x MuJoCo, {mujoco['rapier_over_mj_step_only']:.2f}x "
                     f"bare mj_step", "`docs/data/mujoco_compare.json`"])
    out += table(["what", "figure", "file"], body)
    if mujoco is not None and "equal_accuracy" in mujoco:
        ea = mujoco["equal_accuracy"]
        hs, med = ea["hexcpg_setting"], ea["median"]
        chosen = (rates or {}).get("chosen_for_selection")
        mine = [hs["rate_hz"], hs["solver_iterations"], hs["pgs_iterations"], hs["stabilization_iterations"]]
        which = ("its default, the walking rates' choice" if chosen == mine else
                 "the cheapest setting that passes one walk of `hexcpg walking` (the walking rates reject it: "
                 "results.md, \"The walking checks as rates\")")
        body = [[f"hexcpg, {which}",
                 f"{hs['rate_hz']:g} Hz, {hs['solver_iterations']} x {hs['pgs_iterations']} PGS: "
                 f"{med['hexcpg_best_sim_s_per_wall_s']:.0f} sim s per wall s (at 240 Hz "
                 f"{med['hexcpg_default_sim_s_per_wall_s']:.0f})"],
                ["MuJoCo, its lowest rate that passes the flat tripod check (exact joints: no joint error)",
                 f"{ea['mujoco_rate_hz']:g} Hz: {med['mujoco_lowest_rate_sim_s_per_wall_s']:.0f} sim s per wall s "
                 f"(at 240 Hz {med['mujoco_default_sim_s_per_wall_s']:.0f})"],
                ["**hexcpg / MuJoCo at equal accuracy**", f"**{med['equal_accuracy_ratio']:.2f}x** (same rate, 240 Hz: "
                 f"{med['same_rate_ratio']:.2f}x)"]]
        fs = ea.get("hexcpg_flat_check_setting")
        if fs and "same_checks_ratio" in med:
            body.append(["hexcpg on MuJoCo's check only (the flat tripod check, its joint error below 10 mm)",
                         f"{fs['rate_hz']:g} Hz, {fs['solver_iterations']} x {fs['pgs_iterations']} PGS: "
                         f"{med['hexcpg_flat_check_sim_s_per_wall_s']:.0f} sim s per wall s, "
                         f"{med['same_checks_ratio']:.2f}x MuJoCo"])
        rates = ", ".join(f"{c['rate_hz']:g}" for c in ea["mujoco_rate_checks"])
        out += ["", "At equal accuracy (each engine at its fastest setting that holds the walking checks; "
                f"MuJoCo's rates checked: {rates} Hz):",
                ""] + table(["", f"median of {len(ea['rounds'])} interleaved rounds"], body)
    out += [source("bench")]
    if multibody is not None:
        out += [source("bench_multibody")]
    if mujoco is not None:
        out += [source("mujoco")]
    else:
        out += missing("mujoco")[:1]
    return out + [""]


def pgm_bench_section(pb) -> list[str]:
    out = ["### PGM inference (shipped model)", ""]
    if pb is None:
        return out + missing("bench_pgm")
    out += table(["what", "figure"], [
        [f"one beam search, K = {pb['beam_width']} (mean of {pb['beam_searches']})", f"{pb['beam_search_ms']:.2f} ms"],
        [f"PGM controller per {num(pb['control_period_s'])} s control period (closed loop, "
         f"{pb['periods']} periods)", f"{pb['controller_ms_per_period']:.2f} ms = "
         f"{100 * pb['controller_fraction_of_period']:.2f} % of the period"],
        ["sensing per period (height-map ray casts, E, Pure Pursuit)", f"{pb['sensing_ms_per_period']:.2f} ms"]])
    return out + [source("bench_pgm"), ""]


def env_bench_section(e) -> list[str]:
    out = ["### Environment steps (0.5 s control period each)", ""]
    if e is None:
        return out + missing("bench_env")
    env = e.get("env", "HexCPG-v0")
    out += table(["what", "env steps/s"], [
        ["Rust episode API (`hexcpg rollout`, tripod, flat)", f"{e['rust_env_steps_per_s']:.1f}"],
        [f'`gymnasium.make("{env}")`', f"{e['gym_env_steps_per_s']:.1f} ({e['gym_over_rust']:.2f}x Rust)"],
        ["native vector env, 1 env", f"{e['vector_1_env_steps_per_s']:.1f}"],
        ["native vector env, 2 envs", f"{e['vector_2_env_steps_per_s']:.1f} ({e['vector_2_over_1']:.2f}x one env; "
         "per repeat " + ", ".join(f"{x:.2f}x" for x in e["vector_2_over_1_per_repeat"]) + ")"],
        ["Gymnasium `Ant-v5` (MuJoCo)", f"{thousands(e['ant_v5_env_steps_per_s'])} = "
         f"{e['ant_v5_sim_s_per_wall_s']:.1f} sim s per wall s; {env} {e['hexcpg_sim_s_per_wall_s']:.1f} "
         f"({e['hexcpg_over_ant_sim_time']:.2f}x)"]]
        + ([[f"`{env}` at {e['physics_setting']['rate_hz']:g} Hz, {e['physics_setting']['solver_iterations']} x "
             f"{e['physics_setting']['pgs_iterations']} PGS (`config={{\"physics\": ...}}`), interleaved with the default",
             f"{e['gym_setting_steps_per_s']:.1f} ({e['setting_over_default']:.2f}x the default's "
             f"{e['gym_default_interleaved_steps_per_s']:.1f})"]] if "physics_setting" in e else []))
    return out + [source("bench_env"), ""]


def render_bench_section(r) -> list[str]:
    out = ["### Rendering (3D, software rasteriser, one thread)", ""]
    if r is None:
        return out + missing("bench_render")
    rows = [[f"`{c['camera']}` camera, {r['width']} x {r['height']}", f"{c['frames_per_s']:.0f} frames/s "
             f"({c['ms_per_frame']:.2f} ms; {c['ratio_to_target']:.1f}x the {r['target_frames_per_s']:.0f} frames/s target)"]
            for c in r["cameras"]]
    rows += [["H.264/MP4 encoding of the chase frames", f"{r['encode_frames_per_s']:.0f} frames/s"],
             ["the same walk simulated alone (the run's baseline)", f"{r['physics_real_time_factor']:.1f}x real time"],
             ["simulated with 30 snapshots per simulated second", f"{r['recording_real_time_factor']:.1f}x real time"],
             ["filmed end to end (simulation, chase frames at 30 frames/s, encoding)",
              f"{r['filmed_real_time_factor']:.1f}x real time"]]
    out += [f"{r['frames']} frames of a tripod walking 10 s of evaluation path 1 over the course, every camera.", ""]
    out += table(["what", "figure"], rows)
    return out + [source("bench_render"), ""]


def rl_curves_section(c) -> list[str]:
    out = ["## RL at equal compute: learning curves", ""]
    if c is None:
        return out + missing("rl_curves")
    v, pg, tr = c["validation"], c["pgm"], c["tripod"]
    out += [f"Every checkpoint of every RL run on {v['episodes']} validation course episodes (selection seed "
            f"{v['seed']}, paths 1-3, {v['runs']} runs each), against the CPU seconds it had used; the PGM "
            f"pipeline (GA {thousands(pg['cpu_seconds_parts']['ga'])} + validation "
            f"{thousands(pg['cpu_seconds_parts']['validate'])} + training {thousands(pg['cpu_seconds_parts']['train'])} "
            f"= {thousands(pg['cpu_seconds'])} CPU s) and the fixed tripod on the same episodes. "
            "![learning curves](rl_curves.png)", ""]
    rows = [["PGM (shipped)", thousands(pg["cpu_seconds"]), f"{thousands(pg['env_steps_equivalent'])} (simulated s / 0.5)",
             f"{pg['successes']}/{pg['episodes']}", f3(pg["mean_cross_track_m"])],
            ["fixed tripod", "0", "0", f"{tr['successes']}/{tr['episodes']}", f3(tr["mean_cross_track_m"])]]
    for r in c["runs"]:
        if not r["points"]:
            continue
        last = r["points"][-1]
        best = max(r["points"], key=lambda p: (p["successes"], -p["mean_cross_track_m"]))
        status = "" if r["finished"] else " (running)"
        rows.append([f"{r['algo'].upper()} seed {r['seed']}{status}: last checkpoint", thousands(last["cpu_seconds"]),
                     thousands(last["env_steps"]), f"{last['successes']}/{last['episodes']}",
                     f3(last["mean_cross_track_m"])])
        rows.append([f"{r['algo'].upper()} seed {r['seed']}: best checkpoint (chosen on these episodes)",
                     thousands(best["cpu_seconds"]), thousands(best["env_steps"]),
                     f"{best['successes']}/{best['episodes']}", f3(best["mean_cross_track_m"])])
    out += table(["controller", "CPU s", "env steps", "successes", "mean cross-track (m)"], rows)
    return out + [source("rl_curves"), ""]


def rllib_section(r) -> list[str]:
    out = ["### RLlib throughput (PPO, local Ray)", ""]
    if r is None:
        return out + missing("bench_rllib")
    rows = [[str(x["env_runners"]), f"{x['env_steps_per_s']:.0f}", ", ".join(f"{v:.0f}" for v in x["per_iteration"])]
            for x in r["runs"]]
    out += table(["env runners", "env steps per wall second of a training iteration (sampling + update; after the first)", "per iteration"], rows)
    if "two_over_one" in r:
        out += [f"2 env runners give {r['two_over_one']:.2f}x the steps/s of one (Ray "
                f"{r['runs'][0]['ray']}, {r['iterations']} iterations of {r['batch']} env steps).", ""]
    return out + [source("bench_rllib"), ""]


def heldout_section(b, key: str = "benchmark_heldout", title: str = "## Held-out comparison (docs/protocol.md)") \
        -> list[str]:
    out = [title, ""]
    if b is None:
        return out + missing(key)
    seeds = b["protocol"]["seeds"]
    out += [f"Every controller on the protocol's held-out episodes ({b['protocol']['runs']} runs x paths "
            f"{', '.join(map(str, b['protocol']['paths']))}; seeds "
            + "; ".join(f"{t} {min(v)}-{max(v)}" for t, v in seeds.items()) + f", robot {b['protocol']['robot']}). "
            "b = episodes only the PGM succeeded in, c = only the other controller; McNemar's exact p; the "
            "cross-track difference is the other's minus the PGM's, with its paired 95 % interval.", ""]
    out += ga_cost_note(b)
    trained = sorted({(m.get("env_kwargs") or {}).get("robot", "standard") for m in (b.get("rl_training") or {}).values()})
    if trained and trained != [b["protocol"]["robot"]]:
        out += [f"The RL models were trained on the {', '.join(trained)} robot only (their `model.json`), so on "
                f"the {b['protocol']['robot']} robot their rows measure transfer: the robot model `M` is in their "
                "observation, but it never changed while they trained.", ""]
        ds = load("dataset")
        robots = sorted({str(r.get("robot")) for r in ds["records"]}) if ds else []
        if robots and b["protocol"]["robot"] not in robots:
            out[-2] += (f" The shipped GA library behind the PGM and the oracle has {', '.join(robots)} records only "
                        "(`hexcpg ga --robots` makes one with both).")
    png = (ROOT / INPUTS[key][0]).with_suffix(".png")
    if png.exists():
        out += [f"![{key}]({png.name})", ""]
    for t, comp in b["comparison"].items():
        rows = []
        for name in b["controllers"]:
            sm, v = comp["summary"][name], comp["vs_pgm"].get(name)
            cost = b["cost"][name]
            ctd = "-" if v is None else estimate(v["cross_track_difference_m"])
            sd = None if v is None else v.get("success_difference")
            sdt = "-" if sd is None else estimate(sd)
            rows.append([bench_label(name), f"{sm['successes']}/{sm['episodes']}",
                         f"[{sm['success_ci95'][0]:.3f}, {sm['success_ci95'][1]:.3f}]", str(sm["falls"]),
                         str(sm["timeouts"]), f3(sm["mean_cross_track_m"]),
                         "-" if v is None else f"{v['pgm_only']} / {v['other_only']}",
                         "-" if v is None else f"{v['mcnemar_p']:.2g}", sdt, ctd, thousands(cost.get("offline_cpu_s"))])
        out += [f"**{TERRAIN.get(t, t)}** ({b['protocol']['runs']} runs x {len(b['protocol']['paths'])} paths x "
                f"{len(seeds[t])} seeds)", ""]
        out += table(["controller", "successes", "95 % CI", "falls", "time-outs", "cross-track (m)", "b / c", "p",
                      "success-rate difference", "cross-track difference (m)", "offline CPU s"], rows)
        out += heldout_verdict(t, comp, b["controllers"], b["cost"])
    # in the order they were run: the rescore came before any merge (a merge recomputes too)
    again = (f"; its comparison and costs recomputed from the stored rows by `{PY} {b['rescore_command']}`"
             if b.get("rescore_command") else "")
    again += "".join(f"; then merged with `{PY} {m['command']}` (rows reproduced bit for bit: "
                     f"{', '.join(m['reproduced']) or 'none'}; replaced: {', '.join(m['replaced']) or 'none'}; "
                     f"added: {', '.join(m['added']) or 'none'})" for m in b.get("merged", []))
    note = V0_NOTE if key in V0_PHYSICS else ""
    return out + [f"_From `{INPUTS[key][0]}`, written by `{PY} {b['command']}`{again}.{note}_", ""]


def heldout_verdict(terrain: str, comp: dict, names: list[str], cost: dict) -> list[str]:
    """One generated sentence per terrain: who has the most successes, and the PGM against each RL
    algorithm's full-budget run (`ppo`, `sac`) on the same episodes."""
    sm = comp["summary"]
    top = max(sm[n]["successes"] for n in names)
    best = [n for n in names if sm[n]["successes"] == top]
    pgm = sm.get("pgm")
    words = [f"Most successes on {TERRAIN.get(terrain, terrain)}: "
             + ", ".join(bench_label(n) for n in best) + f" ({top}/{sm[best[0]]['episodes']}"
             + (" each)" if len(best) > 1 else ")")]
    if pgm is not None and "pgm" not in best:
        for n in best:
            v = comp["vs_pgm"][n]
            sd = v.get("success_difference")
            words[0] += (f"; {bench_label(n)} against the PGM's {pgm['successes']}: "
                         + (f"success rate {estimate(sd)}, " if sd else "")
                         + f"McNemar p {v['mcnemar_p']:.2g}")
    words[0] += "."
    for rl in ("ppo", "sac"):
        v = comp["vs_pgm"].get(rl)
        if v is None or pgm is None:
            continue
        sd, ct = v.get("success_difference"), v["cross_track_difference_m"]
        words.append(f"{bench_label(rl)} (seed 0, the full budget) against the PGM: {sm[rl]['successes']} vs "
                     f"{pgm['successes']} successes"
                     + (f", success rate {estimate(sd)}" if sd else "")
                     + f", p {v['mcnemar_p']:.2g}; cross-track {estimate(ct, ' m')}.")
    if pgm is not None:
        budget = (cost.get("pgm") or {}).get("offline_cpu_s")
        for rl in ("ppo", "sac"):
            seeds = [n for n in names if n.partition("-seed")[0] == rl]
            full = [n for n in seeds if budget and (cost[n].get("offline_cpu_s") or 0) >= 0.99 * budget]
            if len(full) > 1:
                k = [sm[n]["successes"] for n in full]
                words.append(f"{BENCH_CONTROLLER[rl]}'s {len(full)} seeds at the full budget: {min(k)}-{max(k)} "
                             f"successes (mean {sum(k) / len(k):.0f}) against the PGM's {pgm['successes']}.")
    return [" ".join(words), ""]


def ga_cost_note(b) -> list[str]:
    """A sentence when the PGM's offline CPU seconds were measured on another GA run than the
    shipped dataset's (the GA report's rollouts differ from the cost's): what the figure is."""
    report, cost = load("ga_report"), ((b or {}).get("cost") or {}).get("pgm") or {}
    work = str(cost.get("offline_work") or "")
    shipped = int(work.split()[0]) if work[:1].isdigit() else None
    if report is None or shipped is None or report.get("rollouts") == shipped:
        return []
    return [f"_The PGM's offline CPU s (the budget each RL run was given) is the GA's CPU time measured on the "
            f"GA run of `docs/data/ga_report.json` ({thousands(report['rollouts'])} rollouts, "
            f"{thousands(report['cpu_seconds'])} CPU s) plus the validation and the training; the shipped dataset "
            f"came from a sweep of {thousands(shipped)} rollouts, whose own CPU time was not measured, so the "
            f"shipped PGM cost somewhat less than the figure (the RL runs' budgets are as stated)._", ""]


def heldout_headline(b) -> list[str]:
    """The README's lines on the held-out comparison at equal compute (none before it is run)."""
    if b is None:
        return []
    out = ["", "**At equal compute, on the held-out episodes** (`HexCPG-v0`'s 240 Hz physics; docs/protocol.md; each RL "
           "run trained for the PGM pipeline's CPU seconds or, where the column says so, a quarter of them; successes "
           "with Wilson 95 % intervals, McNemar's p against the PGM; mean cross-track error):", ""]
    rows = []
    for name in b["controllers"]:
        cells = []
        for t in b["comparison"]:
            sm, v = b["comparison"][t]["summary"][name], b["comparison"][t]["vs_pgm"].get(name)
            cell = f"{sm['successes']}/{sm['episodes']} [{sm['success_ci95'][0]:.2f}, {sm['success_ci95'][1]:.2f}]"
            if v is not None:
                cell += f", p {v['mcnemar_p']:.2g}"
            cell += f"; {f3(sm['mean_cross_track_m'])} m"
            cells.append(cell)
        rows.append([bench_label(name), thousands(b["cost"][name].get("offline_cpu_s")), *cells])
    out += table(["controller", "offline CPU s", *[TERRAIN.get(t, t) for t in b["comparison"]]], rows)
    return out + ["_From `docs/data/benchmark_heldout.json`; the full tables and what the offline CPU s are: "
                  "docs/results.md._"]


def ga_bench_section(g) -> list[str]:
    out = ["### GA throughput", ""]
    if g is None:
        return out + missing("bench_ga")
    t1, t2, ray = g["threads_1"], g["threads_2"], g["ray"]
    out += [f"A small sweep of {num(g['rollout_seconds'])} s rollouts, fastest of the repeats.", ""]
    out += table(["GA rollouts", "rollouts/s", "physics steps/s"], [
        ["`hexcpg ga --threads 1`", f"{t1['rollouts_per_s']:.1f}", thousands(t1["physics_steps_per_s"])],
        ["`hexcpg ga --threads 2`", f"{t2['rollouts_per_s']:.1f} ({g['scaling_2_threads']:.2f}x)",
         thousands(t2["physics_steps_per_s"])],
        [f"`scripts/ga_ray.py --workers {ray['workers']}` (local Ray)",
         f"{ray['rollouts_per_s']:.1f} ({g['ray_over_2_threads']:.2f}x the 2 threads)",
         thousands(ray["physics_steps_per_s"])]]
        + [[f"the older binary (`--baseline`), {t} thread{'s' if t == '2' else ''}, interleaved",
            f"{g[f'baseline_threads_{t}']['rollouts_per_s']:.1f} (this binary {g[f'speedup_threads_{t}']:.2f}x)",
            thousands(g[f"baseline_threads_{t}"]["physics_steps_per_s"])]
           for t in ("1", "2") if f"baseline_threads_{t}" in g])
    out += [f"The paper's sweep ({g['paper_sweep_rollouts']:.1e} rollouts) at the 1-thread rate: "
            f"{g['paper_sweep_core_hours']:.0f} core-hours, {g['paper_sweep_hours_on_2_threads']:.0f} h "
            "on 2 threads.", ""]
    return out + [source("bench_ga"), ""]


def sb3_bench_section(s) -> list[str]:
    out = ["### The SB3 adapter against `DummyVecEnv`", ""]
    if s is None:
        return out + missing("bench_sb3")
    cpu = s["cpu_per_wall"]
    out += [f"{s['envs']} envs, {s['steps_per_repeat']} vector steps of random actions, {s['repeats']} "
            f"interleaved repeats, fastest of each; load average {s['loadavg_1min_at_start']:.2f} at the start.", ""]
    out += table(["", "env steps/s", "repeats", "cores used (CPU s / wall s)"], [
        ['`DummyVecEnv` over `gymnasium.make("HexCPG-v0")`', f"{s['dummy_vec_env_steps_per_s']:.0f}",
         ", ".join(f"{x:.0f}" for x in s["all_runs"]["dummy"]), ", ".join(f2(x) for x in cpu["dummy"])],
        ["`HexCPGSB3VecEnv`", f"{s['adapter_steps_per_s']:.0f} ({s['ratio']:.2f}x)",
         ", ".join(f"{x:.0f}" for x in s["all_runs"]["adapter"]), ", ".join(f2(x) for x in cpu["adapter"])]])
    return out + [source("bench_sb3"), ""]


# ---------------------------------------------------------------------------------------------
# Benchmark against RL

def bench_terrain(b: dict, c: str, terrain: str) -> dict:
    eps = [e for e in b["episodes"][c] if e["terrain"] == terrain]
    return {"runs": len(eps), "err": sum(e["mean_cross_track"] for e in eps) / len(eps),
            "succ": sum(e["success"] for e in eps)}


def benchmark_freshness(b: dict, ev) -> list[str]:
    """Whether the benchmark's PGM and oracle rows are the shipped model's (docs/data/evaluation.json)."""
    if ev is None or b["protocol"]["robot"] != ev["settings"]["robot"] or b["protocol"]["seed"] != ev["settings"]["seed"]:
        return []
    rows, _, _, _ = eval_index(ev)
    stale = []
    for c in ("pgm", "oracle"):
        for t, p in b["cells"]:
            r, a = rows.get((t, p, c)), b["aggregates"].get(c, {}).get(f"{t}/{p}")
            if r and a and r["successes"] != a["successes"]:
                stale.append(c)
                break
    if not stale:
        return ["Its PGM and oracle rows agree with `docs/data/evaluation.json` (the shipped model and dataset).", ""]
    names = " and ".join(CONTROLLER[c] for c in stale)
    return [f"**Stale**: the {names} rows differ from `docs/data/evaluation.json` (the same episodes on the "
            "shipped model and dataset), so they are an earlier model's; the RL rows need "
            "`scripts/train_rl.py` (about 10 min) before `scripts/benchmark.py` can refresh them.", ""]


def benchmark_section(b, ev, ga_report, train_report) -> list[str]:
    out = ["## Benchmark: the PGM against reinforcement learning", ""]
    if b is None:
        return out + missing("benchmark")
    out += [f"The evaluation's {b['protocol']['episodes']} episodes (seed {b['protocol']['seed']}, robot "
            f"{b['protocol']['robot']}) for five controllers; PPO and SAC trained by `scripts/train_rl.py` "
            "(docs/benchmark.md describes the protocol).", ""]
    out += benchmark_freshness(b, ev)
    body = []
    for c in b["controllers"]:
        fl, nf = bench_terrain(b, c, "flat"), bench_terrain(b, c, "nonflat")
        a, cost = b["aggregates"][c]["all"], b["cost"][c]
        t = a["time_to_goal_s"]
        body.append([BENCH_CONTROLLER.get(c, c), f"{f3(fl['err'])} / {f3(nf['err'])}",
                     f"{fl['succ']}/{fl['runs']} / {nf['succ']}/{nf['runs']}", "n/a" if t is None else f"{t:.1f}",
                     f"{a['falls']}/{a['runs']}", cost["offline_work"],
                     thousands(cost["offline_cpu_s"]), f2(cost["online_ms"])])
    out += table(["controller", "cross-track flat / non-flat (m)", "successes flat / non-flat",
                  "time to goal (s)", "falls", "offline work", "offline CPU s", "online ms per step"], body)
    out += [f"_From `docs/data/benchmark.json` (per path: `docs/data/benchmark.txt`), written by "
            f"`{PY} {b['command']}` in {b['wall_seconds']:.0f} s._", ""]
    body = []
    for name, r in b.get("rl_training", {}).items():
        hp = r["hyperparameters"]
        body.append([CONTROLLER.get(name, name), thousands(r["env_steps"]),
                     f"{r['env_steps'] * 0.5 / 3600:.1f} h", f"{r['wall_seconds']:.0f} s", f"{r['cpu_seconds']:.0f} s",
                     r["num_envs"], r["policy_net"], ", ".join(f"{k} {v}" for k, v in hp.items())])
    if body:
        out += ["**RL training budget** (seed 0; stable-baselines3 "
                f"{next(iter(b['rl_training'].values()))['stable_baselines3']})", ""]
        out += table(["", "env steps", "simulated time", "wall", "CPU", "envs", "network", "hyper-parameters"], body)
        out += ["_From `rl_training` in `docs/data/benchmark.json` (`scripts/train_rl.py`)._", ""]
    body = []
    if ga_report is not None:
        body.append(["`hexcpg ga` (the PGM's and the oracle's dataset)", f"{ga_report['runs']} runs, "
                     f"{ga_report['records']} records, {thousands(ga_report['rollouts'])} rollouts",
                     f"{ga_report['wall_seconds']:.0f}", f"{ga_report['cpu_seconds']:.0f}", "`docs/data/ga_report.json`"])
    if train_report is not None:
        cfg = train_report["config"]
        body.append(["`hexcpg train`", f"behaviour `{cfg['behaviour']}`, max fell fraction "
                     f"{num(cfg['max_fell_fraction'])}", f"{train_report.get('wall_seconds', float('nan')):.0f}",
                     f"{train_report.get('cpu_seconds', float('nan')):.0f}", "`docs/data/pgm_train_report.json`"])
    notes = []
    if ga_report is not None and load("dataset") is not None:
        shipped = sum(r["rollouts"] for r in load("dataset")["runs"])
        if shipped != ga_report["rollouts"]:
            notes.append(f"`docs/data/ga_report.json` is not the shipped dataset's GA run ({thousands(shipped)} "
                         "rollouts): the benchmark's PGM and oracle were built on an earlier dataset.")
    model = load("model")
    if train_report is not None and model is not None:
        mine, shipped = train_report["config"], model["report"]["config"]
        differ = [k for k in ("behaviour", "roughness_label", "max_fell_fraction", "seed")
                  if mine.get(k, "measured" if k == "roughness_label" else None) != shipped.get(k)]
        if differ or train_report["records"] != model["report"]["records"]:
            notes.append("`docs/data/pgm_train_report.json` is not the shipped model's training (it differs in "
                         + ", ".join(differ + (["records"] if train_report["records"] != model["report"]["records"] else []))
                         + ").")
    if body:
        out += ["**Offline cost inputs** (`scripts/benchmark.py --ga-report docs/data/ga_report.json "
                "--pgm-train-report docs/data/pgm_train_report.json`)", ""]
        out += table(["step", "what", "wall s", "CPU s", "file"], body)
    if notes:
        out += [" ".join(notes), ""]
    return out


def weakleg_section(w, axis) -> list[str]:
    out = ["### The robot-model axis (weak-leg robot)", ""]
    if w is None:
        return out + missing("benchmark_weakleg")
    body = []
    for c in w["controllers"]:
        fl, nf = bench_terrain(w, c, "flat"), bench_terrain(w, c, "nonflat")
        a = w["aggregates"][c]["all"]
        body.append([BENCH_CONTROLLER.get(c, c), f"{f3(fl['err'])} / {f3(nf['err'])}",
                     f"{fl['succ']}/{fl['runs']} / {nf['succ']}/{nf['runs']}", f"{a['falls']}/{a['runs']}"])
    out += table(["controller (weak-leg robot)", "cross-track flat / non-flat (m)", "successes flat / non-flat",
                  "falls"], body)
    out += [f"_From `docs/data/benchmark_weakleg.json`, written by `{PY} {w['command']}`.{V0_NOTE}_", ""]
    if axis:
        def short(policy: str) -> str:
            blind = policy.startswith("mblind:")
            base = policy.split(":")[1] if blind else policy.split(":")[0]
            name = {"sb3": "PPO"}.get(base, CONTROLLER.get(base, base))
            return f"{name}, `M`-blind" if blind else name
        policies, robots = [], []
        for r in axis:
            if r["policy"] not in policies:
                policies.append(r["policy"])
            if r["robot"] not in robots:
                robots.append(r["robot"])
        body = []
        for p in policies:
            cells = []
            for rob in robots:
                rs = [r for r in axis if r["policy"] == p and r["robot"] == rob]
                cells.append(f"{sum(r['success'] == 'True' for r in rs)}/{len(rs)} "
                             f"({sum(r['fell'] == 'True' for r in rs)} falls)")
            body.append([short(p), *cells])
        heights = sorted({float(r["obstacle_height"]) for r in axis})
        out += [f"**Does the PGM use `M`?** Successes on uniform obstacle fields (heights "
                f"{', '.join(num(h) for h in heights)} m, paths and seeds as in the file); `M`-blind "
                "copies see the standard robot's `M` whatever the robot.", ""]
        out += table(["policy", *robots], body)
        out += ["_From `docs/data/robot_axis.csv`, written by `scripts/batch_eval.py` (command in "
                "docs/benchmark.md)._", ""]
    return out


# ---------------------------------------------------------------------------------------------
# Headroom (issue 17)

def headroom_section(h, control) -> list[str]:
    out = ["## Headroom: what one change of gait could save (selection episodes)", ""]
    if h is None:
        return out + missing("headroom")
    g = h["config"]["base"]
    c = h["config"]
    out += [f"The base gait (a0 {num(g['a0'])}, b {num(g['b'])}, h {num(g['h'])} m) on {h['episodes']} course "
            f"episodes: {h['base_successes']} successes, {h['base_falls']} falls, {h['base_timeouts']} time-outs. "
            f"Each failure replayed with each candidate from {num(c['rewind_fall'])} s before the fall "
            f"({num(c['rewind_stuck'])} s before a time-out's stuck time) for {num(c['hold'])} s: "
            f"**{h['saved_by_any']}** of {h['base_falls'] + h['base_timeouts']} saved by some candidate "
            f"({h['saved_falls_by_any']} falls, {h['saved_timeouts_by_any']} time-outs).", ""]
    rows = [[num(t["gait"]["b"]), num(t["gait"]["h"]), str(t["saved"]), str(t["saved_falls"]),
             str(t["saved_timeouts"])] for t in h["candidates"]]
    out += table(["candidate b (m)", "h (m)", "failures saved", "of which falls", "of which time-outs"], rows)
    out += [source("headroom"), ""]
    if control is not None:
        out += [f"The control: the same switch applied where `E` peaked in each of the "
                f"{control['successes_replayed']} successes, counting the successes it breaks.", ""]
        rows = [[num(t["gait"]["b"]), num(t["gait"]["h"]), str(t["saved"]), str(t["broken"])]
                for t in control["candidates"]]
        out += table(["candidate b (m)", "h (m)", "failures saved (switch 3 s before)",
                      "successes broken (switch where E peaked)"], rows)
        out += [source("headroom_control"), ""]
    return out


# ---------------------------------------------------------------------------------------------
# The library diagnosis (issue 28)

def ci(x: list) -> str:
    return f"[{x[0]:.2f}, {x[1]:.2f}]"


def diagnosis_rows(d: dict) -> list[list[str]]:
    """One row per condition: the two tripods, the best record by survival score, the counts."""
    rows = []
    for c in d["conditions"]:
        by_kind = {s["kind"]: s for s in c["subjects"] if s["kind"] != "record"}
        recs = [s for s in c["subjects"] if s["kind"] == "record"]
        t, f = by_kind["tuned-tripod"], by_kind["tripod"]
        best = max(recs, key=lambda s: s["survival"])
        rows.append([c["robot"] if c["robot"] != "standard" else "", num(c["obstacle_height"]),
                     f"{c['curvature']:+g}",
                     f"{t['hazard']:.2f} {ci(t['hazard_ci'])}", f"{t['stuck']:.2f}", f"{t['progress_rate']:.3f}",
                     f"{t['survival']:.1f}",
                     f"{f['hazard']:.2f}", f"{f['survival']:.1f}",
                     f"{best['hazard']:.2f} {ci(best['hazard_ci'])}", f"{best['stuck']:.2f}",
                     f"{best['progress_rate']:.3f}", f"{best['survival']:.1f}",
                     f"{c['records_beating_tuned']}/{len(recs)} ({c['records_clearly_beating_tuned']})"])
    return rows


DIAGNOSIS_HEADER = ["robot", "height (m)", "c (1/m)", "tuned: hazard [95 %]", "stuck", "v (m/s)", "S",
                    "tripod: hazard", "S", "best record: hazard [95 %]", "stuck", "v (m/s)", "S",
                    "records beating tuned (clearly)"]


def diagnosis_section(d) -> list[str]:
    out = ["## The library diagnosis: fall hazard, stuck rate and progress of every record (issue 28)", ""]
    if d is None:
        return out + missing("diagnosis")
    c = d["config"]
    g = d["tuned_tripod"]
    n_rec = sum(sum(s["kind"] == "record" for s in x["subjects"]) for x in d["conditions"])
    wins = sum(x["records_beating_tuned"] for x in d["conditions"])
    clear = sum(x["records_clearly_beating_tuned"] for x in d["conditions"])
    surv = sum(x["best_survival_beats_tuned"] for x in d["conditions"])
    out += [f"Every record of the library that is not a mirror image ({n_rec}), the tuned tripod (a0 {num(g['a0'])}, "
            f"b {num(g['b'])}, h {num(g['h'])} m) and the fixed tripod, each at the condition's curvature, on the "
            f"same {c['fields']} obstacle fields x {num(c['seconds'])} s per condition (started as an evaluation "
            f"episode; a fall or a stall, under {num(c['stall_seconds'])} s / {num(c['stall_progress'])} m, ends "
            f"a rollout): hazard = falls per 100 s walked with Garwood's exact 95 % interval, stuck = stalls per "
            f"100 s, v = line integral per second walked, S = the survival score over "
            f"{num(c['survival']['horizon'])} s (design.md section 12). The best record is the one with the "
            f"highest S; a record beats the tuned tripod when its hazard is at most the tuned tripod's and its "
            f"v is higher (clearly: its hazard's upper limit is below the tuned tripod's hazard).", "",
            f"**{wins}** of {n_rec} records beat the tuned tripod ({clear} clearly); in "
            f"**{surv}** of {len(d['conditions'])} conditions the best record's S is above the tuned tripod's.", ""]
    out += table(DIAGNOSIS_HEADER, diagnosis_rows(d))
    out += [source("diagnosis"), ""]
    return out


#: The GA levers screened alone (issue 28 rung 2, docs/protocol.md 2026-12-21): the variant, the
#: flags added to the shipped sweep's settings on the screening conditions, and what it tests.
SCREEN_VARIANTS = [
    ("base", "--fields 6 --seconds 12", "the shipped sweep's settings"),
    ("survival", "--objective survival --stall-seconds 3", "the survival objective, 3 s stall rule"),
    ("survival10", "--objective survival --stall-seconds 10", "the survival objective, 10 s stall rule"),
    ("pooled", "--pooled --fresh-fields", "pooled scores over fresh fields"),
    ("warm", "--warm-start tuned", "warm start from the tuned tripod"),
    ("long", "--fields 3 --seconds 24", "longer rollouts, same seconds"),
]


def screening_section() -> list[str]:
    out = ["### The GA levers screened alone (issue 28, rung 2)", ""]
    rows, first = [], None
    for name, flags, what in SCREEN_VARIANTS:
        path = ROOT / "docs" / "data" / "screening" / f"{name}.json"
        if not path.exists():
            continue
        d = json.loads(path.read_text())
        first = first or d
        for c in d["conditions"]:
            recs = [x for x in c["subjects"] if x["kind"] == "record"]
            top = min(recs, key=lambda x: x["rank"])
            best = max(recs, key=lambda x: x["survival"])
            rows.append([name, num(c["obstacle_height"]), f"{c['curvature']:+g}",
                         f"{top['hazard']:.2f} {ci(top['hazard_ci'])}", f"{top['stuck']:.2f}",
                         f"{top['progress_rate']:.3f}", f"{top['survival']:.1f}", f"{best['survival']:.1f}",
                         f"{c['records_beating_tuned']}/{len(recs)}"])
    if first is None:
        return out + ["_Not run yet: `bash scripts/screen_levers.sh`, then copy its `*.diagnosis.json` to "
                      "`docs/data/screening/`._", ""]
    c0 = first["config"]
    out += [f"Each variant: `hexcpg ga --heights 0.05,0.1 --curvatures 0,0.4 --population 16 --generations 10 "
            f"--fall-penalty 4 --seed 0` plus its flags, then its records and the tripods through `hexcpg diagnose "
            f"--seed {c0['seed']} --stall-seconds {num(c0['stall_seconds'])}` ({c0['fields']} fields x "
            f"{num(c0['seconds'])} s). Top = the GA's rank-0 record; best S = the highest survival score among "
            f"the variant's records. The tuned tripod on the same fields:", ""]
    trows = []
    for c in first["conditions"]:
        t = next(x for x in c["subjects"] if x["kind"] == "tuned-tripod")
        trows.append([num(c["obstacle_height"]), f"{c['curvature']:+g}", f"{t['hazard']:.2f} {ci(t['hazard_ci'])}",
                      f"{t['stuck']:.2f}", f"{t['progress_rate']:.3f}", f"{t['survival']:.1f}"])
    out += table(["height (m)", "c (1/m)", "hazard [95 %]", "stuck", "v (m/s)", "S"], trows)
    out += ["| variant | flags |", "|---|---|"] + [f"| {n} | `{f}` ({w}) |" for n, f, w in SCREEN_VARIANTS] + [""]
    out += table(["variant", "height (m)", "c (1/m)", "top: hazard [95 %]", "stuck", "v (m/s)", "S", "best S",
                  "records beating tuned"], rows)
    out += ["_From `docs/data/screening/*.json`, written by `bash scripts/screen_levers.sh` (its diagnoses, copied from `work/screen/`)._", ""]
    return out


# ---------------------------------------------------------------------------------------------
# Robustness (issue 18)

def robustness_section(fz, soak) -> list[str]:
    out = ["## Robustness: generated inputs and the soak", ""]
    if fz is None:
        out += missing("fuzz")
    else:
        out += [f"{thousands(fz['total_cases'])} generated inputs (hypothesis, seed {fz['seed']}) across the "
                f"Python API: every one either worked with finite, in-space output or was rejected with a "
                f"`ValueError`/`TypeError`/`gymnasium.error.Error`; **{fz['total_bad']}** unexpected exception "
                f"types or out-of-space values, and no crash (the run finished).", ""]
        rows = [[t, thousands(v["cases"]), thousands(v["ok"]), thousands(v["rejected"]), str(v["unexpected"]),
                 str(v["out_of_space"]), f"{v['seconds']:.0f}"] for t, v in fz["targets"].items()]
        out += table(["target", "cases", "worked", "rejected cleanly", "unexpected", "out of space", "s"], rows)
        out += [source("fuzz"), ""]
    if soak is None:
        out += missing("soak")
    else:
        rows = [[thousands(soak["physics_steps"]), thousands(soak["env_steps"]), thousands(soak["vector_env_steps"]),
                 thousands(soak["resets"]), f"{soak['rss_mb_after_warmup']:.1f}", f"{soak['rss_mb_end']:.1f}",
                 f"{soak['rss_growth_mb']:+.1f}", f"{soak['seconds']:.0f}"]]
        out += ["The soak: a single env and a vector env over random terrains, tasks, paths and actions; every "
                "observation finite and in bounds, RSS after the warm-up (a tenth of the steps) and at the end.", ""]
        out += table(["physics steps", "env steps", "vector-env steps", "resets", "RSS after warm-up (MiB)",
                      "RSS at end (MiB)", "growth (MiB)", "s"], rows)
        out += [source("soak"), ""]
    return out


def retune_section(tt, confirm) -> list[str]:
    """Issue 35, step 0: the tuned tripod's grid search and, for information, the re-tuned
    tripod against the one it replaced on unseen confirmation episodes."""
    out = ["## The tuned tripod's grid and its confirmation (issue 35, step 0)", ""]
    if tt is None:
        return out + missing("tuned_tripod")
    w, wo, g = tt["winner"], tt["winner_outcome"], tt["grid"]
    out += [f"`hexcpg tune-tripod` over a0 {', '.join(map(num, g['a0']))} x b {', '.join(map(num, g['b']))} x "
            f"h {', '.join(map(num, g['h']))} m ({len(tt['points'])} points; the best {tt['schedule']['keep']} of "
            f"the screening on all {wo['episodes']} selection episodes, {thousands(tt['schedule']['episodes_run'])} "
            f"episodes run). Winner: **a0 {num(w['a0'])}, b {num(w['b'])}, h {num(w['h'])} m**, "
            f"{wo['successes']} / {wo['falls']} / {wo['timeouts']} (successes / falls / time-outs), mean "
            f"cross-track {f3(wo['mean_cross_track_m'])} m. The finalists:", ""]
    rows = [[p["rank"], num(p["gait"]["a0"]), num(p["gait"]["b"]), num(p["gait"]["h"]),
             f"{p['full']['successes']} / {p['full']['falls']} / {p['full']['timeouts']}",
             f3(p["full"]["mean_cross_track_m"])] for p in tt["points"] if p["full"] is not None]
    out += table(["rank", "a0 (m)", "b (m)", "h (m)", "all selection episodes", "cross-track (m)"], rows)
    out += [f"_From `policy/data/tuned_tripod.json`, written by `{tt['command']}`._", ""]
    if confirm is not None:
        a, b, q = confirm["first"], confirm["second"], confirm["paired"]
        out += [f"For information (it chooses nothing): {a['label']} against {b['label']} on {confirm['episodes']}: "
                f"{a['successes']} / {a['falls']} / {a['timeouts']} against {b['successes']} / {b['falls']} / "
                f"{b['timeouts']}, b {q['first_only']}, c {q['second_only']}, McNemar exact p {q['mcnemar_p']:.2g}; "
                f"cross-track {f3(a['mean_cross_track_m'])} against {f3(b['mean_cross_track_m'])} m.", "",
                f"_From `docs/data/retune_confirm.json`, written by `{confirm['command']}`.{V0_NOTE}_", ""]
    return out


def conditions_section(c) -> list[str]:
    """Issue 35, step 1: the tuned tripod's selection time and failures per (H, |B|) cell."""
    out = ["## The conditions: the tuned tripod's time and failures per cell (issue 35, step 1)", ""]
    if c is None:
        return out + missing("conditions")

    def span(lo, hi, unit):
        return f"[{num(lo)}, {num(hi)})" if hi is not None else f">= {num(lo)}"

    g = c["gait"]
    out += [f"The tuned tripod (a0 {num(g['a0'])}, b {num(g['b'])}, h {num(g['h'])} m) on the {c['episodes']} "
            f"selection episodes ({c['successes']} / {c['falls']} / {c['timeouts']} successes / falls / time-outs, "
            f"{thousands(c['seconds'])} s walked), read once per control period as the fitted table reads them: "
            f"the obstacle ahead `H` and the commanded curvature's magnitude `|B|`. A failure starts in the cell "
            f"the controller was in 3 s before it; a cell with less than {100 * c['min_fraction']:.0f} % of the "
            f"time is played by the bin it merges into (docs/protocol.md, 2026-12-23).", ""]
    rows = [[r["cell"], span(r["range"]["h_min"], r["range"]["h_max"], "m"),
             span(r["range"]["b_min"], r["range"]["b_max"], "1/m"), thousands(r["seconds"]),
             f"{100 * r['fraction']:.1f} %", r["falls"], r["timeouts"],
             r["bin"] if r["bin"] != r["cell"] else "itself"] for r in c["cells"]]
    out += table(["cell", "H (m)", "|B| (1/m)", "seconds", "time", "falls start", "time-outs start", "played by"],
                 rows)
    out += [f"The fit's order (bins, most time first): {', '.join(map(str, c['fit_order']))}.", "",
            f"_From `docs/data/conditions.json`, written by `{c['command']}`.{V0_NOTE}_", ""]
    return out


def fit_table_section(t) -> list[str]:
    """Issue 35, step 2: the fit's log per bin and sweep, and the table it ended with."""
    out = ["## The fitted table: the fit's log per bin (issue 35, step 2)", ""]
    if t is None:
        return out + missing("fit_table")
    f = t["config"]["fit_table"]
    c = f["config"]
    start, final = f["start_successes"], f["final_successes"]
    out += [f"Every bin starts at the tuned tripod; CMA-ES proposes {c['population']} candidates a generation, "
            f"{c['generations']} generations a bin (sigma {num(c['sigma'])} of each range), each scored by the "
            f"whole table on the fitting split (seeds {', '.join(map(str, c['fitting']['seeds']))}, "
            f"{c['fitting']['episodes']} course episodes); the best races the incumbent on the confirming split "
            f"(seeds {', '.join(map(str, c['confirming']['seeds']))}, {c['confirming']['episodes']} episodes) and is "
            f"kept only with more successes and one-sided exact McNemar p < {num(c['alpha'])} "
            f"(docs/protocol.md, 2026-12-23). Successes, fitting / confirming: start {start[0]} / {start[1]}, "
            f"table {final[0]} / {final[1]}; bins changed: {', '.join(map(str, f['changed_bins'])) or 'none'}.", ""]
    rows = []
    for e in f["log"]:
        cands = e["candidates"]
        best = next(x for x in cands if x["index"] == e["race"]["candidate"])
        succ = sorted(x["successes"] for x in cands)
        r = e["race"]
        rows.append([e["sweep"], e["bin"], e["incumbent_successes"], len(cands),
                     f"{succ[0]} / {succ[len(succ) // 2]} / {succ[-1]}", best["index"],
                     sum(x["simulated"] for x in cands) + r["simulated"],
                     f"{r['incumbent_successes']} vs {r['candidate_successes']}", r["b"], r["c"],
                     f"{r['p']:.3g}", "yes" if r["kept"] else "no"])
    out += table(["sweep", "bin", "incumbent (fitting)", "candidates", "their successes min / median / max",
                  "raced", "episodes simulated", "race: incumbent vs candidate", "b", "c", "p", "kept"], rows)
    rows = []
    for r in t["records"]:
        b, p = r["table_bin"], r["pgm"]
        rows.append([b["index"], len(b["cells"]), f3(p["a1"]), f3(p["a2"]), f3(p["b"]), f3(p["h"]),
                     ", ".join(f"{k:.2f}" for k in p["k"]), b["source"]])
    out += ["The table (each bin's 9 parameters before the steering law; a merged cell plays its bin's):", ""]
    out += table(["bin", "cells", "a1 (m)", "a2 (m)", "b (m)", "h (m)", "k1..k5 (rad)", "source"], rows)
    out += [f"_From `docs/data/fit_table.json` (the table dataset), written by `{f['command']}` and copied there.{V0_NOTE}_",
            ""]
    return out


def table_selection_section(t, key: str = "table_selection",
                            title: str = "## The table and its PGMs on the selection episodes (issue 35, steps 3 and 4)") \
        -> list[str]:
    """Issue 35, steps 3 and 4: the table and the PGMs trained on its records against the tuned
    tripod on the 600 selection episodes, and the registered rule's verdict (the same table for
    the held-out rung)."""
    out = [title, ""]
    if t is None:
        return out + missing(key)
    held_out_column = key == "table_selection"
    b = t["baseline"]
    out += [f"Episodes: {t['episodes']}; each paired with the {b['label']} ({b['successes']} / {b['falls']} / "
            f"{b['timeouts']} successes / falls / time-outs, mean cross-track {f3(b['mean_cross_track_m'])} m). "
            + (f"A candidate goes to the held-out seeds if it beats the tuned tripod (more successes, McNemar exact "
             f"p < {t['rule']['beats_p']}) or is non-inferior (the 95 % lower bound of its paired success "
             f"difference above {t['rule']['non_inferiority_margin']}) with a smaller mean cross-track error "
             f"(docs/protocol.md, 2026-12-23)." if held_out_column else
             f"The goal: beat the baseline (more successes, McNemar exact p < {t['rule']['beats_p']}) with a mean "
             f"cross-track error at most {t['rule'].get('cross_track_bound', 1.2)}x its (docs/protocol.md)."), ""]
    rows = []
    for r in t["candidates"]:
        p, d, x, v = r["paired"], r["paired"]["success_difference"], r["paired"]["cross_track_ratio"], r["rule"]
        why = (f"identical to the {b['label']}" if v["identical_to_baseline"] else
               "beats" if v["beats"] else
               "non-inferior, smaller cross-track" if v["non_inferior"] and v["smaller_cross_track"] else
               "non-inferior, larger cross-track" if v["non_inferior"] else "neither")
        rows.append([r["label"], f"{r['successes']} / {r['falls']} / {r['timeouts']}", p["first_only"],
                     p["second_only"], f"{p['mcnemar_p']:.3g}", f"{d['value']:+.3f} [{d['ci95'][0]:+.3f}, "
                     f"{d['ci95'][1]:+.3f}]", f3(r["mean_cross_track_m"]), f"{x['value']:.2f}",
                     why, "**yes**" if v["goes_held_out" if held_out_column else "beats_within_cross_track_bound"]
                     else "no"])
    out += table(["candidate", "successes / falls / time-outs", "b (only it)", f"c (only {b['label']})",
                  "McNemar p", "success difference [95 %]", "cross-track (m)", "ratio", "rule",
                  "held out" if held_out_column else "goal met"], rows)
    out += [f"_From `{INPUTS[key][0]}`, written by `{t['command']}`.{V0_NOTE if key in V0_PHYSICS else ''}_", ""]
    return out


def table_heldout_section(sel, held, held_tripod) -> list[str]:
    """Issue 35's held-out rung: run once, only for the candidates that passed selection."""
    if held is None:
        if sel is not None and not any(r["rule"]["goes_held_out"] for r in sel["candidates"]):
            return ["No candidate passed the selection rule, so the held-out rung did not run: seeds 200-207 "
                    "(and the weak-leg robot's 210-217) stay unspent (docs/protocol.md).", ""]
        return []
    out = table_selection_section(held, "table_heldout", "### Held out (seeds 200-207, run once)")
    if held_tripod is not None:
        out += table_selection_section(held_tripod, "table_heldout_tripod",
                                       "### The same episodes against the tripod")
    return out


def levers_section(lv) -> list[str]:
    """Issue 28 rungs 2 and 5: each lever's library on the 600 selection episodes."""
    out = ["## The GA levers, the descriptor and the library's cut on the selection episodes (rungs 2-5)", ""]
    if lv is None:
        return out + missing("levers")
    sp, so = lv["shipped"]["pgm"], lv["shipped"]["oracle"]
    out += [f"Each GA lever alone: the full 30-run sweep with the shipped library's GA settings plus the lever, "
            f"validated and trained as shipped (`scripts/lever_sweep.sh`); the `h3` rows keep the shipped "
            f"library (no GA) and train on the obstacle ahead `H` (rung 3, `--descriptor obstacle-ahead`), "
            f"with the tuned tripod's records (rung 4) and, for `h3-s` and `h3-best`, the library cut by "
            f"rung 1's survival score (`scripts/select_library.py`); the `-rec` rows decode whole records "
            f"instead of bins (`hexcpg evaluate --pgm-records`, design.md section 8) with the same models; "
            f"then {lv['episodes']}. Successes / "
            f"falls / time-outs; McNemar's exact p, paired on the same episodes (b: only the first succeeded, "
            f"c: only the second). The shipped library: PGM {sp['successes']} / {sp['falls']} / {sp['timeouts']}, "
            f"oracle {so['successes']} / {so['falls']} / {so['timeouts']}.", ""]
    rows = []
    for x in lv["levers"]:
        def cnt(c):
            return f"{c['successes']} / {c['falls']} / {c['timeouts']}"

        def pair(q):
            return f"b {q['first_only']}, c {q['second_only']}, p {q['mcnemar_p']:.2g}"
        rows.append([x["lever"], cnt(x["pgm"]), pair(x["pgm_vs_shipped_pgm"]), cnt(x["oracle"]),
                     pair(x["oracle_vs_shipped_oracle"]), cnt(x["tuned_tripod"]), pair(x["pgm_vs_tuned_tripod"])])
    out += table(["lever", "PGM", "PGM vs shipped PGM", "oracle", "oracle vs shipped oracle", "tuned tripod",
                  "PGM vs tuned tripod"], rows)
    out += ["Commands (the GA's or the library, then the validate and train flags; the rest as in "
            "`scripts/lever_sweep.sh`):", ""]
    out += [f"- {x['lever']}: `{'; '.join(x['command'].splitlines())}`" for x in lv["levers"]]
    out += ["", source("levers"), ""]
    return out


def server_section(load_r, bench) -> list[str]:
    """`hexcpg serve`: the load and fault loops, and the speed against the in-process env."""
    out = ["## The environment server (`hexcpg serve`, dm_env_rpc over gRPC)", ""]
    if load_r is None:
        out += missing("load_server")
    else:
        c, k, y = load_r["concurrent"], load_r["sigkill"], load_r["cycles"]
        rows = [[f"{c['clients']} concurrent clients x {c['steps_each']} steps", f"{thousands(c['steps'])} steps, "
                 f"{c['errors']} errors", f"{c['seconds']:.1f}"],
                ["a client killed with SIGKILL mid-episode", f"next client served ({k['next_client_steps']} steps); "
                 f"worlds {k['worlds_before']} before, {k['worlds_after_kill']} just after, {k['worlds_after']} after the "
                 f"idle timeout ("
                 f"{k['idle_timeout_s']:g} s)", ""],
                [f"{thousands(y['cycles'])} create/join/leave/destroy cycles", f"RSS {y['rss_before_mib']:.1f} -> "
                 f"{y['rss_after_mib']:.1f} MiB ({y['rss_growth_mib']:+.2f})", f"{y['seconds']:.1f}"]]
        out += [f"Bounded loops on loopback against one server (`{' '.join(load_r['server_args'])}`); "
                f"**{'all passed' if load_r['passed'] else 'FAILED'}**.", ""]
        out += table(["loop", "result", "s"], rows)
        out += [source("load_server"), ""]
    if bench is None:
        out += missing("bench_server")
    else:
        ip = bench["in_process"]
        rows = [["in-process `HexCPGEnv`", "1", thousands(ip["steps_per_second"], 1), f"{ip['latency_ms_p50']:.2f}",
                 f"{ip['latency_ms_p99']:.2f}", "1.00"]]
        for r in bench["remote"]:
            rows.append(["`RemoteEnv` over loopback", str(r["clients"]), thousands(r["steps_per_second"], 1),
                         f"{r['latency_ms_p50']:.2f}", f"{r['latency_ms_p99']:.2f}",
                         f"{r['steps_per_second'] / ip['steps_per_second']:.2f}"])
        out += [f"{bench['env']}; {bench['machine']['cpus']} cores, the server on 2 physics threads, each client "
                f"its own process (in-process and one client: the median of {bench.get('repeats', 1)} alternating runs). One client runs at **{bench['ratio_one_client_vs_in_process']:.2f}x** the "
                f"in-process env (the median of the adjacent pairs' ratios"
                + (f", which range {min(bench['pair_ratios_one_client_vs_in_process']):.2f}-"
                   f"{max(bench['pair_ratios_one_client_vs_in_process']):.2f}"
                   if bench.get("pair_ratios_one_client_vs_in_process") else "")
                + f"; target {bench['targets']['one_client_vs_in_process']}); 8 clients at "
                f"**{bench.get('ratio_eight_clients_vs_one', float('nan')):.2f}x** one client (target "
                f"{bench['targets']['eight_clients_vs_one']}).", ""]
        out += table(["env", "clients", "env steps/s", "p50 step (ms)", "p99 step (ms)", "vs in-process"], rows)
        out += [source("bench_server"), ""]
    return out


# ---------------------------------------------------------------------------------------------
# Assembly

def results_md() -> str:
    ev = load("evaluation")
    out = ["# Results", "",
           "Generated by `python scripts/results_md.py` from the files named under each table; do not "
           "edit by hand. To refresh a table, run the command under it, then the script "
           "(`--check` fails when this file is stale). The model is in [design.md](design.md), the "
           "history of variants tried in [experiments.md](experiments.md). Timings are from the "
           "machine that ran the command (the project's 2-core machine, shared and noisy: each timing "
           "is the fastest of its repeats).", ""]
    out += evaluation_section(ev) if ev is not None else ["## Evaluation (Tables I-III)", ""] + missing("evaluation")
    model, ds = load("model"), load("dataset")
    if model is not None:
        out += training_section(model)
    if ds is not None:
        out += dataset_section(ds)
    out += physics_section(load("bench"), load("bench_multibody"), load("mujoco"), load("walking_rates"))
    out += rate_section(load("rate_settings"), load("rate_sweep_settings"))
    out += walking_rates_section(load("walking_rates"), load("rate_sweep_rates"), load("rate_sweep_settings"))
    out += reuse_section(load("walking_rates_reuse"), load("rate_sweep_reuse"))
    out += pgm_bench_section(load("bench_pgm"))
    out += env_bench_section(load("bench_env"))
    out += render_bench_section(load("bench_render"))
    out += ga_bench_section(load("bench_ga"))
    out += sb3_bench_section(load("bench_sb3"))
    out += headroom_section(load("headroom"), load("headroom_control"))
    out += diagnosis_section(load("diagnosis"))
    out += screening_section()
    out += levers_section(load("levers"))
    out += retune_section(load("tuned_tripod"), load("retune_confirm"))
    out += conditions_section(load("conditions"))
    out += fit_table_section(load("fit_table"))
    out += table_selection_section(load("table_selection"))
    out += table_heldout_section(load("table_selection"), load("table_heldout"), load("table_heldout_tripod"))
    out += robustness_section(load("fuzz"), load("soak"))
    out += server_section(load("load_server"), load("bench_server"))
    out += heldout_section(load("benchmark_heldout"))
    out += heldout_section(load("benchmark_heldout_weakleg"), "benchmark_heldout_weakleg",
                           "### The same on the weak-leg robot (`--robot weak-leg`)")
    out += rl_curves_section(load("rl_curves"))
    out += rllib_section(load("bench_rllib"))
    out += benchmark_section(load("benchmark"), ev, load("ga_report"), load("pgm_train_report"))
    out += weakleg_section(load("benchmark_weakleg"), load("robot_axis"))
    while out and out[-1] == "":
        out.pop()
    return "\n".join(out) + "\n"


def readme_with_block(readme: str) -> str:
    ev = load("evaluation")
    if BEGIN not in readme or END not in readme:
        raise SystemExit(f"{README} has no {BEGIN} ... {END} block")
    head, rest = readme.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    block = headline(ev) if ev is not None else missing("evaluation")[:1]
    block += heldout_headline(load("benchmark_heldout"))
    return head + BEGIN + "\n" + "\n".join(block).rstrip("\n") + "\n" + END + tail


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if docs/results.md or README.md is stale")
    args = ap.parse_args(argv)
    want = {RESULTS_MD: results_md(), README: readme_with_block((ROOT / README).read_text())}
    stale = [p for p, text in want.items()
             if not (ROOT / p).exists() or (ROOT / p).read_text() != text]
    if args.check:
        for p in stale:
            print(f"{p} is stale: run python scripts/results_md.py", file=sys.stderr)
        return 1 if stale else 0
    for p in stale:
        (ROOT / p).write_text(want[p])
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
