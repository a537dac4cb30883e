"""The Gymnasium environment ``HexCPG-v0``."""

from __future__ import annotations

import copy
import json
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _core

#: Curvatures (1/m) the paper's GA commands (Rust ``sweep::PAPER_CURVATURES``);
#: ``curvature="random"`` draws one with a random sign.
GA_CURVATURES = _core.GA_CURVATURES
TASKS = ("curvature", "path")
TERRAINS = ("flat", "obstacles", "course")
#: ``terrain="random"`` draws one of ``TERRAINS`` per episode and, for ``"obstacles"``, one of
#: these heights (m): the GA sweep's obstacle heights (Rust ``terrain::paper_obstacle_heights``).
RANDOM_OBSTACLE_HEIGHTS = _core.GA_OBSTACLE_HEIGHTS
#: The robot model presets (Rust ``RobotModel::preset``), as dicts of the Rust ``RobotModel``.
ROBOTS = {name: json.loads(_core.robot_preset_json(name)) for name in _core.ROBOT_PRESETS}
#: Names of the observation entries, in order (Rust ``OBS_NAMES``); ``_core.OBS_CURVATURE``,
#: ``_core.OBS_ROUGHNESS`` and ``slice(*_core.OBS_MODEL)`` index ``B``, ``E`` and ``M``.
OBS_NAMES = tuple(_core.obs_names())
#: Observation bound: finite (Gymnasium warns on infinite boxes), far above any reachable value.
OBS_BOUND = 1000.0
RESET_OPTIONS = ("curvature", "path", "terrain", "obstacle_height", "density", "robot", "episode_seed", "config_json")


def _deep_merge(base: dict, over: dict, where: str = "config") -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if k not in out:
            raise ValueError(f"{where}: unknown key {k!r}; allowed: {sorted(out)}")
        if isinstance(v, dict) and isinstance(out[k], dict):
            out[k] = _deep_merge(out[k], v, f"{where}.{k}")
        else:
            out[k] = v
    return out


def _episode_seed(v: Any) -> int:
    """Checks a reset option ``episode_seed``: an integer in [0, 2**64 - 1]."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"episode_seed must be an int, got {type(v).__name__}")
    if not 0 <= int(v) <= 2**64 - 1:
        raise ValueError(f"episode_seed = {v} is out of range [0, 2**64 - 1]")
    return int(v)


def check_action(action: Any, n: int | None = None) -> np.ndarray:
    """Converts an action (or a batch, when ``n`` is given) to float64 and checks its shape and
    values; raises ``ValueError``/``TypeError`` naming the problem."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise TypeError(f"action must be convertible to a float array: {e}") from None
    want = (18,) if n is None else (n, 18)
    if a.shape != want:
        raise ValueError(f"action must have shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0].tolist()
        raise ValueError(f"action must be finite; entry {bad} is {a[tuple(bad)]}")
    return a


def observation_batch(observation: Any) -> tuple[np.ndarray, bool]:
    """An observation ``(OBS_DIM,)`` or a batch ``(n, OBS_DIM)`` as a contiguous float64 batch,
    and whether it was a single one; ``TypeError``/``ValueError`` name the problem (the values
    themselves are checked in Rust)."""
    try:
        obs = np.asarray(observation, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise TypeError(f"observation must be convertible to a float array: {e}") from None
    single = obs.ndim == 1
    if single:
        obs = obs[None, :]
    if obs.ndim != 2 or obs.shape[1] != _core.OBS_DIM:
        raise ValueError(f"observation must have shape ({_core.OBS_DIM},) or (n, {_core.OBS_DIM}), "
                         f"got {np.shape(observation)}")
    return np.ascontiguousarray(obs), single


class HexCPGEnv(gym.Env):
    r"""An 18-joint hexapod whose action is the 18 parameters of a task-space CPG.

    Each step holds the CPG parameters for one control period (default 0.5 s, 120 physics steps
    at 240 Hz) while the robot walks in a rapier3d simulation written in Rust.

    ## Action space
    ``Box(-1, 1, (18,), float32)``, mapped affinely onto the physical ranges
    (``-1`` = lower bound); finite values outside ``[-1, 1]`` are clipped.

    | index | parameter | meaning | range |
    |---|---|---|---|
    | 0-5 | ``a0..a5`` | step-length semi-axis of legs RF, RM, RH, LH, LM, LF | [0.01, 0.15] m |
    | 6-11 | ``b0..b5`` | step-height semi-axis per leg | [0.01, 0.12] m |
    | 12-16 | ``k1..k5`` | phase of leg m minus phase of leg m-1 | [0, 2 pi] rad |
    | 17 | ``h`` | body height (cycle centre below the hips) | [0.12, 0.30] m |

    ``action_to_params(a)`` / ``params_to_action(p)`` convert; ``info["params"]`` holds the
    physical parameters used.

    ## Observation space
    ``Box(-1000, 1000, (29,), float32)`` (finite bounds far beyond any reachable value; entry
    names in ``OBS_NAMES``, from the Rust ``Observation``):

    | index | observation | unit |
    |---|---|---|
    | 0 | commanded curvature B (task ``c``, or Pure Pursuit's on a path) | 1/m |
    | 1 | terrain roughness E (mean height-map height within 0.5 m) | m |
    | 2-5 | robot model M: leg scale, degraded leg (index+1)/6 or 0, its strength, locked | - |
    | 6, 7 | body roll, pitch | rad |
    | 8 | body yaw rate | rad/s |
    | 9-11 | body velocity in the body frame (x forward, y left, z up) | m/s |
    | 12 | body height above the ground plane | m |
    | 13 | signed cross-track error (positive = left of the path) | m |
    | 14 | heading error (path tangent minus body yaw) | rad |
    | 15, 16 | Pure Pursuit look-ahead point (1 m) in the body frame | m |
    | 17-28 | cos and sin of each leg's CPG phase, leg order RF, RM, RH, LH, LM, LF | - |

    ## Rewards
    The increment over the period of the paper's fitness: the line integral of the body's
    planar path through the task's unit guiding vector field (the curvature field for
    ``task="curvature"``, the path's field for ``task="path"``). ``info["reward_line_integral"]``
    holds it.

    ## Episode end
    ``terminated`` when the robot falls (body tilt above 60 deg or the body touching the
    terrain; ``info["fall_cause"]`` says which: ``"tilt"`` or ``"body_contact"``, ``None`` while
    it has not fallen) or, on a path, reaches its end (within 0.3 m). The time limit comes from
    ``max_episode_steps`` in the registration (200 steps = 100 s), as ``truncated``.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``task`` | ``"curvature"`` | ``"curvature"`` (hold a commanded curvature, the GA's setting) or ``"path"`` |
    | ``curvature`` | ``0.0`` | commanded curvature in [-2, 2] 1/m, or ``"random"`` (a GA curvature with a random sign each reset) |
    | ``path`` | ``"random"`` | for ``task="path"``: ``1``, ``2``, ``3`` (evaluation paths), ``"random"`` (a new seeded path each reset) or a list of ``[x, y]`` waypoints |
    | ``terrain`` | ``"flat"`` | ``"flat"``, ``"obstacles"`` (Poisson boxes), ``"course"`` (heights rising along the path to 0.10 m) or ``"random"`` (each reset draws one of the three uniformly from ``np_random``, and for ``"obstacles"`` a height from ``RANDOM_OBSTACLE_HEIGHTS``, the GA's obstacle heights, instead of ``obstacle_height``) |
    | ``obstacle_height`` | ``0.05`` | box height for ``"obstacles"``, in [0, 0.15] m |
    | ``density`` | ``2.0`` | obstacles per m^2, in [0, 20] |
    | ``robot`` | ``"standard"`` | ``"standard"``, ``"weak-leg"`` or a dict of the Rust ``RobotModel`` |
    | ``control_period`` | ``0.5`` | seconds per step |
    | ``joints`` | ``"impulse"`` | ``"impulse"`` (fast) or ``"multibody"`` (exact, several times slower: docs/design.md section 1a) |
    | ``config`` | ``None`` | dict of overrides of the full Rust ``EpisodeConfig`` (see ``hexcpg._core.default_config_json()``) |
    | ``render_mode`` | ``None`` | ``"rgb_array"``: a top-down picture of terrain, path, robot and trail |

    ``reset(seed=..., options=...)`` accepts the options ``curvature``, ``path``, ``terrain``,
    ``obstacle_height``, ``density`` and ``robot`` for that episode only, and two that replay an
    exact episode (e.g. one of ``hexcpg._core.evaluation_episodes(...)``, the episodes of
    ``hexcpg evaluate``): ``episode_seed`` (the Rust episode's seed, instead of one drawn from
    ``np_random``) and ``config_json`` (the complete ``EpisodeConfig`` as JSON text or a dict,
    used verbatim instead of the constructor's and the other options' settings)::

        ep = hexcpg._core.evaluation_episodes(0, [2], ["nonflat"], 10)[3]
        obs, info = env.reset(options={"episode_seed": ep["episode_seed"], "config_json": ep["config_json"]})
        # ... then step at most ep["max_steps"] times
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        task: str = "curvature",
        curvature: float | str = 0.0,
        path: int | str | list = "random",
        terrain: str = "flat",
        obstacle_height: float = 0.05,
        density: float = 2.0,
        robot: str | dict = "standard",
        control_period: float = 0.5,
        joints: str = "impulse",
        config: dict | None = None,
        render_mode: str | None = None,
    ):
        if task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {task!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.task = task
        self.render_mode = render_mode
        self._defaults = dict(curvature=curvature, path=path, terrain=terrain, obstacle_height=obstacle_height,
                              density=density, robot=robot)
        base = json.loads(_core.default_config_json())
        base["control_period"] = float(control_period)
        base["physics"]["joints"] = joints
        self._base = _deep_merge(base, config or {})
        self.metadata = dict(self.metadata, render_fps=max(1, round(1.0 / float(control_period))))
        # Validate the whole configuration once, now, so a bad argument fails at construction.
        self._episode_spec(dict(self._defaults), np.random.default_rng(0))
        self.action_space = spaces.Box(-1.0, 1.0, (18,), np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (_core.OBS_DIM,), np.float32)
        self._ep: _core.EpisodeHandle | None = None
        self._last_params = None

    # -- configuration ------------------------------------------------------------------
    def _episode_spec(self, opts: dict, rng: np.random.Generator) -> tuple[int, str]:
        """Draws the episode seed and builds the episode's JSON config from the options; with
        ``config_json`` (an exact episode) that configuration is used verbatim."""
        seed = int(rng.integers(0, 2**63 - 1))
        if opts.get("episode_seed") is not None:
            seed = _episode_seed(opts["episode_seed"])
        exact = opts.get("config_json")
        if exact is not None:
            if isinstance(exact, dict):
                exact = json.dumps(exact)
            if not isinstance(exact, str):
                raise TypeError(f"config_json must be JSON text or a dict, got {type(exact).__name__}")
            _core.validate_config(exact)
            return seed, exact
        cfg = copy.deepcopy(self._base)
        terrain = opts["terrain"]
        height = opts["obstacle_height"]
        if isinstance(terrain, str) and terrain == "random":
            # Drawn after the episode seed, so the other terrains' draws are unchanged.
            terrain = TERRAINS[int(rng.integers(len(TERRAINS)))]
            if terrain == "obstacles":
                height = RANDOM_OBSTACLE_HEIGHTS[int(rng.integers(len(RANDOM_OBSTACLE_HEIGHTS)))]
        if terrain not in TERRAINS:
            raise ValueError(f"terrain must be one of {TERRAINS} or 'random', got {terrain!r}")
        cfg["terrain"]["kind"] = terrain
        cfg["terrain"]["obstacle_height"] = float(height)
        cfg["terrain"]["density"] = float(opts["density"])
        robot = opts["robot"]
        if isinstance(robot, str):
            if robot not in ROBOTS:
                raise ValueError(f"robot must be one of {sorted(ROBOTS)} or a dict, got {robot!r}")
            robot = ROBOTS[robot]
        cfg["robot"] = _deep_merge(ROBOTS["standard"], dict(robot), "robot")
        if self.task == "curvature":
            c = opts["curvature"]
            if isinstance(c, str):
                if c != "random":
                    raise ValueError(f"curvature must be a number or 'random', got {c!r}")
                c = float(rng.choice(GA_CURVATURES)) * (1.0 if rng.random() < 0.5 else -1.0)
            cfg["task"] = {"kind": "curvature", "c": float(c)}
        else:
            p = opts["path"]
            if isinstance(p, str) and p == "random":
                wp = _core.random_path(seed)
            elif isinstance(p, (int, np.integer)) or (isinstance(p, str) and p.isdigit()):
                wp = _core.evaluation_path(int(p))
            elif isinstance(p, str):
                raise ValueError(f"path must be 1, 2, 3, 'random' or a list of [x, y] waypoints, got {p!r}")
            else:
                wp = np.asarray(p, dtype=np.float64)
                if wp.ndim != 2 or wp.shape[1] != 2:
                    raise ValueError(f"path waypoints must have shape (n, 2), got {wp.shape}")
                wp = wp.tolist()
            cfg["task"] = {"kind": "path", "waypoints": wp}
        text = json.dumps(cfg)
        _core.validate_config(text)
        return seed, text

    def _options(self, options: dict | None) -> dict:
        opts = dict(self._defaults)
        if options:
            unknown = sorted(set(options) - set(RESET_OPTIONS))
            if unknown:
                raise ValueError(f"unknown reset options {unknown}; allowed: {list(RESET_OPTIONS)}")
            opts.update(options)
        return opts

    # -- Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        opts = self._options(options)
        super().reset(seed=seed)
        ep_seed, cfg = self._episode_spec(opts, self.np_random)
        self._ep = _core.EpisodeHandle(ep_seed, cfg)
        self._body_size = tuple(json.loads(cfg)["geometry"]["body_size"][:2])
        self._last_params = None
        obs = self._ep.observe()
        return obs, {"episode_seed": ep_seed}

    def step(self, action):
        if self._ep is None:
            raise RuntimeError("call reset() before step()")
        a = check_action(action)
        obs, reward, terminated, info = self._ep.step_action(a)
        self._last_params = info["params"]
        return obs, float(reward), bool(terminated), False, info

    def action_to_params(self, action) -> np.ndarray:
        """The 18 physical CPG parameters of an action in ``[-1, 1]^18``."""
        return _core.action_to_params(check_action(action))

    def params_to_action(self, params) -> np.ndarray:
        """The action in ``[-1, 1]^18`` of 18 physical CPG parameters (ranges as in the class doc)."""
        p = np.asarray(params, dtype=np.float64)
        if p.shape != (18,):
            raise ValueError(f"params must have shape (18,), got {p.shape}")
        return _core.params_to_action(p).astype(np.float32)

    def summary(self) -> dict:
        """Whole-episode figures (distance, curvature, fitness, falls, ...)."""
        if self._ep is None:
            raise RuntimeError("call reset() first")
        return json.loads(self._ep.summary_json())

    def render(self):
        if self.render_mode != "rgb_array" or self._ep is None:
            return None
        from .render import draw_top_down

        return draw_top_down(self._ep.obstacles(), self._ep.path_points(), self._ep.trajectory(), self._body_size)

    def close(self):
        self._ep = None
