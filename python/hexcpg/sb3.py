"""A stable-baselines3 ``VecEnv`` over the native batch of ``HexCPG-v0`` episodes.

``HexCPGSB3VecEnv(num_envs=N, **env_kwargs)`` steps all ``N`` episodes in Rust per call (one
rayon pool, the GIL released), instead of ``N`` Python environments one after another as
``DummyVecEnv`` does, with SB3's semantics:

- ``step`` returns ``(obs, rewards, dones, infos)``; ``dones = terminated or truncated``;
- an episode that ends is reset **within the same step**: its row of ``obs`` is the new
  episode's first observation, ``infos[i]["terminal_observation"]`` the last one of the old
  episode, and ``infos[i]["TimeLimit.truncated"]`` tells a time limit from a termination;
- ``seed(s)`` makes the next ``reset()`` start sub-environment ``i`` with ``seed s + i``;
  ``set_options`` passes reset options (``HexCPGEnv``'s, ``episode_seed`` + ``config_json``
  included, to replay e.g. ``hexcpg._core.evaluation_episodes``) to the next ``reset()`` only;
  ``reset_infos[i]`` holds ``{"episode_seed": ...}``;
- ``get_attr`` / ``set_attr`` / ``env_method`` act on one ``HexCPGEnv`` per sub-environment
  that holds its configuration and random generator (not its running episode, which lives in
  the Rust batch); ``env_is_wrapped`` is ``False`` for every wrapper (the time limit lives in
  this class; wrap the vec env in ``VecMonitor`` for episode statistics).

Sub-environment ``i`` after ``seed(s); reset()`` gives exactly (bit for bit) the episodes of
``DummyVecEnv([lambda: gymnasium.make("HexCPG-v0", max_episode_steps=T, **kw), ...])`` after
the same calls: same observations, rewards (float32, as ``DummyVecEnv`` stores them), dones,
truncation flags, terminal observations and step infos (``tests/test_sb3.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from . import _core
from .env import HexCPGEnv, _integer, check_action, check_batch_args


class HexCPGSB3VecEnv(VecEnv):
    """``num_envs`` ``HexCPG-v0`` episodes as one stable-baselines3 ``VecEnv``, stepped in Rust.

    Arguments: ``num_envs`` (>= 1), ``max_episode_steps`` (time limit in control periods, the
    registration's 200 by default; ``None`` for none), ``threads`` (Rust threads, 0 = one per
    core), and every ``HexCPGEnv`` keyword except ``render_mode`` (``task``, ``path``,
    ``terrain``, ``robot``, ...).
    """

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = 200, threads: int = 0, **env_kwargs):
        num_envs, max_episode_steps, threads = check_batch_args(num_envs, max_episode_steps, threads)
        if env_kwargs.get("render_mode") is not None:
            raise ValueError("render_mode: HexCPGSB3VecEnv does not render; use a single HexCPGEnv")
        self.envs = [HexCPGEnv(**env_kwargs) for _ in range(num_envs)]
        self.max_episode_steps = max_episode_steps
        self._threads = threads
        super().__init__(num_envs, self.envs[0].observation_space, self.envs[0].action_space)
        self._batch: _core.BatchHandle | None = None
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._actions: np.ndarray | None = None

    # -- episode specs ------------------------------------------------------------------
    def _specs(self, indices: Sequence[int], options: Sequence[dict] | None) -> tuple[list[int], list[str]]:
        """Each sub-env's next (episode seed, config JSON), drawn as ``HexCPGEnv.reset`` draws
        them, reset options included (``config_json`` + ``episode_seed`` replay an exact episode)."""
        seeds, cfgs = [], []
        for j, i in enumerate(indices):
            e = self.envs[i]
            opts = e._options(options[j] if options else None)
            s, c = e._episode_spec(opts, e.np_random)
            seeds.append(s)
            cfgs.append(c)
        return seeds, cfgs

    # -- VecEnv API -----------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """SB3's ``seed``: sub-environment ``i`` gets ``seed + i`` at the next ``reset()``
        (``None`` draws a seed); ``TypeError``/``ValueError`` for a seed that is not an int in
        ``[0, 2**64 - num_envs]``."""
        if seed is not None:
            seed = _integer("seed", seed, 0, 2**64 - self.num_envs)
        return super().seed(seed)

    def reset(self) -> np.ndarray:
        idx = list(range(self.num_envs))
        for e, s in zip(self.envs, self._seeds):
            if s is not None:  # as gymnasium.Env.reset(seed=s)
                e._np_random, e._np_random_seed = seeding.np_random(int(s))
        seeds, cfgs = self._specs(idx, self._options)
        if self._batch is None:
            self._batch = _core.BatchHandle(seeds, cfgs, self._threads)
            obs = np.asarray(self._batch.initial_observations(), dtype=np.float32)
        else:
            obs = np.asarray(self._batch.reset_each(idx, seeds, cfgs), dtype=np.float32)
        self.reset_infos = [{"episode_seed": s} for s in seeds]
        self._steps[:] = 0
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = check_action(actions, self.num_envs)

    def step_wait(self):
        if self._batch is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self._actions is None:
            raise RuntimeError("call step_async(actions) before step_wait()")
        a, self._actions = self._actions, None
        idx = list(range(self.num_envs))
        obs, rew, term, infos = self._batch.step_actions(idx, a)
        obs = np.array(obs, dtype=np.float32)
        term = np.asarray(term, dtype=bool)
        self._steps += 1
        if self.max_episode_steps is None:
            trunc = np.zeros(self.num_envs, dtype=bool)
        else:
            trunc = self._steps >= self.max_episode_steps
        dones = term | trunc
        infos = [dict(d) for d in infos]
        for i in range(self.num_envs):
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
        done_idx = np.flatnonzero(dones).tolist()
        if done_idx:
            for i in done_idx:
                infos[i]["terminal_observation"] = obs[i].copy()
            seeds, cfgs = self._specs(done_idx, None)
            obs[done_idx] = self._batch.reset_each(done_idx, seeds, cfgs)
            for i, s in zip(done_idx, seeds):
                self.reset_infos[i] = {"episode_seed": s}
            self._steps[done_idx] = 0
        return obs, np.asarray(rew, dtype=np.float32), dones, infos

    def close(self) -> None:
        self._batch = None

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            setattr(self.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        return [getattr(self.envs[i], method_name)(*method_args, **method_kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
