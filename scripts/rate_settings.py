#!/usr/bin/env python3
"""Issue 36, lever 1: each physics rate's solver settings. For every setting of a grid (rate,
solver iterations, PGS passes, stabilization passes) the walking checks (`hexcpg walking
--json`: the battery of gait runs and the joint-error bound) and, for the settings that pass,
the cost by instruction count: valgrind's callgrind on `hexcpg rollout --gait tripod` of 10 and
2 simulated seconds, the difference over the 8 s between (the episode's set-up cancels out),
in instructions per simulated second and per physics step. Per rate the cheapest passing
setting is the rate's best; its speed-up is the 240 Hz default's instructions per simulated
second over its own. The settings that pass the flat tripod check (no fall, >= 4 m, drift within
0.75 m, its joint error below 10 mm: the one check MuJoCo's model of scripts/mujoco_compare.py
plays) are costed too (``flat_check_passed``), for the comparison with MuJoCo on the same check.

    .venv/bin/python scripts/rate_settings.py --out docs/data/rate_settings.json
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The reference: today's default (240 Hz, 1 iteration of 4 PGS passes, 1 stabilization pass).
DEFAULT = (240.0, 1, 4, 1)
FLAT_CHECKS = ("tripod_walks_straight_on_flat_ground",)
GRID = [(1, 4, 1), (1, 5, 1), (1, 6, 1), (1, 8, 1), (1, 10, 1), (1, 12, 1), (1, 4, 2), (1, 6, 2), (2, 2, 1), (2, 3, 1),
        (2, 4, 1), (3, 2, 1), (3, 3, 1)]


def flags(s):
    """The CLI flags of a setting (rate, iterations, PGS, stabilization[, joint-row reuse bound])."""
    rate, it, pgs, stab = s[:4]
    return ["--rate-hz", f"{rate:g}", "--solver-iterations", str(it), "--pgs-iterations", str(pgs),
            "--stabilization-iterations", str(stab), *(["--joint-row-reuse", f"{s[4]:g}"] if len(s) > 4 else [])]


def walking(exe, s):
    p = subprocess.run([exe, "walking", "--json", *flags(s)], capture_output=True, text=True)
    if p.returncode not in (0, 1):
        raise SystemExit(f"hexcpg walking failed: {p.stderr}")
    return json.loads(p.stdout)


def instructions(exe, s, seconds):
    p = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", exe, "rollout",
                        "--gait", "tripod", "--seconds", f"{seconds:g}", "--json", *flags(s)],
                       capture_output=True, text=True, check=True)
    m = re.search(r"Collected : (\d+)", p.stderr)
    return int(m.group(1)), json.loads(p.stdout)["physics_steps"]


def cost(exe, s):
    (i10, n10), (i2, n2) = instructions(exe, s, 10.0), instructions(exe, s, 2.0)
    return {"instructions_per_sim_second": (i10 - i2) / 8.0, "instructions_per_step": (i10 - i2) / (n10 - n2)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rates", default="200,160,120,100,80,60")
    ap.add_argument("--hexcpg", default=str(ROOT / "target/release/hexcpg"))
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    settings = [DEFAULT] + [(float(r), *g) for r in a.rates.split(",") for g in GRID]
    rows = []
    for s in settings:
        w = walking(a.hexcpg, s)
        failed = [c["name"] for c in w["checks"] if not c["passed"]]
        row = {"rate_hz": s[0], "solver_iterations": s[1], "pgs_iterations": s[2], "stabilization_iterations": s[3],
               "passed": w["passed"], "failed_checks": failed, "worst_joint_error_mm": w["worst_joint_error_mm"],
               "wave_x_m": next(r["x_m"] for r in w["runs"] if r["run"] == "wave, flat")}
        row["flat_check_passed"] = not any(c in failed for c in FLAT_CHECKS)
        if row["flat_check_passed"]:
            row.update(cost(a.hexcpg, s))
        rows.append(row)
        print(f"{s[0]:g} Hz {s[1]}x{s[2]} PGS, stab {s[3]}: {'pass' if w['passed'] else 'FAIL ' + ','.join(failed)}, "
              f"worst {row['worst_joint_error_mm']:.2f} mm, wave x {row['wave_x_m']:.2f} m"
              + (f", {row['instructions_per_sim_second'] / 1e6:.1f} M instr/sim s" if "instructions_per_sim_second" in row
                 else ""), flush=True)
    base = rows[0]["instructions_per_sim_second"]
    best, flat_best = {}, None
    for r in rows:
        if r["flat_check_passed"]:
            r["speedup_over_default"] = base / r["instructions_per_sim_second"]
            if flat_best is None or r["instructions_per_sim_second"] < flat_best["instructions_per_sim_second"]:
                flat_best = r
        if r["passed"]:
            k = f"{r['rate_hz']:g}"
            if k not in best or r["instructions_per_sim_second"] < best[k]["instructions_per_sim_second"]:
                best[k] = r
    out = {"battery": "hexcpg walking (hexcpg_env::walking: 18 runs, the walking tests' thresholds, "
                      "joint error < 10 mm on every run)",
           "cost": "callgrind instructions of `hexcpg rollout --gait tripod`, 10 s minus 2 s, per simulated second",
           "settings": rows, "best_per_rate": best, "best_on_the_flat_check": flat_best}
    Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
    for k, r in best.items():
        print(f"best at {k} Hz: {r['solver_iterations']}x{r['pgs_iterations']} PGS, stab {r['stabilization_iterations']}: "
              f"{r['speedup_over_default']:.2f}x the default by instructions, worst {r['worst_joint_error_mm']:.2f} mm")
    print(f"-> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
