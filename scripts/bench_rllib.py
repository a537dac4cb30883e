#!/usr/bin/env python3
"""RLlib's training throughput on HexCPG-v0 (env steps per wall second of an iteration: sampling and update): PPO (``scripts/rllib_train.py``) with 1 and then 2 env
runners on a local Ray, ``--iterations`` iterations of ``--batch`` env steps each; the env steps
per wall second of the iterations after the first (which starts the runners), both in one run.

    .venv/bin/python scripts/bench_rllib.py --json docs/data/bench_rllib.json
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=4)
    ap.add_argument("--batch", type=int, default=2000)
    ap.add_argument("--runners", default="1,2")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    import rllib_train

    out = {"iterations": args.iterations, "batch": args.batch, "runs": []}
    for n in [int(x) for x in args.runners.split(",")]:
        with tempfile.TemporaryDirectory() as d:
            m = rllib_train.train(iterations=args.iterations, env_runners=n, envs=1, out=d, batch=args.batch,
                                  progress=False)
        out["runs"].append({"env_runners": n, "env_steps_per_s": m["env_steps_per_s"], "env_steps": m["env_steps"],
                            "wall_seconds": m["wall_seconds"], "ray": m["ray"],
                            "per_iteration": [e["env_steps_per_s"] for e in m["log"]]})
        print(f"{n} env runner(s): {m['env_steps_per_s']:.0f} env steps/s", flush=True)
    r = {x["env_runners"]: x["env_steps_per_s"] for x in out["runs"]}
    if 1 in r and 2 in r:
        out["two_over_one"] = r[2] / r[1]
        print(f"2 runners / 1: {out['two_over_one']:.2f}x")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
