"""The native vector envs of ``HexCPG-v0`` and ``HexCPG-v1``: all episodes step in Rust on threads,
GIL released."""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from .env import HexCPGEnv, HexCPGEnvV1, HexCPGEnvV2, HexCPGEnvV3, check_action, check_batch_args, check_seeds

INFO_KEYS = ("reward_line_integral", "fell", "reached_goal", "cross_track", "roughness", "curvature_cmd",
             "sim_time", "ik_clamps", "progress", "obstacle_ahead")


class HexCPGVectorEnv(VectorEnv):
    """``num_envs`` independent ``HexCPG-v0`` episodes stepped together in Rust.

    Sub-environment ``i`` behaves exactly like ``HexCPGEnv`` reset with ``seed + i``. Autoreset
    mode ``NEXT_STEP`` (Gymnasium's default): the step after an episode ends resets it, returns
    its first observation with reward 0, and ignores that sub-environment's action.

    Arguments: ``num_envs``, ``max_episode_steps`` (time limit, ``truncated``; the registration
    passes 200), ``threads`` (Rust threads, 0 = one per core), and every ``HexCPGEnv`` keyword.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    #: The single env's class (its observation version).
    _ENV = HexCPGEnv

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None, threads: int = 0, **kwargs):
        num_envs, max_episode_steps, threads = check_batch_args(num_envs, max_episode_steps, threads)
        if kwargs.get("render_mode") is not None:
            raise ValueError("the native vector env does not render; use a single HexCPGEnv")
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self._threads = threads
        self._protos = [self._ENV(**kwargs) for _ in range(self.num_envs)]
        self.single_action_space = self._protos[0].action_space
        self.single_observation_space = self._protos[0].observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._batch: _core.BatchHandle | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape, dtype=np.float32)

    def _specs(self, indices, options):
        specs = []
        for i in indices:
            p = self._protos[i]
            specs.append(p._episode_spec(p._options(options), p.np_random))
        return specs

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            seeds = check_seeds(seed, self.num_envs)
            for p, s in zip(self._protos, seeds):
                p._np_random, p._np_random_seed = seeding.np_random(s)
        idx = list(range(self.num_envs))
        specs = self._specs(idx, options)
        ep_seeds = [s for s, _ in specs]
        cfgs = [c for _, c in specs]
        if self._batch is None:
            self._batch = _core.BatchHandle(ep_seeds, cfgs, self._threads, self._ENV._OBS_VERSION)
            self._obs = np.array(self._batch.initial_observations())
        else:
            self._obs = np.array(self._batch.reset_each(idx, ep_seeds, cfgs))
        self._autoreset[:] = False
        self._steps[:] = 0
        return self._obs.copy(), {"episode_seed": np.array(ep_seeds, dtype=np.int64)}

    def step(self, actions):
        if self._batch is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        a = check_action(actions, self.num_envs)
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        info_vals = {k: np.zeros(self.num_envs) for k in INFO_KEYS}
        stepped = np.zeros(self.num_envs, dtype=bool)

        done_idx = np.flatnonzero(self._autoreset).tolist()
        if done_idx:
            specs = self._specs(done_idx, None)
            obs = self._batch.reset_each(done_idx, [s for s, _ in specs], [c for _, c in specs])
            self._obs[done_idx] = obs
            self._steps[done_idx] = 0
        live = np.flatnonzero(~self._autoreset).tolist()
        if live:
            obs, r, term, infos = self._batch.step_actions(live, a[live])
            self._obs[live] = obs
            rewards[live] = r
            terminated[live] = term
            self._steps[live] += 1
            stepped[live] = True
            for j, i in enumerate(live):
                for k in INFO_KEYS:
                    info_vals[k][i] = infos[j][k]
        if self.max_episode_steps is not None:
            truncated = stepped & ~terminated & (self._steps >= self.max_episode_steps)
        self._autoreset = terminated | truncated
        info = {}
        for k, v in info_vals.items():
            info[k] = v
            info["_" + k] = stepped.copy()
        return self._obs.copy(), rewards, terminated, truncated, info

    def close_extras(self, **kwargs):
        self._batch = None


class HexCPGVectorEnvV1(HexCPGVectorEnv):
    """The native vector env of ``HexCPG-v1`` (:class:`HexCPGEnvV1`'s observation)."""

    _ENV = HexCPGEnvV1


class HexCPGVectorEnvV2(HexCPGVectorEnv):
    """The native vector env of ``HexCPG-v2`` (:class:`HexCPGEnvV2`: v0 on the default physics)."""

    _ENV = HexCPGEnvV2


class HexCPGVectorEnvV3(HexCPGVectorEnv):
    """The native vector env of ``HexCPG-v3`` (:class:`HexCPGEnvV3`: v1 on the default physics)."""

    _ENV = HexCPGEnvV3
