"""The Gymnasium environments ``HexCPG-v0`` and ``HexCPG-v1`` (v0's observation and the
obstacle ahead ``H``)."""

from __future__ import annotations

import json
import math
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
#: Names of ``HexCPG-v1``'s observation entries: ``OBS_NAMES`` and ``"obstacle_ahead_H"``
#: (index ``_core.OBS_OBSTACLE_AHEAD``).
OBS_NAMES_V1 = tuple(_core.obs_names(1))
#: Observation bound (Rust ``OBS_BOUND``): finite (Gymnasium warns on infinite boxes); every
#: observation lies within it.
OBS_BOUND = float(_core.OBS_BOUND)
RESET_OPTIONS = ("curvature", "path", "terrain", "obstacle_height", "density", "robot", "episode_seed", "config_json")


def _integer(name: str, v: Any, lo: int, hi: int) -> int:
    """``v`` as an int in ``[lo, hi]``; ``TypeError``/``ValueError`` name the argument."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {type(v).__name__}")
    if not lo <= int(v) <= hi:
        raise ValueError(f"{name} = {v} is out of range [{lo}, {hi}]")
    return int(v)


def _real(name: str, v: Any) -> float:
    """``v`` as a finite float; ``TypeError``/``ValueError`` name the argument (the ranges are
    checked once, by the Rust configuration's validation, which names the field too)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(v).__name__}")
    try:
        x = float(v)
    except OverflowError:
        raise ValueError(f"{name} = {v} is too large") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {v} must be finite")
    return x


def check_seeds(seed: Any, n: int) -> list[int]:
    """The seeds of ``n`` sub-environments from ``seed``: an int ``s`` (giving ``s + i``) or a
    sequence of ``n`` ints, each in ``[0, 2**64 - 1]``; ``TypeError``/``ValueError`` name it."""
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        base = _integer("seed", seed, 0, 2**64 - n)
        return [base + i for i in range(n)]
    if not isinstance(seed, (list, tuple, np.ndarray)):
        raise TypeError(f"seed must be an int or a list of {n} ints, got {type(seed).__name__}")
    if len(seed) != n:
        raise ValueError(f"seed must be an int or a list of {n} ints, got {len(seed)} values")
    return [_integer(f"seed[{i}]", s, 0, 2**64 - 1) for i, s in enumerate(seed)]


def check_batch_args(num_envs: Any, max_episode_steps: Any, threads: Any) -> tuple[int, int | None, int]:
    """The vector envs' ``num_envs`` (1 to ``MAX_BATCH_EPISODES``), ``max_episode_steps``
    (``None`` or at least 1) and ``threads`` (0 = one per core, to ``MAX_THREADS``), checked."""
    if max_episode_steps is not None:
        max_episode_steps = _integer("max_episode_steps", max_episode_steps, 1, 2**31 - 1)
    return (_integer("num_envs", num_envs, 1, _core.MAX_BATCH_EPISODES), max_episode_steps,
            _integer("threads", threads, 0, _core.MAX_THREADS))


def _real_array(name: str, v: Any) -> np.ndarray:
    """``v`` as a float64 array; ``TypeError`` naming ``name`` for anything that is not real
    numbers (strings, ``None``, complex, booleans, objects)."""
    try:
        raw = np.asarray(v)
        if raw.dtype.kind not in "iuf":
            raise TypeError(f"dtype {raw.dtype}")
        return raw.astype(np.float64)
    except (TypeError, ValueError, OverflowError) as e:
        raise TypeError(f"{name} must be an array of real numbers: {e}") from None


def check_action(action: Any, n: int | None = None) -> np.ndarray:
    """Converts an action (or a batch, when ``n`` is given) to float64 and checks its shape and
    values; raises ``ValueError``/``TypeError`` naming the problem."""
    a = _real_array("action", action)
    want = (18,) if n is None else (n, 18)
    if a.shape != want:
        raise ValueError(f"action must have shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0].tolist()
        raise ValueError(f"action must be finite; entry {bad} is {a[tuple(bad)]}")
    return a


def observation_batch(observation: Any) -> tuple[np.ndarray, bool]:
    """An observation ``(OBS_DIM,)`` or a batch ``(n, OBS_DIM)`` (``HexCPG-v0``; ``OBS_DIM_V1``
    for ``HexCPG-v1``) as a contiguous float64 batch,
    and whether it was a single one; ``TypeError``/``ValueError`` name the problem (the values
    themselves are checked in Rust)."""
    obs = _real_array("observation", observation)
    single = obs.ndim == 1
    if single:
        obs = obs[None, :]
    if obs.ndim != 2 or obs.shape[1] not in (_core.OBS_DIM, _core.OBS_DIM_V1):
        raise ValueError(f"observation must have shape ({_core.OBS_DIM},) or (n, {_core.OBS_DIM}) (HexCPG-v0), "
                         f"or ({_core.OBS_DIM_V1},) or (n, {_core.OBS_DIM_V1}) (HexCPG-v1), "
                         f"got {np.shape(observation)}")
    return np.ascontiguousarray(obs), single


def reset_options(defaults: dict, options: dict | None) -> dict:
    """A reset's options: ``defaults`` (the constructor's) with ``options`` on top; a key outside
    ``RESET_OPTIONS`` is a ``ValueError`` naming it, a non-dict a ``TypeError``."""
    opts = dict(defaults)
    if options is not None and not isinstance(options, dict):
        raise TypeError(f"options must be a dict or None, got {type(options).__name__}")
    if options:
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; allowed: {list(RESET_OPTIONS)}")
        opts.update(options)
    return opts


def draw_episode(task: str, opts: dict, rng: np.random.Generator) -> tuple[int, str | None, dict]:
    """The random draws of one reset, from Gymnasium's ``np_random``: the episode seed, and for
    ``terrain="random"`` / ``curvature="random"`` the terrain (and height) and the curvature.

    Returns ``(seed, exact, options)``: ``exact`` is the ``config_json`` option (JSON text,
    validated) or ``None``; ``options`` are the per-episode options with every random choice
    drawn, for the Rust ``_core.episode_config`` (``HexCPGEnv``) or the server's Reset settings
    (``hexcpg.remote.RemoteEnv``), so both run the same episode for the same seed. The Python
    types are checked here (``TypeError``/``ValueError`` naming the option); the values are
    checked once, in Rust.
    """
    seed = int(rng.integers(0, 2**63 - 1))
    if opts.get("episode_seed") is not None:
        seed = _integer("episode_seed", opts["episode_seed"], 0, 2**64 - 1)
    exact = opts.get("config_json")
    if exact is not None:
        if isinstance(exact, dict):
            exact = json.dumps(exact)
        if not isinstance(exact, str):
            raise TypeError(f"config_json must be JSON text or a dict, got {type(exact).__name__}")
        _core.validate_config(exact)
        return seed, exact, {}
    terrain = opts["terrain"]
    height = opts["obstacle_height"]
    if isinstance(terrain, str) and terrain == "random":
        # Drawn after the episode seed, so the other terrains' draws are unchanged.
        terrain = TERRAINS[int(rng.integers(len(TERRAINS)))]
        if terrain == "obstacles":
            height = RANDOM_OBSTACLE_HEIGHTS[int(rng.integers(len(RANDOM_OBSTACLE_HEIGHTS)))]
    if not isinstance(terrain, str):
        raise ValueError(f"terrain must be one of {TERRAINS} or 'random', got {terrain!r}")
    robot = opts["robot"]
    if not isinstance(robot, (str, dict)):
        raise TypeError(f"robot must be a preset name {sorted(ROBOTS)} or a dict, got {type(robot).__name__}")
    out = dict(terrain=terrain, obstacle_height=_real("obstacle_height", height),
               density=_real("density", opts["density"]), robot=robot)
    # Both task options go to Rust, the one the task ignores too: it is checked there as if the
    # task read it (hexcpg_env::settings), and a valid one changes nothing. Only the task's own
    # "random" curvature is drawn, so the draws are those of the task alone.
    c = opts["curvature"]
    if isinstance(c, str):
        if c != "random":
            raise ValueError(f"curvature must be a number or 'random', got {c!r}")
        if task == "curvature":
            c = float(rng.choice(GA_CURVATURES)) * (1.0 if rng.random() < 0.5 else -1.0)
    out["curvature"] = c if isinstance(c, str) else _real("curvature", c)
    p = opts["path"]
    if isinstance(p, (list, tuple, np.ndarray)):
        try:
            arr = np.asarray(p, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"path waypoints must be numbers of shape (n, 2): {e}") from None
        if not np.all(np.isfinite(arr)):
            # JSON has no NaN or infinity: named here, before the values go to Rust.
            raise ValueError(f"path waypoints must be finite, got {arr.tolist()!r}")
        p = arr.tolist()
    elif isinstance(p, np.integer):
        p = int(p)
    elif isinstance(p, bool) or not isinstance(p, (str, int)):
        raise ValueError(f"path must be 1..{_core.NUM_EVALUATION_PATHS}, 'random' or a list of [x, y] "
                         f"waypoints, got {p!r}")
    out["path"] = p
    return seed, None, out


class HexCPGEnv(gym.Env):
    r"""An 18-joint hexapod whose action is the 18 parameters of a task-space CPG.

    Each step holds the CPG parameters for one control period (default 0.5 s, 120 physics steps
    at 240 Hz; ``HexCPG-v2``/``-v3``: 60 at 120 Hz) while the robot walks in a rapier3d
    simulation written in Rust.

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
    | 29 | ``HexCPG-v1`` only: the obstacle ahead H, the tallest terrain in the footprint 1 m ahead of the body centre and 0.4 m to either side (``config["heightmap"]["ahead_length"]``, ``"ahead_half_width"``) | m |

    ``HexCPG-v1`` (``HexCPGEnvV1``) is this environment with entry 29 appended:
    ``Box(-1000, 1000, (30,), float32)``, names ``OBS_NAMES_V1``; everything else is the same,
    bit for bit. ``info["obstacle_ahead"]`` holds ``H`` in both versions.

    ## Rewards
    The increment over the period of the paper's fitness: the line integral of the body's
    planar path through the task's unit guiding vector field (the curvature field for
    ``task="curvature"``, the path's field for ``task="path"``). ``info["reward_line_integral"]``
    holds it.

    ## Episode end
    ``terminated`` when the robot falls (body tilt above 60 deg or the body touching the
    terrain; ``info["fall_cause"]`` says which: ``"tilt"`` or ``"body_contact"``, ``None`` while
    it has not fallen), when the simulation blows up (the body's state non-finite or out of the
    sane region, or a joint torn apart: ``"physics"``, the body put back at its last sane pose so
    that the observation stays finite) or, on a path, reaches its end (within 0.3 m). The time limit comes from
    ``max_episode_steps`` in the registration (200 steps = 100 s), as ``truncated``. An episode has
    one outcome: the goal is checked at the step's end, and a step in which the robot fell ends
    as a fall even where the fallen body lies within the goal radius, so ``info["fell"]`` and
    ``info["reached_goal"]`` are never both true.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``task`` | ``"curvature"`` | ``"curvature"`` (hold a commanded curvature, the GA's setting) or ``"path"`` |
    | ``curvature`` | ``0.0`` | for ``task="curvature"``: commanded curvature in [-2, 2] 1/m, or ``"random"`` (a GA curvature with a random sign each reset); checked, then ignored, with ``task="path"`` |
    | ``path`` | ``"random"`` | for ``task="path"``: ``1``, ``2``, ``3`` (evaluation paths), ``"random"`` (a new seeded path each reset) or a list of 2 to 10,000 ``[x, y]`` waypoints (m, each coordinate in [-200, 200], at most 1,000 m long); checked, then ignored, with ``task="curvature"`` |
    | ``terrain`` | ``"flat"`` | ``"flat"``, ``"obstacles"`` (Poisson boxes), ``"course"`` (heights rising along the path to 0.10 m) or ``"random"`` (each reset draws one of the three uniformly from ``np_random``, and for ``"obstacles"`` a height from ``RANDOM_OBSTACLE_HEIGHTS``, the GA's obstacle heights, instead of ``obstacle_height``) |
    | ``obstacle_height`` | ``0.05`` | box height for ``"obstacles"``, in [0, 0.15] m |
    | ``density`` | ``2.0`` | obstacles per m^2, in [0, 20] |
    | ``robot`` | ``"standard"`` | ``"standard"``, ``"weak-leg"`` or a dict of the Rust ``RobotModel`` |
    | ``control_period`` | ``0.5`` | seconds per step, in [1 / rate, 10] (one physics step to 10 s) |
    | ``joints`` | ``"impulse"`` | ``"impulse"`` (fast) or ``"multibody"`` (exact, several times slower: docs/design.md section 1a) |
    | ``config`` | ``None`` | dict of overrides of the full Rust ``EpisodeConfig`` (see ``hexcpg._core.default_config_json()``); e.g. ``{"physics": {"rate_hz": 120, "pgs_iterations": 10}}``, a faster solver setting that passes the walking checks (``hexcpg walking``; it changes the dynamics) |
    | ``render_mode`` | ``None`` | ``"rgb_array"`` (``render()`` returns the frame now) or ``"rgb_array_list"`` (the frames since the last ``render()`` or ``reset()``, ``render_fps`` per simulated second); see "Rendering" |
    | ``width``, ``height`` | ``480``, ``480`` | frame size in pixels, each in [16, 4096] |
    | ``camera`` | ``"chase"`` | ``"chase"`` (behind and above, turning with the robot), ``"side"`` (from its left at body height) or ``"top"`` (the map, straight down, 5 m across) |
    | ``render_fps`` | ``30`` | frames per simulated second of ``"rgb_array_list"``, in (0, 1000] |

    Every argument and option is checked whether or not the task reads it: ``path`` with
    ``task="curvature"`` and ``curvature`` with ``task="path"`` are ignored, but a value outside
    what the other task accepts is rejected all the same (``path=99`` fails with either task), so
    a mistyped setting never runs a silently different experiment.
    A bad argument or option raises ``ValueError`` or ``TypeError`` naming it and its allowed
    range, before any work is done (docs/python.md, "Input bounds"); ``step`` before ``reset``
    raises ``gymnasium.error.ResetNeeded``. One env may be shared between threads: its steps are
    serialised (each is atomic); separate envs step in parallel with the GIL released.

    ## Rendering
    A software rasteriser in Rust draws the frames (no display or OpenGL needed, so it runs in CI
    and over SSH): the body (magenta once the episode has fallen, a dark head at its front), every
    link of the six legs, the feet (green in stance, i.e. touching the terrain; white in swing),
    the terrain's boxes shaded by height, the desired path (blue), the trail (red) and the
    robot's shadow. Every frame is read from the rapier bodies at that instant (not a replay of
    the CPG). ``metadata["render_fps"]`` is ``1 / control_period`` (one frame per step) with
    ``"rgb_array"`` and ``render_fps`` with ``"rgb_array_list"``, so Gymnasium's ``RecordVideo``
    plays ``"rgb_array"`` videos in real time; for smooth video take the list of
    ``"rgb_array_list"`` to ``gymnasium.utils.save_video.save_video(frames, ..., fps=30)``
    (``RecordVideo`` keeps one frame of each list). ``hexcpg rollout --video`` and
    ``hexcpg evaluate --video`` write MP4 files from the same renderer.

    ``reset(seed=..., options=...)`` accepts the options ``curvature``, ``path``, ``terrain``,
    ``obstacle_height``, ``density`` and ``robot`` for that episode only, and two that replay an
    exact episode (e.g. one of ``hexcpg._core.evaluation_episodes(...)``, the episodes of
    ``hexcpg evaluate``): ``episode_seed`` (the Rust episode's seed, instead of one drawn from
    ``np_random``) and ``config_json`` (the complete ``EpisodeConfig`` as JSON text or a dict,
    used verbatim instead of the constructor's and the other options' settings)::

        ep = hexcpg._core.evaluation_episodes(0, [2], ["nonflat"], 10)[3]
        obs, info = env.reset(options={"episode_seed": ep["episode_seed"], "config_json": ep["config_json"]})
        # ... then step at most ep["max_steps"] times

    ## Version history
    | version | what |
    |---|---|
    | ``v0`` | the environment as documented here; rendering options (cameras, sizes, ``"rgb_array_list"``) are additions that change no observation, reward or dynamics |
    | ``v1`` | the observation gains entry 29, the obstacle ahead ``H`` (the terrain descriptor of PGM models trained with ``hexcpg train --descriptor obstacle-ahead``); dynamics, rewards, episode ends and entries 0-28 are v0's |
    | ``v2`` | v0 on the new default physics: 120 Hz, 2 solver iterations (substeps) of 4 PGS passes (v0 and v1: 240 Hz, 1 of 4; ``hexcpg._core.base_config(..., version=...)``, ``PhysicsConfig::V0``), 1.17x fewer instructions per simulated second, the same walking checks and evaluation outcomes within the noise (docs/design.md section 1a); observation, rewards and episode ends are v0's, trajectories differ |
    | ``v3`` | v1 (the obstacle ahead ``H`` as entry 29) on v2's physics |

    v0 and v1, without a new version number since no observation, reward, dynamics or
    episode end changed: a step that both falls and reaches the goal reports ``fell`` only
    (before, both flags were true), and a setting the task ignores is now checked (before,
    ``path=99`` with ``task="curvature"`` was silently accepted; a valid value behaves as before).
    """

    #: The env version (``HexCPG-v0``): its physics (``_core.base_config``'s ``version``).
    _VERSION = 0
    #: The observation vector's version (``HexCPG-v0``'s 29 entries).
    _OBS_VERSION = 0

    metadata = {"render_modes": ["rgb_array", "rgb_array_list"], "render_fps": 30}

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
        width: int = 480,
        height: int = 480,
        camera: str = "chase",
        render_fps: float = 30,
    ):
        if not isinstance(task, str) or task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {task!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None, 'rgb_array' or 'rgb_array_list', got {render_mode!r}")
        if not isinstance(joints, str) or joints not in ("impulse", "multibody"):
            raise ValueError(f"joints must be 'impulse' or 'multibody', got {joints!r}")
        if config is not None and not isinstance(config, dict):
            raise TypeError(f"config must be a dict of EpisodeConfig overrides or None, got {type(config).__name__}")
        self.task = task
        self.render_mode = render_mode
        self._defaults = dict(curvature=curvature, path=path, terrain=terrain, obstacle_height=obstacle_height,
                              density=density, robot=robot)
        self._base = _core.base_config(_real("control_period", control_period), joints,
                                       None if config is None else json.dumps(config), self._VERSION)
        self._control_period = json.loads(self._base)["control_period"]
        # Validate the whole configuration once, now, so a bad argument fails at construction
        # (before anything is computed from it).
        self._episode_spec(dict(self._defaults), np.random.default_rng(0))
        self._size = (_integer("width", width, 0, 2**32), _integer("height", height, 0, 2**32))
        if not isinstance(camera, str):
            raise TypeError(f"camera must be one of {_core.CAMERAS}, got {type(camera).__name__}")
        fps = _real("render_fps", render_fps)
        _core.check_render(*self._size, camera, fps)
        self.camera = camera
        self._render_fps = fps
        self._renderer: _core.RendererHandle | None = None  # made at the first render()
        per_step = max(1, round(1.0 / self._control_period))
        self.metadata = dict(self.metadata, render_fps=fps if render_mode == "rgb_array_list" else per_step)
        self.action_space = spaces.Box(-1.0, 1.0, (18,), np.float32)
        dim = _core.OBS_DIM_V1 if self._OBS_VERSION == 1 else _core.OBS_DIM
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (dim,), np.float32)
        self._ep: _core.EpisodeHandle | None = None
        self._last_params = None

    # -- configuration ------------------------------------------------------------------
    def _episode_spec(self, opts: dict, rng: np.random.Generator) -> tuple[int, str]:
        """Draws the episode seed and builds the episode's JSON config from the options; with
        ``config_json`` (an exact episode) that configuration is used verbatim."""
        seed, exact, resolved = draw_episode(self.task, opts, rng)
        if exact is not None:
            return seed, exact
        return seed, _core.episode_config(self._base, self.task, json.dumps(resolved), seed)

    def _options(self, options: dict | None) -> dict:
        return reset_options(self._defaults, options)

    # -- Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        opts = self._options(options)
        super().reset(seed=seed)
        ep_seed, cfg = self._episode_spec(opts, self.np_random)
        self._ep = _core.EpisodeHandle(ep_seed, cfg, self._OBS_VERSION)
        if self.render_mode == "rgb_array_list":
            self._ep.record_frames(self._render_fps)
        self._last_params = None
        obs = self._ep.observe()
        return obs, {"episode_seed": ep_seed}

    def step(self, action):
        if self._ep is None:
            raise gym.error.ResetNeeded("call reset() before step()")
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
            raise gym.error.ResetNeeded("call reset() before summary()")
        return json.loads(self._ep.summary_json())

    def render(self):
        """The frame now (``"rgb_array"``: ``(height, width, 3)`` uint8) or the list of frames
        since the last call (``"rgb_array_list"``); ``None`` without a render mode or (``[]``
        for a list) before ``reset``."""
        if self.render_mode is None:
            return None
        if self._renderer is None and self._ep is not None:
            self._renderer = _core.RendererHandle(*self._size, self.camera)
        if self.render_mode == "rgb_array_list":
            return [] if self._ep is None else list(self._renderer.render_recorded(self._ep))
        return None if self._ep is None else self._renderer.render(self._ep)

    def close(self):
        self._ep = None


class HexCPGEnvV1(HexCPGEnv):
    """``HexCPG-v1``: ``HexCPG-v0`` (:class:`HexCPGEnv`, whose docstring is the manual) with the
    obstacle ahead ``H`` appended to the observation as entry 29, ``Box(-1000, 1000, (30,),
    float32)``, names ``OBS_NAMES_V1``. ``H`` is the tallest terrain height under a
    body-aligned grid of 0.05 m cells covering 1 m ahead of the body centre and 0.4 m to either
    side (``config["heightmap"]["ahead_length"]`` and ``"ahead_half_width"``): the box the legs
    will meet, where ``E`` averages it with the free ground around the body. Entries 0-28,
    rewards, dynamics and episode ends are v0's, bit for bit.
    """

    _VERSION = 1
    _OBS_VERSION = 1


class HexCPGEnvV2(HexCPGEnv):
    """``HexCPG-v2``: ``HexCPG-v0`` (:class:`HexCPGEnv`, whose docstring is the manual) on the
    default physics, 120 Hz with 2 solver iterations of 4 PGS passes (v0: 240 Hz, 1 of 4). The
    observation, rewards and episode ends are v0's; the trajectories are the new physics'.
    ``config={"physics": ...}`` overrides it as in v0.
    """

    _VERSION = 2
    _OBS_VERSION = 0


class HexCPGEnvV3(HexCPGEnvV1):
    """``HexCPG-v3``: ``HexCPG-v1`` (the obstacle ahead ``H`` as the observation's entry 29) on
    ``HexCPG-v2``'s physics (:class:`HexCPGEnvV2`)."""

    _VERSION = 3
    _OBS_VERSION = 1
