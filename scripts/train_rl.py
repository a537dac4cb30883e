#!/usr/bin/env python3
"""Trains the reinforcement-learning baselines of the benchmark: PPO and SAC (stable-baselines3),
or PPO on RLlib (``--engine rllib``), to a budget of env steps or of CPU seconds, with
checkpoints it resumes from.

Environment: ``HexCPG-v0`` with ``task="path"``, a new random path (``path="random"``) and a new
random terrain (``terrain="random"``: flat, Poisson boxes of a GA height, or the rising course)
every episode, the standard robot, 200 control periods (100 s) per episode at most, and the
evaluation episodes' dynamics (``hexcpg.benchmarking.evaluation_dynamics()``: the parameter
ramp and the random CPG start phase of ``hexcpg evaluate``). Observation and action spaces are
the env's own: the 29 observations (curvature command, roughness E, robot model M, attitude,
velocities, path errors, look-ahead point, CPG phases) and the 18 CPG parameters in ``[-1, 1]``,
the same inputs and outputs the PGM controller has. ``--envs`` episodes run together in Rust
through ``hexcpg.sb3.HexCPGSB3VecEnv`` (wrapped in ``VecMonitor``).

Hyper-parameters (``HYPER``) are rl-baselines3-zoo's for the MuJoCo locomotion tasks, not tuned
here: PPO's ``mujoco-defaults`` (``Ant-v4``: SB3's PPO defaults with observations and rewards
normalised by ``VecNormalize``) and SAC's (``HalfCheetah-v3``: SB3's SAC defaults with
``learning_starts=10000``).

Budget: ``--steps N`` env steps, or ``--cpu-seconds S`` of this process's CPU time (every thread:
the Rust simulation's and torch's), or ``--cpu-seconds pgm``: the PGM pipeline's CPU seconds
(GA + validation + training, from ``docs/data/ga_report.json``, ``docs/data/validate_report.json`` and
``docs/data/pgm_train_report.json``), the equal-compute budget of the benchmark. Outputs under
``--out`` (default ``results/rl``), in ``<algo>-seed<seed>/``:

- ``checkpoints/step<N>.zip`` (+ ``.vecnormalize.pkl`` for PPO, ``.json``: env steps, CPU and wall
  seconds so far) every ``--checkpoint-cpu`` CPU seconds, and the SAC replay buffer of the
  latest one (``replay_buffer.pkl``, not meant for git);
- ``model.zip`` (+ ``model.vecnormalize.pkl``) and ``model.json`` (env steps, wall and CPU
  seconds, hyper-parameters, versions) when the budget is reached;
- ``progress.csv``, SB3's CSV log.

Run again with the same arguments and it resumes from the latest checkpoint (its CPU seconds
count towards the budget); a finished run is left alone. A tqdm bar shows the CPU budget (or the
env steps). Same seed and budget, same model for a run that was never interrupted (torch on
one thread); a resumed run reseeds its envs, so its later episodes differ.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ALGOS = ("ppo", "sac")
DEFAULT_STEPS = {"ppo": 50_000, "sac": 12_000}
ENV_KWARGS = dict(task="path", path="random", terrain="random", robot="standard")

#: rl-baselines3-zoo's hyper-parameters for MuJoCo locomotion (``hyperparams/ppo.yml``
#: ``mujoco-defaults``, ``hyperparams/sac.yml`` ``mujoco-defaults``): SB3's defaults, plus
#: ``normalize: true`` for PPO and ``learning_starts: 10000`` for SAC.
HYPER = {
    "ppo": dict(n_steps=2048, batch_size=64, n_epochs=10, learning_rate=3e-4, gamma=0.99, gae_lambda=0.95,
                clip_range=0.2, ent_coef=0.0, vf_coef=0.5, max_grad_norm=0.5),
    "sac": dict(learning_rate=3e-4, buffer_size=1_000_000, learning_starts=10_000, batch_size=256, tau=0.005,
                gamma=0.99, train_freq=1, gradient_steps=1),
}
#: Whether the zoo normalises observations and rewards (``VecNormalize``) for the algorithm.
NORMALIZE = {"ppo": True, "sac": False}


def default_env_kwargs() -> dict:
    """``ENV_KWARGS`` plus the evaluation episodes' dynamics (``policy/src/eval/``: the
    parameter ramp, a seeded random CPG start phase), so the policies train on what they are
    tested on."""
    from hexcpg.benchmarking import evaluation_dynamics

    return dict(ENV_KWARGS, config=evaluation_dynamics())


def pipeline_cpu_seconds(docs: Path = ROOT / "docs" / "data") -> dict:
    """The PGM pipeline's CPU seconds from its reports: GA (``ga_report.json``), validation
    (``validate_report.json``) and training (``pgm_train_report.json``); ``total`` is their sum."""
    parts = {}
    for key, name in (("ga", "ga_report.json"), ("validate", "validate_report.json"),
                      ("train", "pgm_train_report.json")):
        path = docs / name
        try:
            rep = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise SystemExit(f"error: --cpu-seconds pgm needs {path}: {e}") from None
        if not isinstance(rep.get("cpu_seconds"), (int, float)):
            raise SystemExit(f"error: --cpu-seconds pgm: {path} has no cpu_seconds")
        parts[key] = float(rep["cpu_seconds"])
    return dict(parts, total=sum(parts.values()))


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


def _cpu_budget(text):
    if text == "pgm":
        return text
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--cpu-seconds must be a number or 'pgm', got {text!r}") from None
    if not 0 < v <= 1e7:
        raise argparse.ArgumentTypeError(f"--cpu-seconds must be in (0, 1e7], got {v}")
    return v


def make_vec_env(num_envs: int, seed: int, max_episode_steps: int, env_kwargs: dict | None = None):
    from stable_baselines3.common.vec_env import VecMonitor

    from hexcpg.sb3 import HexCPGSB3VecEnv

    venv = HexCPGSB3VecEnv(num_envs, max_episode_steps=max_episode_steps, **(env_kwargs or default_env_kwargs()))
    venv.seed(seed)
    return VecMonitor(venv)


def run_folder(out: str | Path, algo: str, seed: int) -> Path:
    return Path(out) / f"{algo}-seed{seed}"


def checkpoints(folder: Path) -> list[dict]:
    """Every checkpoint record of a run (``checkpoints/step<N>.json``), by env steps."""
    recs = [json.loads(p.read_text()) for p in (folder / "checkpoints").glob("step*.json")
            if p.name.count(".") == 1]
    return sorted(recs, key=lambda r: r["env_steps"])


def latest_checkpoint(folder: Path) -> dict | None:
    """The newest checkpoint's record, or None."""
    recs = checkpoints(folder)
    return recs[-1] if recs else None


def _budget_callback(*, cpu_budget, step_budget, cpu_offset, wall_offset, checkpoint_cpu, checkpoint_steps, save,
                     bar):
    from stable_baselines3.common.callbacks import BaseCallback

    class Budget(BaseCallback):
        """Stops at the budget, saves a checkpoint every ``checkpoint_cpu`` CPU seconds (or
        ``checkpoint_steps`` env steps), and moves the tqdm bar."""

        def _on_training_start(self):
            self.cpu0, self.wall0 = time.process_time(), time.perf_counter()
            self.next_ckpt = cpu_offset + checkpoint_cpu
            self.next_step = self.model.num_timesteps + checkpoint_steps

        def used(self):
            return (cpu_offset + time.process_time() - self.cpu0, wall_offset + time.perf_counter() - self.wall0)

        def _on_step(self):
            cpu, wall = self.used()
            steps = self.model.num_timesteps
            bar.update((cpu if cpu_budget else steps) - bar.n)
            if cpu >= self.next_ckpt or steps >= self.next_step:
                save(self.model, cpu, wall)
                self.next_ckpt = cpu + checkpoint_cpu
                self.next_step = steps + checkpoint_steps
            if cpu_budget is not None and cpu >= cpu_budget:
                return False
            return step_budget is None or steps < step_budget

    return Budget()


def train(algo: str, steps: int | None = None, seed: int = 0, out: str | Path = "results/rl", num_envs: int = 2,
          max_episode_steps: int = 200, checkpoint_every: int = 0, progress: bool = True,
          env_kwargs: dict | None = None, hyper: dict | None = None, cpu_seconds: float | None = None,
          checkpoint_cpu: float | None = None) -> dict:
    """Trains ``algo`` (SB3) to ``steps`` env steps or ``cpu_seconds`` CPU seconds, resuming from
    the run folder's latest checkpoint; returns the metadata written to ``model.json``.
    ``checkpoint_every`` is the interval in env steps of checkpoints
    with a step budget; ``checkpoint_cpu`` defaults to a twelfth of the CPU budget."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    if steps is None and cpu_seconds is None:
        raise ValueError("give steps or cpu_seconds")
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecNormalize
    from tqdm import tqdm

    torch.set_num_threads(1)  # small MLPs: one thread is fastest and leaves the cores to the env
    folder = run_folder(out, algo, seed)
    done = folder / "model.json"
    if done.is_file():
        meta = json.loads(done.read_text())
        if meta.get("cpu_budget") == cpu_seconds and meta.get("env_steps_requested") == steps:
            return meta
    (folder / "checkpoints").mkdir(parents=True, exist_ok=True)
    env_kwargs = env_kwargs or default_env_kwargs()
    hp = dict(HYPER[algo], **(hyper or {}))
    cls = PPO if algo == "ppo" else SAC
    last = latest_checkpoint(folder)
    resumes = 0 if last is None else last["resumes"] + 1
    venv = make_vec_env(num_envs, seed + 1000 * resumes, max_episode_steps, env_kwargs)
    if NORMALIZE[algo]:
        if last is not None:
            venv = VecNormalize.load(str(folder / "checkpoints" / f"step{last['env_steps']}.vecnormalize.pkl"), venv)
        else:
            venv = VecNormalize(venv, gamma=hp["gamma"])
    if last is None:
        model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **hp)
        cpu_offset = wall_offset = 0.0
    else:
        model = cls.load(folder / "checkpoints" / f"step{last['env_steps']}.zip", env=venv, device="cpu")
        rb = folder / "checkpoints" / "replay_buffer.pkl"
        if algo == "sac" and rb.is_file():
            model.load_replay_buffer(str(rb))
        cpu_offset, wall_offset = last["cpu_seconds"], last["wall_seconds"]
        print(f"{algo} seed {seed}: resuming at {last['env_steps']} env steps, {cpu_offset:.0f} CPU s",
              file=sys.stderr)
    model.set_logger(configure(str(folder), ["csv"]))

    def save(m, cpu, wall, name=None):
        n = int(m.num_timesteps)
        stem = folder / "checkpoints" / f"step{n}" if name is None else folder / name
        m.save(str(stem) + ".zip")
        if NORMALIZE[algo]:
            m.get_vec_normalize_env().save(str(stem) + ".vecnormalize.pkl")
        if name is None:
            if algo == "sac":
                m.save_replay_buffer(str(folder / "checkpoints" / "replay_buffer.pkl"))
            rec = {"env_steps": n, "cpu_seconds": cpu, "wall_seconds": wall, "resumes": resumes,
                   "model": str(stem) + ".zip"}
            (folder / "checkpoints" / f"step{n}.json").write_text(json.dumps(rec) + "\n")

    checkpoint_steps = float("inf")
    if checkpoint_cpu is None:
        checkpoint_cpu = cpu_seconds / 12 if cpu_seconds is not None else float("inf")
        if cpu_seconds is None and checkpoint_every > 0:
            checkpoint_steps = checkpoint_every
    bar = tqdm(total=cpu_seconds if cpu_seconds else steps, initial=cpu_offset if cpu_seconds else model.num_timesteps,
               desc=f"{algo.upper()} seed {seed}", unit="CPU s" if cpu_seconds else "step", disable=not progress,
               file=sys.stderr)
    cb = _budget_callback(cpu_budget=cpu_seconds, step_budget=steps, cpu_offset=cpu_offset, wall_offset=wall_offset,
                          checkpoint_cpu=checkpoint_cpu if checkpoint_cpu > 0 else float("inf"),
                          checkpoint_steps=checkpoint_steps, save=save, bar=bar)
    model.learn(total_timesteps=10**12 if cpu_seconds else steps, callback=cb, reset_num_timesteps=last is None,
                progress_bar=False)
    bar.close()
    cpu, wall = cb.used()
    save(model, cpu, wall)
    save(model, cpu, wall, name="model")
    ep_returns = [e["r"] for e in model.ep_info_buffer] if model.ep_info_buffer else []
    meta = {
        "algo": algo,
        "engine": "sb3",
        "env_id": "HexCPG-v0",
        "env_kwargs": env_kwargs,
        "max_episode_steps": max_episode_steps,
        "num_envs": num_envs,
        "seed": seed,
        "env_steps_requested": steps,
        "cpu_budget": cpu_seconds,
        "env_steps": int(model.num_timesteps),
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "resumes": resumes,
        "cpu_count": os.cpu_count(),
        "hyperparameters": hp,
        "normalize": NORMALIZE[algo],
        "policy_net": str(model.policy.net_arch if hasattr(model.policy, "net_arch") else ""),
        "mean_return_last_episodes": float(sum(ep_returns) / len(ep_returns)) if ep_returns else None,
        "episodes_in_mean": len(ep_returns),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "model": str(folder / "model.zip"),
    }
    done.write_text(json.dumps(meta, indent=2) + "\n")
    venv.close()
    return meta


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", default="sb3", choices=("sb3", "rllib"),
                    help="sb3 (PPO and SAC, default) or rllib (PPO on Ray's RLlib, scripts/rllib_train.py)")
    ap.add_argument("--algos", default="ppo,sac", help="comma-separated subset of ppo,sac (default both)")
    ap.add_argument("--ppo-steps", type=_positive_int("--ppo-steps"), default=DEFAULT_STEPS["ppo"])
    ap.add_argument("--sac-steps", type=_positive_int("--sac-steps"), default=DEFAULT_STEPS["sac"])
    ap.add_argument("--cpu-seconds", type=_cpu_budget, default=None,
                    help="CPU-second budget per run instead of env steps; 'pgm' = the PGM pipeline's")
    ap.add_argument("--fraction", type=float, default=1.0,
                    help="share of --cpu-seconds to spend, in (0, 1] (a quarter-budget seed: 0.25)")
    ap.add_argument("--checkpoint-cpu", type=float, default=None,
                    help="CPU seconds between checkpoints (default: a twelfth of the CPU budget)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", default=None, help="several seeds, comma-separated (instead of --seed)")
    ap.add_argument("--envs", type=_positive_int("--envs"), default=2, help="episodes stepped together (default 2)")
    ap.add_argument("--max-episode-steps", type=_positive_int("--max-episode-steps"), default=200)
    ap.add_argument("--checkpoint-every", type=int, default=10_000, help="env steps between checkpoints with a "
                    "step budget (0: none)")
    ap.add_argument("--out", default="results/rl")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--address", default=None, help="rllib: a Ray cluster's address (default: a local Ray)")
    ap.add_argument("--env-runners", type=int, default=1, help="rllib: env runners (default 1)")
    ap.add_argument("--iterations", type=int, default=None, help="rllib: training iterations instead of a budget")
    args = ap.parse_args(argv)
    if args.engine == "rllib":
        import rllib_train

        return rllib_train.main_from(args)
    algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    bad = [a for a in algos if a not in ALGOS]
    if bad or not algos:
        ap.error(f"--algos: unknown {bad}; allowed: {','.join(ALGOS)}")
    if args.checkpoint_every < 0:
        ap.error("--checkpoint-every must be >= 0")
    if not 0 < args.fraction <= 1:
        ap.error(f"--fraction must be in (0, 1], got {args.fraction}")
    try:
        seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else [args.seed]
    except ValueError:
        ap.error(f"--seeds must be integers, got {args.seeds!r}")
    budget = args.cpu_seconds
    if budget == "pgm":
        cost = pipeline_cpu_seconds()
        budget = cost["total"]
        print(f"the PGM pipeline's CPU seconds: {cost}", file=sys.stderr)
    if budget is not None:
        budget *= args.fraction
    total_wall = 0.0
    for seed in seeds:
        for algo in algos:
            steps = None if budget is not None else (args.ppo_steps if algo == "ppo" else args.sac_steps)
            meta = train(algo, steps, seed=seed, out=args.out, num_envs=args.envs,
                         max_episode_steps=args.max_episode_steps, checkpoint_every=args.checkpoint_every,
                         progress=not args.no_progress, cpu_seconds=budget, checkpoint_cpu=args.checkpoint_cpu)
            total_wall += meta["wall_seconds"]
            print(f"{algo} seed {seed}: {meta['env_steps']} env steps in {meta['wall_seconds']:.1f} s wall, "
                  f"{meta['cpu_seconds']:.1f} s CPU ({meta['env_steps'] / max(meta['wall_seconds'], 1e-9):.0f} "
                  f"steps/s); mean return of the last {meta['episodes_in_mean']} episodes: "
                  f"{meta['mean_return_last_episodes']}; -> {meta['model']}", flush=True)
    print(f"total training wall time: {total_wall:.1f} s")


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "scripts"))
    main()
