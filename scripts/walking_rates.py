#!/usr/bin/env python3
"""Issue 36, lever 1: the walking checks as rates (docs/protocol.md, 2026-12-24). Every setting
walks the battery as replicates (`hexcpg walking --replicates N --json`: replicate 0 the fixed
battery, replicate r >= 1 from the start phase drawn from its seed on seeds 4 r on), and each of
the five checks (four walking checks and the 10 mm joint-error bound) is paired with the 240 Hz
default's on the same replicates: the setting passes a check when its pass count is at least the
default's minus ``--margin`` and, when lower, not significantly lower (McNemar exact, two-sided
p >= 0.05). Per rate the settings of scripts/rate_settings.py's grid are walked in order of cost
(the setting's instructions per physics step at 200 Hz in docs/data/rate_settings.json, times
the rate) until one passes all five: the rate's candidate. The cheapest candidate cheaper than
the default is the one the protocol sends to the paired selection episodes.

    .venv/bin/python scripts/walking_rates.py --out docs/data/walking_rates.json
    .venv/bin/python scripts/walking_rates.py --settings 80:3:3:1 --out OUT.json  # only these, judged
    .venv/bin/python scripts/walking_rates.py --settings 120:2:4:1,120:2:4:1:2 --measured-costs --out OUT.json

The reference is 240 Hz with 1 iteration of 4 PGS passes (``HexCPG-v0``'s physics, the default when
the rule was registered), named ``default`` in the output.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

from hexcpg import _core

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rate_settings import DEFAULT, GRID, ROOT, flags  # noqa: E402
from rate_settings import cost as measure  # noqa: E402
from rate_sweep import parse_setting  # noqa: E402

COST_RATE = 200.0


def walk(exe: str, s, n: int) -> dict:
    p = subprocess.run([exe, "walking", "--json", "--replicates", str(n), *flags(s)], capture_output=True,
                       text=True)
    if p.returncode != 0:
        raise SystemExit(f"hexcpg walking failed: {p.stderr}")
    return json.loads(p.stdout)


def per_step_costs(path: str) -> dict:
    """Instructions per physics step of each grid setting at COST_RATE (and of the default)."""
    rows = json.loads(Path(path).read_text())["settings"]
    out = {}
    for r in rows:
        key = (r["solver_iterations"], r["pgs_iterations"], r["stabilization_iterations"])
        if r.get("instructions_per_step") and (r["rate_hz"] == COST_RATE or (r["rate_hz"], *key) == DEFAULT):
            out[(r["rate_hz"], *key)] = r["instructions_per_step"]
    missing = [g for g in GRID if (COST_RATE, *g) not in out]
    if missing or DEFAULT not in out:
        raise SystemExit(f"--costs {path}: no instructions per step at {COST_RATE:g} Hz for {missing}")
    return out


def summarize(w: dict) -> dict:
    """The counts, and per check the failed conditions (their text up to the measured value)."""
    out = {"passes": {c["name"]: c["passes"] for c in w["checks"]},
           "passed_on": {c["name"]: c["passed_on"] for c in w["checks"]},
           "falls": sum(w["falls"]), "runs": sum(len(r["runs"]) for r in w["reports"]),
           "median_worst_joint_error_mm": sorted(w["worst_joint_error_mm"])[len(w["worst_joint_error_mm"]) // 2],
           "max_worst_joint_error_mm": max(w["worst_joint_error_mm"])}
    why = Counter()
    for r in w["reports"]:
        for c in r["checks"]:
            for f in c["failed"]:
                why[f"{c['name']}: {re.split(r' -?[0-9]', f)[0]}"] += 1
    out["failed_conditions"] = dict(why.most_common())
    return out


def judge(row: dict, base: dict, margin: int) -> dict:
    """Each check paired with the default's on the same replicates (module docs)."""
    res, ok = {}, True
    for name, mine in row["passed_on"].items():
        theirs = base["passed_on"][name]
        b = sum(t and not m for t, m in zip(theirs, mine))
        c = sum(m and not t for t, m in zip(theirs, mine))
        p = _core.mcnemar(b, c)[0]
        lower = row["passes"][name] < base["passes"][name]
        passed = row["passes"][name] >= base["passes"][name] - margin and (not lower or p >= 0.05)
        res[name] = {"passes": row["passes"][name], "default_passes": base["passes"][name], "default_only": b,
                     "setting_only": c, "mcnemar_p": p, "passed": passed}
        ok &= passed
    return {"checks": res, "passed": ok}


def label(s) -> str:
    return f"{s[0]:g} Hz {s[1]}x{s[2]} PGS stab {s[3]}" + (f" reuse {s[4]:g} deg" if len(s) > 4 else "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rates", default="200,160,120,100,80,60")
    ap.add_argument("--replicates", type=int, default=40)
    ap.add_argument("--margin", type=int, default=4, help="passes below the default's a check may lose")
    ap.add_argument("--settings", help="RATE:ITERATIONS:PGS:STABILIZATION,... to walk and judge instead of the grid "
                    "(each costed as a grid setting, or by --measured-costs; RATE:I:P:S:DEG adds a joint-row reuse bound)")
    ap.add_argument("--costs", default=str(ROOT / "docs/data/rate_settings.json"))
    ap.add_argument("--measured-costs", action="store_true",
                    help="cost every walked setting (and the reference) by callgrind at its own rate "
                         "(scripts/rate_settings.py's measure) instead of --costs' 200 Hz per-step figures")
    ap.add_argument("--hexcpg", default=str(ROOT / "target/release/hexcpg"))
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    if a.replicates < 1:
        raise SystemExit(f"--replicates must be at least 1, got {a.replicates}")
    costs = per_step_costs(a.costs)

    measured = {}

    def cost(s):
        if a.measured_costs:
            if s not in measured:
                measured[s] = measure(a.hexcpg, s)["instructions_per_sim_second"]
            return measured[s]
        per_step = costs[DEFAULT] if s == DEFAULT else costs[(COST_RATE, *s[1:])]
        return per_step * s[0]

    if a.settings:
        only = [tuple(parse_setting(t).values()) for t in a.settings.split(",")]
        if any(len(s) > 4 for s in only) and not a.measured_costs:
            raise SystemExit("error: --settings with a joint-row reuse bound needs --measured-costs "
                             "(the grid's costs are without reuse)")
        bad = [s for s in only if s[1:4] not in GRID]
        if bad:
            raise SystemExit(f"--settings: {bad} not in the grid of scripts/rate_settings.py (no cost)")
        plan = [[s] for s in only]
    else:
        plan = [sorted(((float(r), *g) for g in GRID), key=cost) for r in a.rates.split(",")]
    t0 = time.perf_counter()
    base = summarize(walk(a.hexcpg, DEFAULT, a.replicates))
    base_cost = cost(DEFAULT)
    print(f"default {label(DEFAULT)}: " + ", ".join(f"{k} {v}" for k, v in base["passes"].items())
          + f" of {a.replicates}; falls {base['falls']} of {base['runs']}", flush=True)
    out = {"rule": "docs/protocol.md 2026-12-24", "replicates": a.replicates, "margin": a.margin,
           "cost": ("instructions per simulated second by callgrind at each setting's own rate "
                    "(scripts/rate_settings.py's measure)" if a.measured_costs else
                    f"instructions per physics step at {COST_RATE:g} Hz ({a.costs}) times the rate"),
           "default": {"setting": list(DEFAULT), "instructions_per_sim_second": base_cost, **base},
           "walked": [], "candidates": {}}
    for settings in plan:
        rate = settings[0][0]
        for s in settings:
            row = summarize(walk(a.hexcpg, s, a.replicates))
            verdict = judge(row, base, a.margin)
            entry = {"setting": list(s), "instructions_per_sim_second": cost(s),
                     "speedup_over_default": base_cost / cost(s), **row, **verdict}
            out["walked"].append(entry)
            lost = [f"{k} {v['passes']} vs {v['default_passes']} (p {v['mcnemar_p']:.2g})"
                    for k, v in verdict["checks"].items() if not v["passed"]]
            print(f"{label(s)} ({entry['speedup_over_default']:.2f}x): "
                  + ("pass" if verdict["passed"] else "FAIL " + "; ".join(lost))
                  + f"; falls {row['falls']}, median worst joint error {row['median_worst_joint_error_mm']:.1f} mm"
                  + f" [{time.perf_counter() - t0:.0f} s]", flush=True)
            if verdict["passed"]:
                out["candidates"][f"{rate:g}"] = entry
                break
    cheaper = [c for c in out["candidates"].values() if c["instructions_per_sim_second"] < base_cost]
    out["chosen_for_selection"] = min(cheaper, key=lambda c: c["instructions_per_sim_second"])["setting"] \
        if cheaper else None
    for k, c in out["candidates"].items():
        print(f"candidate at {k} Hz: {label(c['setting'])}, {c['speedup_over_default']:.2f}x the default")
    print(f"to the selection episodes: {out['chosen_for_selection']}")
    Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
    print(f"-> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
