"""``HexCPGRemote-v0`` and ``-v1``: ``HexCPG-v0`` and ``HexCPG-v1`` served by ``hexcpg serve``
(dm_env_rpc v1 over gRPC)."""

from __future__ import annotations

import json
import os
import pathlib
import shutil
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _core
from .env import OBS_BOUND, TASKS, check_action, draw_episode, reset_options

try:  # the extra hexcpg[server]
    import grpc
    from dm_env_rpc.v1 import connection as dm_connection
    from dm_env_rpc.v1 import dm_env_adaptor, dm_env_rpc_pb2, error, tensor_utils
except ImportError as _e:  # pragma: no cover - exercised only without the extra
    _IMPORT_ERROR: ImportError | None = _e
else:
    _IMPORT_ERROR = None

#: The info entries the server sends as observations ``info/<name>``.
INFO_KEYS = ("params", "fall_cause", "fell", "reached_goal", "progress", "cross_track", "reward_line_integral",
             "pose", "sim_time", "physics_steps", "ik_clamps", "max_joint_error", "roughness", "curvature_cmd",
             "episode_seed")
_POSE = ("x", "y", "z", "roll", "pitch", "yaw")
_INVALID_ARGUMENT = 3
#: The server's largest ``max_episode_steps``: no limit there.
_NO_LIMIT = 2**32 - 1


def _remote_errors(e: Exception) -> Exception:
    """A dm_env_rpc error as the exception the in-process env raises: ``ValueError`` for a bad
    argument (INVALID_ARGUMENT), ``RuntimeError`` naming the gRPC code otherwise, and
    ``ConnectionError`` for a lost connection."""
    if isinstance(e, error.DmEnvRpcError):
        if e.code == _INVALID_ARGUMENT:
            return ValueError(e.message)
        name = next((c.name for c in grpc.StatusCode if c.value[0] == e.code), str(e.code))
        return RuntimeError(f"hexcpg serve: {name}: {e.message}")
    if isinstance(e, grpc.RpcError):
        return ConnectionError(f"hexcpg serve: the connection failed: {e}")
    return e


def _unpack(t) -> Any:
    """A tensor's value: a scalar as a Python scalar, an array through dm_env_rpc's
    ``tensor_utils.unpack_tensor`` (a scalar read straight from its one-element payload is the
    same value, without unpack_tensor's per-call reshaping, which a step pays 17 times)."""
    if not t.shape:
        return getattr(t, t.WhichOneof("payload")).array[0]
    return tensor_utils.unpack_tensor(t)


def _setting(v: Any):
    """A Python setting as what dm_env_rpc packs: dicts (``robot``, ``config``) as JSON text,
    waypoints as a float64 ``(n, 2)`` array."""
    if isinstance(v, dict):
        return json.dumps(v)
    if isinstance(v, list):
        return np.asarray(v, dtype=np.float64)
    if isinstance(v, bool) or v is None:
        raise TypeError(f"a setting must be a number, string, dict or list, got {v!r}")
    if isinstance(v, (int, np.integer)):
        return np.int64(v)
    if isinstance(v, (float, np.floating)):
        return np.float64(v)
    return v


class RemoteEnv(gym.Env):
    r"""``HexCPG-v0`` running in a ``hexcpg serve`` process, reached over dm_env_rpc v1.

    The client is DeepMind's own (``dm_env_rpc.v1.connection``, ``dm_env_adaptor.create_world``
    and ``tensor_utils``): this class creates a world with the env's arguments as CreateWorld
    settings, joins it, and maps Gymnasium's ``reset``/``step`` onto Reset and Step. Spaces, rewards, episode ends and
    ``info`` are those of ``HexCPG-v0`` (see ``hexcpg.HexCPGEnv``); with the same seed and
    actions the observations and rewards are the same, bit for bit, because the random draws
    of ``reset`` are made here from ``np_random`` exactly as ``HexCPGEnv`` makes them and the
    server builds and simulates the episode with the same Rust code.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``address`` | required | ``"host:port"`` of a ``hexcpg serve`` |
    | ``task``, ``curvature``, ``path``, ``terrain``, ``obstacle_height``, ``density``, ``robot``, ``control_period``, ``joints``, ``config`` | as ``HexCPG-v0`` | the world's settings, checked by the server |
    | ``max_episode_steps`` | ``None`` | a time limit kept by the server (INTERRUPTED, ``truncated``); ``None``: none there, the registration's ``TimeLimit`` (200 steps) truncates, as for ``HexCPG-v0`` |
    | ``credentials`` | ``None`` | ``grpc.ssl_channel_credentials(...)`` for a server with TLS; ``None``: plaintext |
    | ``connect_timeout`` | ``10`` | seconds to wait for the server |

    A bad argument or action raises ``ValueError``/``TypeError`` naming it (the server's
    INVALID_ARGUMENT message); another server error raises ``RuntimeError`` with its gRPC code,
    a lost connection ``ConnectionError``. ``close()`` leaves and destroys the world.

    ## Version history
    | version | what |
    |---|---|
    | ``v0`` | ``HexCPG-v0`` over dm_env_rpc v1 |
    | ``v1`` | ``HexCPG-v1`` (:class:`RemoteEnvV1`: the world setting ``version`` 1, the observation's entry 29 the obstacle ahead ``H``) |
    | ``v2`` | ``HexCPG-v2`` (:class:`RemoteEnvV2`: ``version`` 2, v0 on the default 120 Hz physics) |
    | ``v3`` | ``HexCPG-v3`` (:class:`RemoteEnvV3`: ``version`` 3, v1 on the default 120 Hz physics) |
    """

    metadata = {"render_modes": [], "render_fps": 2}
    #: The env version (the world setting ``version``; ``HexCPG-v0``).
    _VERSION = 0
    #: The observation's version (``HexCPG-v0``'s 29 entries).
    _OBS_VERSION = 0

    def __init__(
        self,
        address: str,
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
        max_episode_steps: int | None = None,
        credentials: Any = None,
        connect_timeout: float = 10.0,
    ):
        if _IMPORT_ERROR is not None:
            raise ImportError("hexcpg.remote needs the extra hexcpg[server] (dm-env-rpc, grpcio): "
                              f"{_IMPORT_ERROR}")
        if not isinstance(address, str):
            raise TypeError(f"address must be 'host:port', got {type(address).__name__}")
        if not isinstance(task, str) or task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {task!r}")
        self.task = task
        self._defaults = dict(curvature=curvature, path=path, terrain=terrain, obstacle_height=obstacle_height,
                              density=density, robot=robot)
        settings = dict(self._defaults, task=task, control_period=control_period, joints=joints,
                        max_episode_steps=_NO_LIMIT if max_episode_steps is None else max_episode_steps)
        if self._VERSION:
            settings["version"] = self._VERSION
        if config is not None:
            if not isinstance(config, dict):
                raise TypeError(f"config must be a dict of EpisodeConfig overrides or None, got {type(config).__name__}")
            settings["config"] = config
        self.action_space = spaces.Box(-1.0, 1.0, (18,), np.float32)
        dim = _core.OBS_DIM_V1 if self._OBS_VERSION == 1 else _core.OBS_DIM
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (dim,), np.float32)
        self._world: str | None = None
        self._joined = False
        self._started = False
        if credentials is None:
            channel = grpc.insecure_channel(address)
        else:
            channel = grpc.secure_channel(address, credentials)
        try:
            grpc.channel_ready_future(channel).result(timeout=connect_timeout)
        except grpc.FutureTimeoutError:
            channel.close()
            raise ConnectionError(f"hexcpg serve: no server answered at {address} within {connect_timeout} s") from None
        self._channel = channel
        self._connection = dm_connection.Connection(channel)
        try:
            packed = {k: _setting(v) for k, v in settings.items()}
            self._world = dm_env_adaptor.create_world(self._connection, packed)
            specs = self._connection.send(dm_env_rpc_pb2.JoinWorldRequest(world_name=self._world)).specs
            self._joined = True
        except Exception as e:
            self.close()
            raise _remote_errors(e) from None
        # Every observation is requested at every step (the info dict holds them all); they are
        # unpacked with dm_env_rpc's tensor_utils by their names in the world's specs.
        self._obs_uids = {spec.name: uid for uid, spec in specs.observations.items()}
        self._requested = sorted(self._obs_uids.values())
        self._action_uid = next(uid for uid, spec in specs.actions.items() if spec.name == "action")
        self.metadata = dict(self.metadata, render_fps=max(1, round(1.0 / float(control_period))))

    @property
    def world_name(self) -> str | None:
        """The server's name of this env's world."""
        return self._world

    def _send_step(self, actions: dict) -> tuple[int, dict]:
        r = self._connection.send(dm_env_rpc_pb2.StepRequest(actions=actions, requested_observations=self._requested))
        return r.state, {name: _unpack(r.observations[uid]) for name, uid in self._obs_uids.items()}

    def _info(self, obs: dict) -> dict:
        info = {k: obs[f"info/{k}"] for k in INFO_KEYS}
        info["pose"] = {k: float(x) for k, x in zip(_POSE, info["pose"])}
        info["fall_cause"] = str(info["fall_cause"]) or None
        for k in ("fell", "reached_goal"):
            info[k] = bool(info[k])
        for k in ("physics_steps", "ik_clamps", "episode_seed"):
            info[k] = int(info[k])
        for k in ("progress", "cross_track", "reward_line_integral", "sim_time", "max_joint_error", "roughness",
                  "curvature_cmd"):
            info[k] = float(info[k])
        return info

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if not self._joined:
            raise gym.error.ClosedEnvironmentError("the env is closed")
        opts = reset_options(self._defaults, options)
        super().reset(seed=seed)
        ep_seed, exact, resolved = draw_episode(self.task, opts, self.np_random)
        settings = {"episode_seed": np.uint64(ep_seed)}
        if exact is not None:
            settings["config_json"] = exact
        else:
            settings.update({k: _setting(v) for k, v in resolved.items()})
        try:
            self._connection.send(dm_env_rpc_pb2.ResetRequest(
                settings={k: tensor_utils.pack_tensor(v) for k, v in settings.items()}))
            _, obs = self._send_step({})  # begins the sequence: the first observation
        except Exception as e:
            raise _remote_errors(e) from None
        self._started = True
        return obs["observation"], {"episode_seed": ep_seed}

    def step(self, action):
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        # Finite values outside [-1, 1] are clipped, as HexCPGEnv clips them; float32 is the
        # action space's dtype (a float64 action loses its extra bits on the wire).
        a = np.clip(check_action(action), -1.0, 1.0).astype(np.float32)
        try:
            state, obs = self._send_step({self._action_uid: tensor_utils.pack_tensor(a)})
        except Exception as e:
            raise _remote_errors(e) from None
        terminated = state == dm_env_rpc_pb2.EnvironmentStateType.TERMINATED
        truncated = state == dm_env_rpc_pb2.EnvironmentStateType.INTERRUPTED
        if terminated or truncated:
            self._started = False
        return obs["observation"], float(obs["reward"]), bool(terminated), bool(truncated), self._info(obs)

    def close(self):
        """Leaves and destroys the world and closes the connection."""
        try:
            if self._joined:
                self._joined = False
                self._connection.send(dm_env_rpc_pb2.LeaveWorldRequest())
            if self._world is not None:
                self._connection.send(dm_env_rpc_pb2.DestroyWorldRequest(world_name=self._world))
        except Exception:  # noqa: BLE001 - a server already gone has nothing left to destroy
            pass
        self._world = None
        if getattr(self, "_connection", None) is not None:
            self._connection.close()
            self._connection = None
        if getattr(self, "_channel", None) is not None:
            self._channel.close()
            self._channel = None


class RemoteEnvV1(RemoteEnv):
    """``HexCPGRemote-v1``: ``HexCPG-v1`` (the obstacle ahead ``H`` as the observation's entry 29)
    in a ``hexcpg serve``; otherwise :class:`RemoteEnv`."""

    _VERSION = 1
    _OBS_VERSION = 1


class RemoteEnvV2(RemoteEnv):
    """``HexCPGRemote-v2``: ``HexCPG-v2`` (v0 on the default physics) in a ``hexcpg serve``;
    otherwise :class:`RemoteEnv`."""

    _VERSION = 2
    _OBS_VERSION = 0


class RemoteEnvV3(RemoteEnv):
    """``HexCPGRemote-v3``: ``HexCPG-v3`` (v1 on the default physics) in a ``hexcpg serve``;
    otherwise :class:`RemoteEnv`."""

    _VERSION = 3
    _OBS_VERSION = 1


def find_binary() -> str:
    """The ``hexcpg`` program: ``$HEXCPG_BIN`` when set, else the repository's
    ``target/release/hexcpg`` beside this package (an editable install from a checkout), else
    ``hexcpg`` on ``PATH``. Absolute, so it works from any working directory; ``ValueError``
    when none exists."""
    env = os.environ.get("HEXCPG_BIN")
    if env:
        return env
    built = pathlib.Path(__file__).resolve().parents[2] / "target" / "release" / "hexcpg"
    if built.is_file():
        return str(built)
    found = shutil.which("hexcpg")
    if found:
        return found
    raise ValueError(f"binary: no hexcpg program: set HEXCPG_BIN, build {built} with `cargo build --release`, "
                     f"or put hexcpg on PATH")


class LocalServer:
    """A ``hexcpg serve`` process on a free loopback port, for the life of a ``with`` block
    (tests, scripts, notebooks)::

        with LocalServer(None, "--threads", "2") as server:
            env = RemoteEnv(server.address, terrain="obstacles")

    ``binary`` is the ``hexcpg`` program; ``None`` (the default) finds it as
    :func:`find_binary` does, from any working directory. Further arguments go to
    ``hexcpg serve``. Leaving the block stops the server (SIGTERM, then SIGKILL after
    ``stop_timeout`` seconds). A binary that does not exist is a ``ValueError`` naming it.
    """

    def __init__(self, binary: str | os.PathLike | None = None, *args: str, start_timeout: float = 30.0,
                 stop_timeout: float = 10.0):
        self.binary = find_binary() if binary is None else os.fspath(binary)
        if shutil.which(self.binary) is None:
            raise ValueError(f"binary: no hexcpg program at {self.binary!r} (build it with "
                             f"`cargo build --release`, or pass its path)")
        self.args = [str(a) for a in args]
        self.start_timeout = start_timeout
        self.stop_timeout = stop_timeout
        self.address: str | None = None
        self.process = None

    def __enter__(self) -> LocalServer:
        import subprocess
        import threading

        self.process = subprocess.Popen([self.binary, "serve", "--listen", "127.0.0.1:0", *self.args],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line: list[str] = []
        reader = threading.Thread(target=lambda: line.append(self.process.stdout.readline()), daemon=True)
        reader.start()
        reader.join(self.start_timeout)
        prefix = "hexcpg serve: listening on "
        if not line or not line[0].startswith(prefix):
            self.__exit__(None, None, None)
            err = self.process.stderr.read() if self.process.stderr else ""
            raise RuntimeError(f"hexcpg serve did not start within {self.start_timeout} s: {err.strip()}")
        self.address = line[0][len(prefix):].strip()
        return self

    @property
    def pid(self) -> int:
        """The server's process id."""
        return self.process.pid

    def rss_bytes(self) -> int:
        """The server's resident memory (Linux: ``/proc/PID/status``)."""
        with open(f"/proc/{self.process.pid}/status") as f:
            for row in f:
                if row.startswith("VmRSS:"):
                    return int(row.split()[1]) * 1024
        raise RuntimeError("VmRSS not found")

    def __exit__(self, *exc) -> None:
        import subprocess

        p = self.process
        if p is None or p.poll() is not None:
            return
        p.terminate()
        try:
            p.wait(self.stop_timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
        for s in (p.stdout, p.stderr):
            if s is not None:
                s.close()
