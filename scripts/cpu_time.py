#!/usr/bin/env python3
"""Runs a command and writes its CPU seconds (user + system of the command and its children), wall
seconds and its own JSON output (when it prints one object) to a JSON report: how the pipeline's
steps get a ``cpu_seconds`` that ``scripts/train_rl.py --cpu-seconds pgm`` reads.

    .venv/bin/python scripts/cpu_time.py --json docs/data/validate_report.json -- \\
        target/release/hexcpg validate --dataset policy/data/ga_dataset.json --out /tmp/v.json --fields 4 --seconds 20 --json
"""

import argparse
import json
import resource
import subprocess
import sys
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", required=True, help="the report to write")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="-- then the command")
    args = ap.parse_args(argv)
    cmd = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not cmd:
        ap.error("give the command after --")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        sys.exit(r.returncode)
    try:
        out = json.loads(r.stdout)
    except ValueError:
        out = {}
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rep = dict(out if isinstance(out, dict) else {}, command=" ".join(cmd), wall_seconds_measured=wall,
               cpu_seconds=cpu, cpu_seconds_source="getrusage(RUSAGE_CHILDREN) user + system, scripts/cpu_time.py")
    with open(args.json, "w") as f:
        f.write(json.dumps(rep, indent=1) + "\n")
    print(f"{cpu:.1f} CPU s, {wall:.1f} s wall -> {args.json}")


if __name__ == "__main__":
    main()
