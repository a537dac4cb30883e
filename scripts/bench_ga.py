#!/usr/bin/env python3
"""GA throughput: rollouts/s and physics steps/s of ``hexcpg ga`` on 1 and 2 threads and of
``scripts/ga_ray.py`` with local Ray actors, on one small sweep of 10 s rollouts (the paper's
rollout length), each measured ``--repeats`` times (fastest kept), plus an estimate of the
paper's full sweep (docs/design.md section 6) in core-hours from the 1-thread figure.

    .venv/bin/python scripts/bench_ga.py --repeats 2
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

from tqdm import tqdm

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEXCPG = os.path.join(ROOT, "target", "release", "hexcpg")


def paper_rollouts() -> int:
    """Rollouts of the paper's sweep (the Rust ``SweepConfig::default()``: 6 heights x 5
    curvatures, 100 individuals x 200 generations x 10 fields)."""
    from hexcpg import _core

    d = json.loads(_core.default_sweep_config_json())
    runs = len(d["heights"]) * len(d["curvatures"]) * len(d["robots"])
    return runs * d["ga"]["population"] * d["ga"]["generations"] * d["fields"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--seconds", type=float, default=10.0, help="rollout length (s)")
    p.add_argument("--workers", type=int, default=2, help="Ray actors")
    p.add_argument("--json", action="store_true")
    p.add_argument("--hexcpg", default=HEXCPG, help="the hexcpg binary timed (default: this tree's)")
    p.add_argument("--baseline", metavar="HEXCPG",
                   help="also time this (older) binary on 1 and 2 threads, interleaved in the same run")
    p.add_argument("--no-ray", action="store_true",
                   help="skip the Ray row (it runs the installed Python package, not --hexcpg)")
    args = p.parse_args(argv)
    budget = ["--heights", "0,0.05", "--curvatures", "0,0.4", "--population", "8", "--generations", "3",
              "--fields", "2", "--seconds", str(args.seconds), "--seed", "0"]
    runs = {"threads_1": [args.hexcpg, "ga", *budget, "--threads", "1", "--json"],
            "threads_2": [args.hexcpg, "ga", *budget, "--threads", "2", "--json"],
            "ray": [sys.executable, os.path.join(ROOT, "scripts", "ga_ray.py"), *budget,
                    "--workers", str(args.workers), "--json"]}
    if args.no_ray:
        del runs["ray"]
    if args.baseline:
        for t in ("1", "2"):
            runs[f"baseline_threads_{t}"] = [args.baseline, "ga", *budget, "--threads", t, "--json"]
    best: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in tqdm(range(args.repeats), desc="repeats"):
            for name, cmd in runs.items():  # interleaved, so a slow spell hits all of them
                out = os.path.join(tmp, f"{name}-{rep}.json")
                r = subprocess.run([*cmd, "--out", out], capture_output=True, text=True)
                if r.returncode != 0:
                    print(r.stderr, file=sys.stderr)
                    return 1
                rep_json = json.loads(r.stdout.strip().splitlines()[-1])
                if name not in best or rep_json["rollouts_per_s"] > best[name]["rollouts_per_s"]:
                    best[name] = rep_json
    one = best["threads_1"]["rollouts_per_s"]
    PAPER_ROLLOUTS = paper_rollouts()
    core_hours = PAPER_ROLLOUTS / one / 3600.0
    report = {
        "rollout_seconds": args.seconds,
        "threads_1": {k: best["threads_1"][k] for k in ("rollouts_per_s", "physics_steps_per_s")},
        "threads_2": {k: best["threads_2"][k] for k in ("rollouts_per_s", "physics_steps_per_s")},
        "scaling_2_threads": best["threads_2"]["rollouts_per_s"] / one,
        "paper_sweep_rollouts": PAPER_ROLLOUTS,
        "paper_sweep_core_hours": core_hours,
        "paper_sweep_hours_on_2_threads": PAPER_ROLLOUTS / best["threads_2"]["rollouts_per_s"] / 3600.0,
    }
    if "ray" in best:
        report["ray"] = {k: best["ray"][k] for k in ("rollouts_per_s", "physics_steps_per_s", "workers")}
        report["ray_over_2_threads"] = best["ray"]["rollouts_per_s"] / best["threads_2"]["rollouts_per_s"]
    if args.baseline:
        for t in ("1", "2"):
            b = best[f"baseline_threads_{t}"]
            report[f"baseline_threads_{t}"] = {k: b[k] for k in ("rollouts_per_s", "physics_steps_per_s")}
            report[f"speedup_threads_{t}"] = best[f"threads_{t}"]["rollouts_per_s"] / b["rollouts_per_s"]
    if args.json:
        print(json.dumps(report))
    else:
        print("| run | rollouts/s | physics steps/s |\n|---|---|---|")
        for name in runs:
            print(f"| {name} | {best[name]['rollouts_per_s']:.1f} | {best[name]['physics_steps_per_s']:,.0f} |")
        print(f"2 threads: {report['scaling_2_threads']:.2f}x one thread")
        if "ray" in report:
            print(f"Ray ({args.workers} actors): {report['ray_over_2_threads']:.2f}x the 2 threads")
        if args.baseline:
            print(f"against --baseline: {report['speedup_threads_1']:.2f}x on 1 thread, "
                  f"{report['speedup_threads_2']:.2f}x on 2 threads")
        print(f"paper's sweep ({PAPER_ROLLOUTS:.1e} rollouts of {args.seconds:g} s): "
              f"{core_hours:.0f} core-hours, {report['paper_sweep_hours_on_2_threads']:.0f} h on this machine")
    return 0


if __name__ == "__main__":
    sys.exit(main())
