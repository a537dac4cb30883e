#!/usr/bin/env python3
"""PPO on ``HexCPG-v0`` with Ray's RLlib (``scripts/train_rl.py --engine rllib`` runs this):
RLlib's own env runners (``--env-runners``, one process each) sample episodes in parallel, on a
local Ray or on a cluster (``--address``), and a learner updates the policy.

Needs the ``hexcpg[rllib]`` extra (``pip install -e ".[rllib]"``): RLlib pins its own Gymnasium
version, which the package supports. The environment is ``train_rl.py``'s (random paths and
terrains, the evaluation's dynamics, 200 steps per episode at most); the hyper-parameters are
``train_rl.HYPER["ppo"]`` (rl-zoo's MuJoCo defaults) in RLlib's names, with RLlib's
``MeanStdFilter`` for the observation normalisation. Each ``--iterations`` iteration samples
``n_steps x --envs`` env steps (at least one per env runner).

Outputs under ``--out`` (default ``results/rl``) in ``rllib-ppo-seed<seed>/``: ``checkpoint/``
(RLlib's, after every iteration; a rerun resumes from it) and ``model.json``: iterations, env
steps, wall seconds, env steps per wall second of the sampling iterations, and the CPU seconds of
the driver and of the local Ray processes it started (measured after ``ray.shutdown()``, when
they have exited: ``getrusage(RUSAGE_CHILDREN)``; absent on a cluster).

    .venv/bin/python scripts/train_rl.py --engine rllib --env-runners 2 --iterations 5
"""

from __future__ import annotations

import json
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ENV_NAME = "hexcpg-train"


def make_env(env_config: dict):
    """The training env inside an env runner (imports hexcpg there, which registers HexCPG-v0)."""
    import gymnasium

    import hexcpg  # noqa: F401

    return gymnasium.make("HexCPG-v0", max_episode_steps=int(env_config["max_episode_steps"]),
                          **env_config["env_kwargs"])


def _find(d, key):
    """The first value of ``key`` in a nested result dict."""
    if isinstance(d, dict):
        if key in d and not isinstance(d[key], dict):
            return d[key]
        for v in d.values():
            got = _find(v, key)
            if got is not None:
                return got
    return None


def ppo_config(env_runners: int, envs: int, seed: int, max_episode_steps: int, env_kwargs: dict):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.connectors.env_to_module import MeanStdFilter

    import train_rl

    hp = train_rl.HYPER["ppo"]
    batch = max(hp["n_steps"] * envs, env_runners)
    return (PPOConfig()
            .environment(ENV_NAME, env_config={"max_episode_steps": max_episode_steps, "env_kwargs": env_kwargs})
            .env_runners(num_env_runners=env_runners, num_envs_per_env_runner=1,
                         env_to_module_connector=lambda env, spaces=None, device=None: MeanStdFilter())
            .training(train_batch_size_per_learner=batch, minibatch_size=hp["batch_size"], num_epochs=hp["n_epochs"],
                      lr=hp["learning_rate"], gamma=hp["gamma"], lambda_=hp["gae_lambda"], clip_param=hp["clip_range"],
                      vf_loss_coeff=hp["vf_coef"], entropy_coeff=hp["ent_coef"], grad_clip=hp["max_grad_norm"])
            .debugging(seed=seed))


def train(*, iterations: int, env_runners: int = 1, envs: int = 2, seed: int = 0, out: str | Path = "results/rl",
          address: str | None = None, max_episode_steps: int = 200, env_kwargs: dict | None = None,
          batch: int | None = None, progress: bool = True) -> dict:
    """Trains RLlib's PPO for ``iterations`` iterations (resuming from the run's checkpoint);
    returns the metadata written to ``model.json``."""
    import ray
    from ray.tune.registry import register_env

    import train_rl

    env_kwargs = env_kwargs or train_rl.default_env_kwargs()
    folder = Path(out) / f"rllib-ppo-seed{seed}"
    folder.mkdir(parents=True, exist_ok=True)
    ckpt = folder / "checkpoint"
    done_path = folder / "progress.json"
    previous = json.loads(done_path.read_text()) if done_path.is_file() else {"iterations": 0, "env_steps": 0,
                                                                                 "wall_seconds": 0.0, "log": []}
    cpu0 = resource.getrusage(resource.RUSAGE_SELF)
    kids0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    ray.init(address=address, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True,
             runtime_env={"env_vars": {"PYTHONPATH": ":".join(sys.path)}} if address is None else None)
    try:
        register_env(ENV_NAME, make_env)
        cfg = ppo_config(env_runners, envs, seed, max_episode_steps, env_kwargs)
        if batch is not None:
            cfg = cfg.training(train_batch_size_per_learner=batch, minibatch_size=min(batch, 64))
        if ckpt.is_dir() and previous["iterations"] > 0:
            from ray.rllib.algorithms.algorithm import Algorithm

            algo = Algorithm.from_checkpoint(str(ckpt.resolve()))
            print(f"rllib: resuming after {previous['iterations']} iterations", file=sys.stderr)
        else:
            algo = cfg.build_algo()
        log = list(previous["log"])
        for i in range(previous["iterations"], iterations):
            ti = time.perf_counter()
            res = algo.train()
            dt = time.perf_counter() - ti
            steps = int(_find(res, "num_env_steps_sampled_lifetime") or 0)
            sampled = steps - (log[-1]["env_steps"] if log else 0)
            log.append({"iteration": i + 1, "env_steps": steps, "wall_seconds": dt,
                        "env_steps_per_s": sampled / dt if dt > 0 else None,
                        "episode_return_mean": _find(res, "episode_return_mean")})
            if progress:
                print(f"rllib iteration {i + 1}/{iterations}: {steps} env steps, {sampled / dt:.0f} steps/s, "
                      f"return {log[-1]['episode_return_mean']}", file=sys.stderr)
            algo.save_to_path(str(ckpt.resolve()))
            done_path.write_text(json.dumps({"iterations": i + 1, "env_steps": steps,
                                             "wall_seconds": previous["wall_seconds"] + time.perf_counter() - t0,
                                             "log": log}) + "\n")
        algo.stop()
    finally:
        ray.shutdown()
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_SELF)
    kids1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = lambda a, b: (b.ru_utime - a.ru_utime) + (b.ru_stime - a.ru_stime)  # noqa: E731
    # Iterations after the first (which includes starting the env runners) give the rate.
    rates = [e["env_steps_per_s"] for e in log[1:] if e["env_steps_per_s"]] or \
            [e["env_steps_per_s"] for e in log if e["env_steps_per_s"]]
    import ray as _ray

    meta = {"algo": "ppo", "engine": "rllib", "ray": _ray.__version__, "env_id": "HexCPG-v0",
            "env_kwargs": env_kwargs, "max_episode_steps": max_episode_steps, "seed": seed,
            "env_runners": env_runners, "address": address, "iterations": len(log),
            "env_steps": log[-1]["env_steps"] if log else 0, "wall_seconds": previous["wall_seconds"] + wall,
            "env_steps_per_s": sum(rates) / len(rates) if rates else None,
            "cpu_seconds_driver": cpu(cpu0, cpu1),
            "cpu_seconds_ray_processes": None if address else cpu(kids0, kids1),
            "log": log, "checkpoint": str(ckpt)}
    (folder / "model.json").write_text(json.dumps(meta, indent=2) + "\n")
    return meta


def main_from(args) -> None:
    """``train_rl.py --engine rllib``: its parsed arguments."""
    if args.cpu_seconds is not None:
        raise SystemExit("error: --cpu-seconds: the rllib engine runs --iterations (its env runners are other "
                         "processes; their CPU seconds are measured after the run, not budgeted)")
    if args.algos not in ("ppo", "ppo,sac"):
        raise SystemExit("error: --algos: the rllib engine trains ppo only")
    if args.env_runners < 0 or args.env_runners > 256:
        raise SystemExit(f"error: --env-runners must be in [0, 256], got {args.env_runners}")
    iterations = args.iterations if args.iterations is not None else 10
    if iterations < 1:
        raise SystemExit(f"error: --iterations must be >= 1, got {iterations}")
    meta = train(iterations=iterations, env_runners=args.env_runners, envs=args.envs, seed=args.seed, out=args.out,
                 address=args.address, max_episode_steps=args.max_episode_steps, progress=not args.no_progress)
    print(f"rllib ppo seed {args.seed}: {meta['iterations']} iterations, {meta['env_steps']} env steps in "
          f"{meta['wall_seconds']:.1f} s wall ({meta['env_steps_per_s'] or 0:.0f} env steps/s with "
          f"{meta['env_runners']} env runners)", flush=True)
