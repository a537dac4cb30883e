#!/usr/bin/env python3
"""Soak test: a ``HexCPGEnv`` and a ``HexCPGVectorEnv`` run through many physics steps and resets
over random terrains, tasks, paths and actions; every observation must be finite and inside the
observation space, every reward finite, and the process's memory (RSS) must stay flat.

    .venv/bin/python scripts/soak.py --physics-steps 1000000 --json docs/data/soak.json

The single env and the vector env (4 episodes on 2 threads) take turns in blocks; an episode
ends on termination, at the time limit or after a random 1-8 steps (to reset often). RSS is read
from ``/proc/self/status`` after a warm-up (the first tenth of the steps) and at the end; the run
fails (exit 1) on a bad value or when RSS grew by more than ``--max-rss-growth-mb``.
``tests/test_soak.py`` runs a short version.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import hexcpg  # noqa: F401  (registers HexCPG-v0)
from hexcpg import _core
from hexcpg.env import OBS_BOUND, HexCPGEnv
from hexcpg.vector import HexCPGVectorEnv

TERRAINS = ("flat", "obstacles", "course", "random")


def rss_mb() -> float:
    """Resident set size of this process (MiB), from /proc/self/status."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


def check(obs: np.ndarray, reward, where: str) -> None:
    if not np.all(np.isfinite(obs)) or np.abs(obs).max() > OBS_BOUND:
        raise AssertionError(f"{where}: observation not finite or out of bounds: {obs}")
    if not np.all(np.isfinite(reward)):
        raise AssertionError(f"{where}: non-finite reward {reward}")


def random_kwargs(rng: np.random.Generator) -> dict:
    task = str(rng.choice(["curvature", "path"]))
    kw = dict(task=task, terrain=str(rng.choice(TERRAINS)), obstacle_height=float(rng.uniform(0, 0.12)),
              density=float(rng.uniform(0, 4)), robot=str(rng.choice(["standard", "weak-leg"])))
    if task == "path":
        kw["path"] = rng.choice([1, 2, 3, "random"]).item()
    else:
        kw["curvature"] = float(rng.uniform(-2, 2))
    return kw


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--physics-steps", type=int, default=1_000_000, help="physics steps in all (default 1,000,000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-rss-growth-mb", type=float, default=50.0,
                    help="fail if RSS grew by more than this after the warm-up (default 50 MiB)")
    ap.add_argument("--json", type=Path, help="write the figures to this JSON file")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    if args.physics_steps < 1000:
        ap.error("--physics-steps must be at least 1000")
    try:
        from tqdm import tqdm
    except ImportError:  # the scripts extra brings tqdm; run without a bar otherwise
        tqdm = None
    rng = np.random.default_rng(args.seed)
    cfg = json.loads(_core.default_config_json())  # the envs run the default period and rate
    per_period = round(cfg["control_period"] * cfg["physics"]["rate_hz"])
    settle = round(cfg["settle_seconds"] * cfg["physics"]["rate_hz"])
    done = steps = resets = vec_steps = 0
    warm_at = args.physics_steps // 10
    rss_start = None
    rss_samples: list[tuple[int, float]] = []
    bar = None if args.quiet or tqdm is None else tqdm(total=args.physics_steps, unit="step", unit_scale=True)
    t0 = time.time()
    block = 0
    while done < args.physics_steps:
        kw = random_kwargs(rng)
        before = done
        if block % 2 == 0:
            env = HexCPGEnv(**kw)
            for _ in range(4):
                obs, _ = env.reset(seed=int(rng.integers(2**32)))
                resets += 1
                done += settle
                check(obs, 0.0, "reset")
                for _ in range(int(rng.integers(1, 9))):
                    obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 18).astype(np.float32))
                    steps += 1
                    done += per_period
                    check(obs, r, f"step {kw}")
                    if term:
                        break
        else:
            vec = HexCPGVectorEnv(num_envs=4, threads=2, max_episode_steps=int(rng.integers(1, 9)), **kw)
            obs, _ = vec.reset(seed=int(rng.integers(2**32)))
            resets += 4
            done += 4 * settle
            check(obs, 0.0, "vector reset")
            for _ in range(12):
                obs, r, term, trunc, info = vec.step(rng.uniform(-1, 1, (4, 18)).astype(np.float32))
                stepped = info["_sim_time"]
                vec_steps += int(stepped.sum())
                done += per_period * int(stepped.sum()) + settle * int((~stepped).sum())
                resets += int((~stepped).sum())
                check(obs, r, f"vector step {kw}")
            vec.close()
        block += 1
        if bar is not None:
            bar.update(done - before)
        if rss_start is None and done >= warm_at:
            rss_start = rss_mb()
        if block % 20 == 0:
            rss_samples.append((done, round(rss_mb(), 1)))
    if bar is not None:
        bar.close()
    rss_end = rss_mb()
    growth = rss_end - (rss_start if rss_start is not None else rss_end)
    report = {
        "command": "scripts/soak.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "physics_steps": done, "env_steps": steps, "vector_env_steps": vec_steps, "resets": resets,
        "rss_mb_after_warmup": round(rss_start or rss_end, 1), "rss_mb_end": round(rss_end, 1),
        "rss_growth_mb": round(growth, 1), "max_rss_growth_mb": args.max_rss_growth_mb,
        "rss_samples": rss_samples, "seconds": round(time.time() - t0, 1), "bad_values": 0,
    }
    print(f"{done} physics steps ({steps} env steps, {vec_steps} vector-env steps), {resets} resets, "
          f"RSS {report['rss_mb_after_warmup']} -> {report['rss_mb_end']} MiB ({growth:+.1f}), "
          f"{report['seconds']:.0f} s; every value finite and in bounds")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    if growth > args.max_rss_growth_mb:
        print(f"error: RSS grew by {growth:.1f} MiB, more than {args.max_rss_growth_mb}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
