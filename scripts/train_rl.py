#!/usr/bin/env python3
"""Trains the reinforcement-learning baselines of the benchmark: PPO and SAC (stable-baselines3).

Environment: ``HexCPG-v0`` with ``task="path"``, a new random path (``path="random"``) and a new
random terrain (``terrain="random"``: flat, Poisson boxes of a GA height, or the rising course)
every episode, the standard robot, 200 control periods (100 s) per episode at most, and the
evaluation episodes' dynamics (``hexcpg.benchmarking.evaluation_dynamics()``: the parameter
ramp and the random CPG start phase of ``hexcpg evaluate``). Observation
and action spaces are the env's own: the 29 observations (curvature command, roughness E, robot
model M, attitude, velocities, path errors, look-ahead point, CPG phases) and the 18 CPG
parameters in ``[-1, 1]``, the same inputs and outputs the PGM controller has. ``--envs`` episodes
run together in Rust through ``hexcpg.sb3.HexCPGSB3VecEnv`` (wrapped in ``VecMonitor``).

Budget (the shipped run, ``python scripts/train_rl.py``): PPO ``--ppo-steps`` env steps and SAC
``--sac-steps`` env steps (defaults below), seed ``--seed`` (0) for the networks, the env
seeds ``seed + i`` and everything else. Outputs, per algorithm, under ``--out`` (default
``results/rl``; never committed):

- ``<algo>/model.zip``      the trained policy (``PPO.load`` / ``SAC.load``);
- ``<algo>/model.json``     env steps, wall and CPU seconds, hyper-parameters, versions;
- ``<algo>/progress.csv``   SB3's CSV log (no TensorBoard);
- ``<algo>/checkpoints/``   a checkpoint every ``--checkpoint-every`` env steps.

A tqdm bar shows the env steps. Same seed and budget, same model (up to the float
nondeterminism of torch's CPU kernels, which with one torch thread is none).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ALGOS = ("ppo", "sac")
DEFAULT_STEPS = {"ppo": 50_000, "sac": 12_000}
ENV_KWARGS = dict(task="path", path="random", terrain="random", robot="standard")


def default_env_kwargs() -> dict:
    """``ENV_KWARGS`` plus the evaluation episodes' dynamics (``policy/src/evaluate.rs``: the
    parameter ramp, a seeded random CPG start phase), so the policies train on what they are
    tested on."""
    from hexcpg.benchmarking import evaluation_dynamics

    return dict(ENV_KWARGS, config=evaluation_dynamics())

HYPER = {
    "ppo": dict(n_steps=256, batch_size=64, n_epochs=10, learning_rate=3e-4, gamma=0.99, gae_lambda=0.95,
                clip_range=0.2, ent_coef=0.0),
    "sac": dict(learning_rate=3e-4, buffer_size=100_000, learning_starts=500, batch_size=256, tau=0.005,
                gamma=0.99, train_freq=1, gradient_steps=1),
}


def _positive_int(name):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {v}")
        return v

    return parse


def make_vec_env(num_envs: int, seed: int, max_episode_steps: int, env_kwargs: dict | None = None):
    from stable_baselines3.common.vec_env import VecMonitor

    from hexcpg.sb3 import HexCPGSB3VecEnv

    venv = HexCPGSB3VecEnv(num_envs, max_episode_steps=max_episode_steps, **(env_kwargs or default_env_kwargs()))
    venv.seed(seed)
    return VecMonitor(venv)


def _tqdm_callback(total: int, desc: str, disable: bool):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class TqdmCallback(BaseCallback):
        """A tqdm bar over env steps (SB3's own needs ``rich``)."""

        def _on_training_start(self):
            self.bar = tqdm(total=total, desc=desc, unit="step", disable=disable, file=sys.stderr)

        def _on_step(self):
            self.bar.update(self.model.num_timesteps - self.bar.n)
            return True

        def _on_training_end(self):
            self.bar.close()

    return TqdmCallback()


def train(algo: str, steps: int, seed: int = 0, out: str | Path = "results/rl", num_envs: int = 2,
          max_episode_steps: int = 200, checkpoint_every: int = 10_000, progress: bool = True,
          env_kwargs: dict | None = None, hyper: dict | None = None) -> dict:
    """Trains ``algo`` for ``steps`` env steps; returns the metadata written to ``model.json``."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure

    torch.set_num_threads(1)  # small MLPs: one thread is fastest and leaves the cores to the env
    folder = Path(out) / algo
    folder.mkdir(parents=True, exist_ok=True)
    venv = make_vec_env(num_envs, seed, max_episode_steps, env_kwargs)
    hp = dict(HYPER[algo], **(hyper or {}))
    cls = PPO if algo == "ppo" else SAC
    model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **hp)
    model.set_logger(configure(str(folder), ["csv"]))
    callbacks = [_tqdm_callback(steps, algo.upper(), not progress)]
    if checkpoint_every > 0:
        callbacks.append(CheckpointCallback(save_freq=max(1, checkpoint_every // num_envs),
                                            save_path=str(folder / "checkpoints"), name_prefix=algo))
    wall0, cpu0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=steps, callback=CallbackList(callbacks))
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    model.save(folder / "model.zip")
    ep_returns = [e["r"] for e in model.ep_info_buffer] if model.ep_info_buffer else []
    meta = {
        "algo": algo,
        "env_id": "HexCPG-v0",
        "env_kwargs": env_kwargs or default_env_kwargs(),
        "max_episode_steps": max_episode_steps,
        "num_envs": num_envs,
        "seed": seed,
        "env_steps_requested": steps,
        "env_steps": int(model.num_timesteps),
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "cpu_count": os.cpu_count(),
        "hyperparameters": hp,
        "policy_net": str(model.policy.net_arch if hasattr(model.policy, "net_arch") else ""),
        "mean_return_last_episodes": float(sum(ep_returns) / len(ep_returns)) if ep_returns else None,
        "episodes_in_mean": len(ep_returns),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "model": str(folder / "model.zip"),
    }
    (folder / "model.json").write_text(json.dumps(meta, indent=2) + "\n")
    venv.close()
    return meta


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algos", default="ppo,sac", help="comma-separated subset of ppo,sac (default both)")
    ap.add_argument("--ppo-steps", type=_positive_int("--ppo-steps"), default=DEFAULT_STEPS["ppo"])
    ap.add_argument("--sac-steps", type=_positive_int("--sac-steps"), default=DEFAULT_STEPS["sac"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envs", type=_positive_int("--envs"), default=2, help="episodes stepped together (default 2)")
    ap.add_argument("--max-episode-steps", type=_positive_int("--max-episode-steps"), default=200)
    ap.add_argument("--checkpoint-every", type=int, default=10_000, help="env steps between checkpoints (0: none)")
    ap.add_argument("--out", default="results/rl")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    bad = [a for a in algos if a not in ALGOS]
    if bad or not algos:
        ap.error(f"--algos: unknown {bad}; allowed: {','.join(ALGOS)}")
    if args.checkpoint_every < 0:
        ap.error("--checkpoint-every must be >= 0")
    total_wall = 0.0
    for algo in algos:
        steps = args.ppo_steps if algo == "ppo" else args.sac_steps
        meta = train(algo, steps, seed=args.seed, out=args.out, num_envs=args.envs,
                     max_episode_steps=args.max_episode_steps, checkpoint_every=args.checkpoint_every,
                     progress=not args.no_progress)
        total_wall += meta["wall_seconds"]
        print(f"{algo}: {meta['env_steps']} env steps in {meta['wall_seconds']:.1f} s wall, "
              f"{meta['cpu_seconds']:.1f} s CPU ({meta['env_steps'] / meta['wall_seconds']:.0f} steps/s); "
              f"mean return of the last {meta['episodes_in_mean']} episodes: {meta['mean_return_last_episodes']}; "
              f"-> {meta['model']}", flush=True)
    print(f"total training wall time: {total_wall:.1f} s")


if __name__ == "__main__":
    main()
