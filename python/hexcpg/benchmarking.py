"""Running policies over fixed sets of episodes in the native batch, for the benchmark scripts.

- ``load_policy(spec)``: ``"pgm"`` (the shipped PGM, ``hexcpg.PGMPolicy.default()``),
  ``"pgm:MODEL.json"``, ``"tripod"`` (the fixed tripod steered by Pure Pursuit),
  ``"tuned-tripod"`` (the same law with the base gait of the shipped
  ``policy/data/tuned_tripod.json``) or ``"tuned-tripod:FILE.json"`` (of a ``hexcpg tune-tripod``
  file), ``"oracle:DATASET.json"`` (the GA-dataset lookup), ``"sb3:MODEL.zip"`` (any
  stable-baselines3 model; the algorithm is read from the file) and ``"mblind:SPEC"`` (policy SPEC
  shown the standard robot's model features ``M``: the "ignores M" ablation). ``pgm``,
  ``tripod``, ``tuned-tripod`` and ``oracle`` are the Rust controllers of ``hexcpg evaluate``
  (``policy/src/control/``) behind ``hexcpg._core``. Every policy has stable-baselines3's ``predict(obs, state=None,
  episode_start=None, deterministic=True) -> (actions, state)`` over a batch of observations.
- ``EpisodeSpec``: one episode (seed, full JSON config, step limit): what ``HexCPGEnv`` builds
  at a reset, or a row of ``hexcpg._core.evaluation_episodes``.
- ``run_episodes(policy, specs)``: all episodes together in one ``_core.MeteredBatch`` (Rust
  threads, GIL released), the policy called once per control period on the live episodes;
  returns one ``EpisodeResult`` per spec, in order. Same specs, same results.

Metrics per episode, measured in Rust by the evaluation's own meter (``policy/src/eval/metrics.rs``,
the one ``hexcpg evaluate`` uses): ``success`` (reached the path's end), ``fell``, ``steps``,
``sim_time``, ``time_to_goal`` (simulated seconds, ``None`` unless successful),
``mean_cross_track`` (the distance from the body to the nearest point of the path sampled at
1 Hz of simulated time, a run that ends before its first sample using its final distance),
``return`` (sum of rewards); and ``policy_seconds`` (wall time in ``predict``, shared equally by
the episodes of each call).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from typing import Any, Protocol

import numpy as np

from . import _core
from .env import observation_batch

POLICY_KINDS = ("pgm", "pgm:MODEL.json", "tripod", "tuned-tripod", "tuned-tripod:FILE.json", "oracle:DATASET.json",
                "sb3:MODEL.zip")


def evaluation_dynamics() -> dict:
    """The dynamics of ``hexcpg evaluate``'s episodes (``evaluate::evaluation_config``): the
    parameter ramp and the random CPG start phase, as ``EpisodeConfig`` keys."""
    cfg = json.loads(_core.evaluation_episodes(0, [1], ["flat"], 1)[0]["config_json"])
    return {k: cfg[k] for k in ("param_ramp_seconds", "random_start_phase")}


class Policy(Protocol):
    def predict(self, observation, state=None, episode_start=None, deterministic=True) -> tuple[np.ndarray, Any]: ...


@dataclasses.dataclass
class EpisodeSpec:
    episode_seed: int
    config_json: str
    max_steps: int
    meta: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class EpisodeResult:
    success: bool
    fell: bool
    steps: int
    sim_time: float
    time_to_goal: float | None
    mean_cross_track: float
    ret: float
    policy_seconds: float
    meta: dict

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["return"] = d.pop("ret")
        meta = d.pop("meta")
        return {**meta, **d}


# -- policies -------------------------------------------------------------------------------
class TripodPurePursuit:
    """The Rust ``TripodController`` (``policy/src/control/``): the fixed tripod gait
    steered by Pure Pursuit's curvature command ``B`` through ``a1 = a0 (1 + g B)``,
    ``a2 = a0 (1 - g B)`` with ``g = _core.TRIPOD_STEERING_GAIN``, computed in Rust
    (``_core.TripodCore``) for the whole batch. ``controller="tuned-tripod"``: the same law with
    the base gait ``a0, b, h`` of a ``hexcpg tune-tripod`` file (``tuned_tripod_path``; ``None``:
    the embedded ``policy/data/tuned_tripod.json``); ``gait`` is the base gait in use."""

    def __init__(self, controller: str = "tripod", tuned_tripod_path: str | None = None):
        text = None
        if tuned_tripod_path is not None:
            try:
                with open(tuned_tripod_path, encoding="utf-8") as f:
                    text = f.read()
            except OSError as e:
                raise ValueError(f"tuned-tripod:{tuned_tripod_path}: cannot read the file ({e})") from None
        try:
            self._core = _core.TripodCore(controller, text)
        except ValueError as e:
            where = f"tuned-tripod:{tuned_tripod_path}" if tuned_tripod_path else controller
            raise ValueError(f"{where}: {e}") from None
        self.gait = self._core.gait

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs, single = observation_batch(observation)
        acts = self._core.act(obs)
        return (acts[0] if single else acts), state


class SB3Policy:
    """A saved stable-baselines3 model; ``algo`` (PPO, SAC, A2C, TD3) is told from the zip."""

    def __init__(self, path: str):
        import stable_baselines3 as sb3
        import torch
        from stable_baselines3.common.save_util import load_from_zip_file

        # One torch thread, as in training: a small MLP is fastest on one, and intra-op threads
        # competing with the simulator's (or other jobs') threads made SAC's 256x256 network
        # 10-40x slower per call on this 2-core machine.
        torch.set_num_threads(1)

        data, _, _ = load_from_zip_file(path, device="cpu", load_data=True)
        if data is None or "policy_class" not in data:
            raise ValueError(f"sb3:{path}: not a stable-baselines3 model file")
        # The zip does not name the algorithm; its saved hyper-parameters tell them apart.
        if "target_entropy" in data:
            algo = "sac"
        elif "policy_delay" in data:
            algo = "td3"
        elif "n_epochs" in data:
            algo = "ppo"
        elif "n_steps" in data:
            algo = "a2c"
        else:
            raise ValueError(f"sb3:{path}: cannot tell the algorithm of policy class {data['policy_class']!r}")
        classes = {"ppo": sb3.PPO, "sac": sb3.SAC, "a2c": sb3.A2C, "td3": sb3.TD3}
        self.algo = algo
        self.model = classes[algo].load(path, device="cpu")
        self.path = path
        # Observation normalisation of training (SB3's VecNormalize, saved beside the model as
        # ``<model>.vecnormalize.pkl`` by scripts/train_rl.py): applied before the network.
        self.normalizer = None
        stats = path[:-4] + ".vecnormalize.pkl" if path.endswith(".zip") else None
        if stats is not None and os.path.isfile(stats):
            import pickle

            with open(stats, "rb") as f:
                self.normalizer = pickle.load(f)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = observation if self.normalizer is None else self.normalizer.normalize_obs(np.asarray(observation))
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


class OracleLookup:
    """The Rust ``OracleController`` (``policy/src/control/``) over a GA dataset file: the
    fittest record of the GA run of the record nearest to ``(E, B)`` for the robot's ``M``; its
    18 CPG parameters are the action (``_core.OracleCore``, the whole batch in Rust)."""

    def __init__(self, dataset_path: str):
        try:
            with open(dataset_path, encoding="utf-8") as f:
                text = f.read()
            self._core = _core.OracleCore(text)
        except (OSError, ValueError) as e:
            raise ValueError(f"oracle:{dataset_path}: not a readable GA dataset ({e})") from None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs, single = observation_batch(observation)
        acts = self._core.act(obs)
        return (acts[0] if single else acts), state


class StandardModelView:
    """Wraps a policy so that it sees the standard robot's model features ``M`` (observation
    entries ``_core.OBS_MODEL`` set to ``_core.robot_features("standard")``) whatever the robot:
    the ablation "the policy ignores ``M``" for the robot-model axis (spec prefix ``mblind:``)."""

    STANDARD_M = np.array(_core.robot_features("standard"), dtype=np.float32)

    def __init__(self, inner: Policy):
        self.inner = inner

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.array(observation, dtype=np.float32, copy=True)
        obs[..., slice(*_core.OBS_MODEL)] = self.STANDARD_M
        return self.inner.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def load_policy(spec: str) -> Policy:
    """A policy from a spec string (see the module doc); ``ValueError`` names a bad spec."""
    if not isinstance(spec, str) or not spec:
        raise TypeError(f"policy spec must be a non-empty string, one of {POLICY_KINDS}; got {spec!r}")
    if spec.startswith("mblind:"):
        return StandardModelView(load_policy(spec[len("mblind:"):]))
    kind, _, arg = spec.partition(":")
    if kind == "tripod" and not arg:
        return TripodPurePursuit()
    if kind == "tuned-tripod":
        return TripodPurePursuit("tuned-tripod", arg or None)
    if kind == "pgm":
        try:
            from . import PGMPolicy  # type: ignore[attr-defined]
        except ImportError:
            raise ValueError("policy 'pgm': hexcpg.PGMPolicy is not available in this build") from None
        return PGMPolicy.default() if not arg else PGMPolicy(arg)
    if kind == "oracle" and arg:
        return OracleLookup(arg)
    if kind == "sb3" and arg:
        if not os.path.isfile(arg):
            raise ValueError(f"policy {spec!r}: no such model file {arg!r}")
        return SB3Policy(arg)
    raise ValueError(f"unknown policy spec {spec!r}; allowed: {', '.join(POLICY_KINDS)}")


# -- episodes -------------------------------------------------------------------------------
def env_episode_specs(env_kwargs: dict, seeds: list[int], max_steps: int, meta: dict | None = None) -> list[EpisodeSpec]:
    """The episodes ``HexCPGEnv(**env_kwargs).reset(seed=s)`` starts, one per seed."""
    from gymnasium.utils import seeding

    from .env import HexCPGEnv

    env = HexCPGEnv(**env_kwargs)
    out = []
    for s in seeds:
        rng, _ = seeding.np_random(int(s))
        ep_seed, cfg = env._episode_spec(env._options(None), rng)
        out.append(EpisodeSpec(ep_seed, cfg, int(max_steps), dict(meta or {}, seed=int(s))))
    return out


def run_episodes(policy: Policy, specs: list[EpisodeSpec], threads: int = 0, progress=None) -> list[EpisodeResult]:
    """Runs every spec to its end (termination or ``max_steps``) with ``policy``; see the module doc."""
    if not specs:
        return []
    n = len(specs)
    batch = _core.MeteredBatch([int(s.episode_seed) for s in specs], [s.config_json for s in specs],
                               [int(s.max_steps) for s in specs], int(threads))
    obs, live = batch.observations(), batch.live()
    pol_s = np.zeros(n)
    state = None
    episode_start = np.ones(n, dtype=bool)
    while live.any():
        idx = np.flatnonzero(live)
        t0 = time.perf_counter()
        # The policy sees every episode (fixed batch shape, for recurrent states); ended
        # episodes keep their last observation and their actions are ignored.
        act, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        pol_s[idx] += (time.perf_counter() - t0) / len(idx)
        episode_start[:] = False
        obs, live = batch.step_actions(np.asarray(act, dtype=np.float64).reshape(n, 18))
        if progress is not None:
            progress(int(len(idx)))
    return [EpisodeResult(success=m["success"], fell=m["fell"], steps=m["steps"], sim_time=m["sim_time"],
                          time_to_goal=m["time_to_goal"], mean_cross_track=m["mean_cross_track"],
                          ret=m["return"], policy_seconds=float(pol_s[i]), meta=dict(s.meta))
            for i, (s, m) in enumerate(zip(specs, batch.results()))]


def policy_latency_ms(policy: Policy, obs: np.ndarray, repeats: int = 200, chunks: int = 3) -> float:
    """Wall milliseconds of one ``predict`` on one observation (online cost per step): the
    median of each of ``chunks`` runs of ``repeats // chunks`` calls, the fastest chunk (the
    machine is shared; a chunk that another process slowed down says nothing of the policy)."""
    o = np.asarray(obs, dtype=np.float32).reshape(1, -1)
    policy.predict(o, deterministic=True)
    meds = []
    for _ in range(max(1, int(chunks))):
        ts = []
        for _ in range(max(1, int(repeats) // max(1, int(chunks)))):
            t0 = time.perf_counter()
            policy.predict(o, deterministic=True)
            ts.append(time.perf_counter() - t0)
        meds.append(float(np.median(ts)))
    return min(meds) * 1e3
