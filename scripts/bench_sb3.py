#!/usr/bin/env python3
"""Env steps/s of ``hexcpg.sb3.HexCPGSB3VecEnv`` against SB3's ``DummyVecEnv`` over
``gymnasium.make("HexCPG-v0")``, same number of envs, same actions, same seeds.

Both step ``--steps`` vector steps of random actions (task ``path``, random paths, obstacles,
200-step limit, autoresets included) after one warm-up step; the two are interleaved
``--repeats`` times (the machine is shared and noisy) and the fastest repeat of each is reported
with their ratio, and the CPU seconds per wall second each used (how many cores it got: on a
busy machine the adapter's threads get no more CPU than one thread). ``--json`` prints one
object.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

import hexcpg  # noqa: F401
from hexcpg.sb3 import HexCPGSB3VecEnv

KW = dict(task="path", path="random", terrain="obstacles", obstacle_height=0.025)


def make(kind: str, n: int):
    if kind == "dummy":
        return DummyVecEnv([lambda: gymnasium.make("HexCPG-v0", **KW) for _ in range(n)])
    return HexCPGSB3VecEnv(n, max_episode_steps=hexcpg.MAX_EPISODE_STEPS, **KW)


def time_one(kind: str, n: int, steps: int, seed: int) -> tuple[float, float]:
    """(env steps/s, CPU seconds per wall second of the process) of one repeat."""
    venv = make(kind, n)
    venv.seed(seed)
    venv.reset()
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (steps + 1, n, 18)).astype(np.float32)
    venv.step(actions[0])
    t0, c0 = time.perf_counter(), time.process_time()
    for a in actions[1:]:
        venv.step(a)
    dt = time.perf_counter() - t0
    cpu = time.process_time() - c0
    venv.close()
    return steps * n / dt, cpu / dt


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--envs", type=int, default=2)
    ap.add_argument("--steps", type=int, default=100, help="vector steps per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    for name in ("envs", "steps", "repeats"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    best = {"dummy": 0.0, "adapter": 0.0}
    runs = {"dummy": [], "adapter": []}
    cores = {"dummy": [], "adapter": []}
    load = os.getloadavg()[0]
    for _ in range(args.repeats):
        for kind in ("dummy", "adapter"):
            r, c = time_one(kind, args.envs, args.steps, args.seed)
            runs[kind].append(r)
            cores[kind].append(c)
            best[kind] = max(best[kind], r)
    out = {
        "envs": args.envs,
        "steps_per_repeat": args.steps,
        "repeats": args.repeats,
        "dummy_vec_env_steps_per_s": best["dummy"],
        "adapter_steps_per_s": best["adapter"],
        "ratio": best["adapter"] / best["dummy"],
        "all_runs": runs,
        "cpu_per_wall": cores,
        "loadavg_1min_at_start": load,
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.envs} envs, {args.steps} vector steps x {args.repeats} interleaved repeats (best):")
        print(f"  DummyVecEnv(gymnasium.make)  {best['dummy']:8.1f} env steps/s")
        print(f"  HexCPGSB3VecEnv              {best['adapter']:8.1f} env steps/s  ({out['ratio']:.2f}x)")
        print(f"  cores used (CPU s per wall s): DummyVecEnv {max(cores['dummy']):.2f}, adapter "
              f"{max(cores['adapter']):.2f}; load average at start {load:.2f} (other jobs take cores: "
              f"the adapter's speed-up needs {args.envs} free ones)")


if __name__ == "__main__":
    main()
