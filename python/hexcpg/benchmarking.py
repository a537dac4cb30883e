"""Running policies over fixed sets of episodes in the native batch, for the benchmark scripts.

- ``load_policy(spec)``: ``"pgm"`` (the shipped PGM, ``hexcpg.PGMPolicy.default()``),
  ``"pgm:MODEL.json"``, ``"tripod"`` (the fixed tripod steered by Pure Pursuit),
  ``"oracle:DATASET.json"`` (the GA-dataset lookup), ``"sb3:MODEL.zip"`` and ``"mblind:SPEC"``
  (policy SPEC shown the standard robot's model features ``M``: the "ignores M" ablation) (any stable-baselines3 model; the algorithm is read from the file). Every
  policy has stable-baselines3's ``predict(obs, state=None, episode_start=None,
  deterministic=True) -> (actions, state)`` over a batch of observations.
- ``EpisodeSpec``: one episode (seed, full JSON config, step limit): what ``HexCPGEnv`` builds
  at a reset, or a row of ``hexcpg._core.evaluation_episodes``.
- ``run_episodes(policy, specs)``: all episodes together in one ``_core.BatchHandle`` (Rust
  threads, GIL released), the policy called once per control period on the live episodes;
  returns one ``EpisodeResult`` per spec, in order. Same specs, same results.

Metrics per episode: ``success`` (reached the path's end), ``fell``, ``steps``, ``sim_time``,
``time_to_goal`` (simulated seconds, ``None`` unless successful), ``mean_cross_track`` (the
distance from the body to the nearest point of the path, sampled at 1 Hz of simulated time:
every ``round(1 / control_period)`` control periods; a run that ends before its first sample
uses its final distance: the definition of ``hexcpg evaluate``, ``policy/src/evaluate.rs``),
``return`` (sum of rewards), ``policy_seconds`` (wall time in ``predict``, shared equally by
the episodes of each call).
"""

from __future__ import annotations

import dataclasses
import json
import time
from typing import Any, Protocol

import numpy as np

from . import _core

POLICY_KINDS = ("pgm", "pgm:MODEL.json", "tripod", "oracle:DATASET.json", "sb3:MODEL.zip")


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
    """The fixed tripod gait (``_core.gait_params("tripod")``: a0 = 0.08, b = 0.06, h = 0.20 m,
    k = pi) steered by Pure Pursuit: the curvature command ``B = obs[0]`` (1 m look-ahead) sets
    the right and left step lengths ``a1 = a0 (1 + g B)``, ``a2 = a0 (1 - g B)``, clipped to the
    range of ``a``, with gain ``g = 0.35 m``: the law and gain of the Rust ``TripodController``
    (``policy/src/controller.rs``, calibrated there by a turning test)."""

    def __init__(self, gain: float = 0.35):
        self.half_width = float(gain)
        self.base = np.asarray(_core.gait_params("tripod"), dtype=np.float64)
        lo, hi = np.array(_core.param_bounds()).T
        self.lo, self.hi = lo, hi

    def params(self, c: np.ndarray) -> np.ndarray:
        c = np.asarray(c, dtype=np.float64).reshape(-1, 1)
        p = np.repeat(self.base[None, :], len(c), axis=0)
        a = self.base[0]
        p[:, 0:3] = a * (1.0 + c * self.half_width)  # RF, RM, RH
        p[:, 3:6] = a * (1.0 - c * self.half_width)  # LH, LM, LF
        return np.clip(p, self.lo, self.hi)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = obs.reshape(-1, obs.shape[-1])
        acts = np.stack([_core.params_to_action(p) for p in self.params(obs[:, 0])]).astype(np.float32)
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

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.model.predict(observation, state=state, episode_start=episode_start,
                                  deterministic=deterministic)


class OracleLookup:
    """Python twin of the Rust ``OracleController`` (``policy/src/controller.rs``): the GA
    dataset's record nearest to ``(E, B)`` (each axis divided by the dataset's standard
    deviation) among the records whose model features equal the observation's ``M`` (all
    records when none match); then the fittest record of that record's GA run (same obstacle
    height, curvature, robot and mirror flag). Its 18 CPG parameters are the action."""

    def __init__(self, dataset_path: str):
        try:
            d = json.loads(open(dataset_path).read())
            recs = d["records"]
            self.e = np.array([r["roughness"] for r in recs], dtype=np.float64)
            self.c = np.array([r["curvature"] for r in recs], dtype=np.float64)
            self.m = np.array([r["model"] for r in recs], dtype=np.float64)
            self.cpg = np.array([r["cpg"] for r in recs], dtype=np.float64)
            self.fit = np.array([r["fitness"] for r in recs], dtype=np.float64)
            self.run_key = [(r["obstacle_height"], r["curvature"], r["robot"], r["mirrored"]) for r in recs]
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise ValueError(f"oracle:{dataset_path}: not a readable GA dataset ({e})") from None
        if len(self.e) == 0:
            raise ValueError(f"oracle:{dataset_path}: the dataset has no records")
        sd = lambda x: float(np.std(x)) if np.var(x) > 1e-18 else 1.0  # noqa: E731
        self.scale = (sd(self.e), sd(self.c))
        self.actions = np.stack([_core.params_to_action(p) for p in self.cpg]).astype(np.float32)

    def lookup(self, e: float, c: float, m) -> int:
        match = np.all(self.m == np.asarray(m, dtype=np.float64), axis=1)
        usable = match if match.any() else np.ones(len(self.e), dtype=bool)
        dist = ((self.e - e) / self.scale[0]) ** 2 + ((self.c - c) / self.scale[1]) ** 2
        dist = np.where(usable, dist, np.inf)
        nearest = int(np.argmin(dist))
        key = self.run_key[nearest]
        same = np.array([k == key for k in self.run_key]) & usable
        return int(np.argmax(np.where(same, self.fit, -np.inf)))

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = obs.reshape(-1, obs.shape[-1])
        acts = self.actions[[self.lookup(o[1], o[0], o[2:6]) for o in obs]]
        return (acts[0] if single else acts), state


class StandardModelView:
    """Wraps a policy so that it sees the standard robot's model features ``M`` (observation
    entries 2-5 set to ``(1, 0, 1, 0)``) whatever the robot: the ablation "the policy ignores
    ``M``" for the robot-model axis (spec prefix ``mblind:``)."""

    STANDARD_M = np.array([1.0, 0.0, 1.0, 0.0], dtype=np.float32)

    def __init__(self, inner: Policy):
        self.inner = inner

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.array(observation, dtype=np.float32, copy=True)
        obs[..., 2:6] = self.STANDARD_M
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
    if kind == "pgm":
        try:
            from . import PGMPolicy  # type: ignore[attr-defined]
        except ImportError:
            raise ValueError("policy 'pgm': hexcpg.PGMPolicy is not available in this build") from None
        return PGMPolicy.default() if not arg else PGMPolicy(arg)
    if kind == "oracle" and arg:
        return OracleLookup(arg)
    if kind == "sb3" and arg:
        import os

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


def polyline_distance(waypoints, xy) -> float:
    """Distance from the point ``xy`` to the nearest point of the polyline ``waypoints``."""
    w = np.asarray(waypoints, dtype=np.float64)
    keep = np.ones(len(w), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(w, axis=0), axis=1) > 1e-9
    w = w[keep]
    a, b = w[:-1], w[1:]
    t = b - a
    p = np.asarray(xy, dtype=np.float64)
    u = np.clip(np.einsum("ij,ij->i", p - a, t) / np.einsum("ij,ij->i", t, t), 0.0, 1.0)
    q = a + t * u[:, None]
    return float(np.sqrt(np.min(np.sum((p - q) ** 2, axis=1))))


def run_episodes(policy: Policy, specs: list[EpisodeSpec], threads: int = 0, progress=None) -> list[EpisodeResult]:
    """Runs every spec to its end (termination or ``max_steps``) with ``policy``; see the module doc."""
    if not specs:
        return []
    n = len(specs)
    cfgs = [json.loads(s.config_json) for s in specs]
    periods = [float(c["control_period"]) for c in cfgs]
    sample_every = [max(1, round(1.0 / p)) for p in periods]
    waypoints = [c["task"].get("waypoints") if isinstance(c.get("task"), dict) else None for c in cfgs]

    def distance(i, info):
        if waypoints[i] is None:
            return abs(info["cross_track"])
        return polyline_distance(waypoints[i], (info["pose"]["x"], info["pose"]["y"]))
    batch = _core.BatchHandle([int(s.episode_seed) for s in specs], [s.config_json for s in specs], int(threads))
    obs = np.array(batch.initial_observations(), dtype=np.float32)
    live = np.ones(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    ret = np.zeros(n)
    ct_sum = np.zeros(n)
    ct_n = np.zeros(n, dtype=np.int64)
    success = np.zeros(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    sim_time = np.zeros(n)
    pol_s = np.zeros(n)
    max_steps = np.array([s.max_steps for s in specs])
    state = None
    episode_start = np.ones(n, dtype=bool)
    while live.any():
        idx = np.flatnonzero(live)
        t0 = time.perf_counter()
        # The policy sees every episode (fixed batch shape, for recurrent states); ended
        # episodes keep their last observation and their actions are dropped.
        act, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        pol_s[idx] += (time.perf_counter() - t0) / len(idx)
        episode_start[:] = False
        act = np.asarray(act, dtype=np.float64).reshape(n, 18)
        o, r, term, infos = batch.step_actions(idx.tolist(), act[idx])
        obs[idx] = o
        for j, i in enumerate(idx):
            info = infos[j]
            steps[i] += 1
            ret[i] += r[j]
            sim_time[i] = info["sim_time"]
            if steps[i] % sample_every[i] == 0:
                ct_sum[i] += distance(i, info)
                ct_n[i] += 1
            if term[j] or steps[i] >= max_steps[i]:
                live[i] = False
                if ct_n[i] == 0:
                    ct_sum[i], ct_n[i] = distance(i, info), 1
                success[i] = bool(info["reached_goal"])
                fell[i] = bool(info["fell"])
        if progress is not None:
            progress(int(len(idx)))
    out = []
    for i, s in enumerate(specs):
        out.append(EpisodeResult(
            success=bool(success[i]), fell=bool(fell[i]), steps=int(steps[i]), sim_time=float(sim_time[i]),
            time_to_goal=float(sim_time[i]) if success[i] else None,
            mean_cross_track=float(ct_sum[i] / ct_n[i]) if ct_n[i] else 0.0,
            ret=float(ret[i]), policy_seconds=float(pol_s[i]), meta=dict(s.meta),
        ))
    return out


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
