"""``hexcpg serve`` tested as its clients use it: dm_env_rpc's own compliance suite and dm_env's
``EnvironmentTestMixin`` through the official client, Gymnasium's checker on ``RemoteEnv``,
bit-identity against the in-process env, and every malformed request answered in-band with its
code and a message naming the field. Servers run on free loopback ports and stop at the end."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import grpc
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils
from dm_env_rpc.v1 import connection as dm_connection
from dm_env_rpc.v1 import dm_env_adaptor, dm_env_rpc_pb2 as pb, error, tensor_utils
from dm_env_rpc.v1.compliance import create_destroy_world, join_leave_world, reset, reset_world, step
from gymnasium.utils.env_checker import check_env

import hexcpg
from hexcpg.remote import LocalServer, RemoteEnv

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release" / "hexcpg"
SERVER: LocalServer | None = None


def setUpModule():  # noqa: N802 - the unittest name, which pytest calls for the whole module
    global SERVER
    SERVER = LocalServer(BIN, "--threads", "2", "--max-worlds", "64").__enter__()


def tearDownModule():  # noqa: N802
    SERVER.__exit__(None, None, None)


def connect(address: str | None = None) -> dm_connection.Connection:
    return dm_connection.Connection(grpc.insecure_channel(address or SERVER.address))


def pack(v):
    return tensor_utils.pack_tensor(v)


def create(conn, **settings) -> str:
    return conn.send(pb.CreateWorldRequest(settings={k: pack(v) for k, v in settings.items()})).world_name


class _World(absltest.TestCase):
    """A fresh connection and world per test, destroyed afterwards."""

    def setUp(self):
        super().setUp()
        self._connection = connect()
        self._world_name = create(self._connection, terrain="obstacles")

    def tearDown(self):
        super().tearDown()
        try:
            self._connection.send(pb.LeaveWorldRequest())
            self._connection.send(pb.DestroyWorldRequest(world_name=self._world_name))
        finally:
            self._connection.close()

    @property
    def connection(self):
        return self._connection

    @property
    def world_name(self):
        return self._world_name


# -- dm_env_rpc's compliance suite: all five classes -------------------------------------------

class CreateDestroyWorldTest(create_destroy_world.CreateDestroyWorld):
    has_multiple_world_support = True

    def setUp(self):
        super().setUp()
        self._connection = connect()

    def tearDown(self):
        self._connection.close()
        super().tearDown()

    @property
    def connection(self):
        return self._connection

    @property
    def required_world_settings(self):
        return {}

    @property
    def invalid_world_settings(self):
        return {"terrain": pack("lava"), "obstacle_height": pack(1.0), "density": pack("many"),
                "task": pack(3), "robot": pack("tall"), "control_period": pack(0.0),
                "max_episode_steps": pack(0), "config": pack("{not json"), "unknown_setting": pack(1)}


class JoinLeaveWorldTest(_World, join_leave_world.JoinLeaveWorld):
    @property
    def invalid_join_settings(self):
        return {"terrain": pack("flat")}


class ResetWorldTest(_World, reset_world.ResetWorld):
    pass


class ResetTest(_World, reset.Reset):
    def join_world(self):
        return self.connection.send(pb.JoinWorldRequest(world_name=self.world_name)).specs


class StepTest(_World, step.Step):
    def setUp(self):
        super().setUp()
        self._specs = self.connection.send(pb.JoinWorldRequest(world_name=self.world_name)).specs

    @property
    def specs(self):
        return self._specs


# -- dm_env's contract on the official adaptor --------------------------------------------------

class DmEnvAdaptorTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        self._connection = connect()
        # Short sequences, so the mixin sees LAST and the FIRST after it.
        env, self._world_name = dm_env_adaptor.create_and_join_world(
            self._connection, create_world_settings={"max_episode_steps": np.int64(7)}, join_world_settings={})
        return env

    def tearDown(self):
        super().tearDown()  # closes the adaptor (LeaveWorld)
        self._connection.send(pb.DestroyWorldRequest(world_name=self._world_name))
        self._connection.close()

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        for _ in range(20):
            yield {"action": rng.uniform(-1, 1, 18).astype(np.float32)}


# -- Gymnasium ----------------------------------------------------------------------------------

def test_check_env_passes_on_remote_env_with_warnings_as_errors():
    env = RemoteEnv(SERVER.address, task="path", terrain="obstacles")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_gymnasium_make_reaches_the_server_and_close_destroys_the_world():
    import gymnasium
    env = gymnasium.make("HexCPGRemote-v0", address=SERVER.address, terrain="course", task="path", path=1)
    obs, info = env.reset(seed=3)
    assert obs.shape == (29,) and obs.dtype == np.float32 and "episode_seed" in info
    name = env.unwrapped.world_name
    env.close()
    with connect() as conn, pytest.raises(error.DmEnvRpcError) as e:
        conn.send(pb.JoinWorldRequest(world_name=name))
    assert e.value.code == grpc.StatusCode.NOT_FOUND.value[0]


# Random actions around the tripod (uniform within +-0.2 of its action), so that episodes walk
# for a while instead of falling in the first steps.
TRIPOD = hexcpg._core.params_to_action(hexcpg._core.gait_params("tripod"))


def _episode(env, seed: int, limit: int = 200):
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    rows = [(obs.tobytes(), None, None, None, info["episode_seed"])]
    for _ in range(limit):
        a = np.clip(TRIPOD + rng.uniform(-0.2, 0.2, 18), -1, 1).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        rows.append((obs.tobytes(), r, term, info["fall_cause"], info["params"].tobytes(), info["progress"],
                     info["pose"], info["reached_goal"], info["sim_time"]))
        if term or trunc:
            break
    return rows


@pytest.mark.parametrize("path", [1, 2, 3])
def test_remote_is_bit_identical_to_in_process_on_course_episodes(path):
    kw = dict(task="path", terrain="course", path=path)
    local = hexcpg.HexCPGEnv(**kw)
    remote = RemoteEnv(SERVER.address, **kw)
    try:
        a, b = _episode(local, 100 + path), _episode(remote, 100 + path)
    finally:
        remote.close()
    assert len(a) == len(b) > 10
    assert a == b


def test_remote_v1_is_in_process_v1_bit_for_bit_and_its_spec_has_30_entries():
    from hexcpg.remote import RemoteEnvV1

    kw = dict(task="path", terrain="course", path=2)
    local = hexcpg.HexCPGEnvV1(**kw)
    remote = RemoteEnvV1(SERVER.address, **kw)
    try:
        assert remote.observation_space == local.observation_space
        assert remote.observation_space.shape == (30,)
        a, b = _episode(local, 7, limit=60), _episode(remote, 7, limit=60)
    finally:
        remote.close()
    assert len(a) == len(b) > 10
    assert a == b
    with connect() as conn:
        world = conn.send(pb.CreateWorldRequest(settings={"version": tensor_utils.pack_tensor(np.int64(1))})).world_name
        specs = conn.send(pb.JoinWorldRequest(world_name=world)).specs
        obs = next(sp for sp in specs.observations.values() if sp.name == "observation")
        assert list(obs.shape) == [30]
        conn.send(pb.LeaveWorldRequest())
        conn.send(pb.DestroyWorldRequest(world_name=world))
        with pytest.raises(error.DmEnvRpcError) as e:
            conn.send(pb.CreateWorldRequest(settings={"version": tensor_utils.pack_tensor(np.int64(4))}))
        assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT.value[0] and "version" in e.value.message


@pytest.mark.parametrize("version", [2, 3])
def test_remote_v2_and_v3_are_in_process_bit_for_bit_on_the_default_physics(version):
    from hexcpg import remote

    kw = dict(task="path", terrain="course", path=1)
    local = getattr(hexcpg, f"HexCPGEnvV{version}")(**kw)
    far = getattr(remote, f"RemoteEnvV{version}")(SERVER.address, **kw)
    try:
        assert far.observation_space == local.observation_space
        a, b = _episode(local, 11, limit=40), _episode(far, 11, limit=40)
    finally:
        far.close()
    assert len(a) == len(b) > 10
    assert a == b
    v0 = _episode(hexcpg.HexCPGEnvV1(**kw) if version == 3 else hexcpg.HexCPGEnv(**kw), 11, limit=40)
    assert v0 != a, "the version's physics reaches the server's episodes"


def test_remote_reset_options_and_random_draws_match_in_process():
    kw = dict(terrain="random", curvature="random")
    local = hexcpg.HexCPGEnv(**kw)
    remote = RemoteEnv(SERVER.address, **kw)
    try:
        for seed in range(4):
            assert _episode(local, seed, 5) == _episode(remote, seed, 5)
        opts = {"terrain": "obstacles", "obstacle_height": 0.1, "robot": "weak-leg", "density": 3.0}
        o1, _ = local.reset(seed=9, options=opts)
        o2, _ = remote.reset(seed=9, options=opts)
        assert o1.tobytes() == o2.tobytes()
        with pytest.raises(ValueError, match="obstacle_height"):
            remote.reset(options={"obstacle_height": 0.5})
        with pytest.raises(ValueError, match="unknown reset options"):
            remote.reset(options={"gravity": 1})
    finally:
        remote.close()


def test_remote_env_errors_are_value_errors_naming_the_argument():
    with pytest.raises(ValueError, match="terrain"):
        RemoteEnv(SERVER.address, terrain="lava")
    with pytest.raises(ValueError, match="config.physics: unknown key"):
        RemoteEnv(SERVER.address, config={"physics": {"warp": 1}})
    env = RemoteEnv(SERVER.address)
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match="action"):
            env.step(np.full(18, np.nan))
        with pytest.raises(ValueError, match="shape"):
            env.step(np.zeros(17))
        env.step(np.zeros(18, np.float32))  # the world still steps
    finally:
        env.close()
    with pytest.raises(ConnectionError):
        RemoteEnv("127.0.0.1:1", connect_timeout=0.5)


# -- malformed requests on a raw stream ---------------------------------------------------------

def _code_of(name: str) -> int:
    return getattr(grpc.StatusCode, name).value[0]


def _expect(conn, request, code: str, *words: str):
    with pytest.raises(error.DmEnvRpcError) as e:
        conn.send(request)
    assert e.value.code == _code_of(code), (request, e.value)
    for w in words:
        assert w in e.value.message, (w, e.value.message)


def test_each_malformed_request_gets_its_code_and_message_then_a_good_world_steps():
    with LocalServer(BIN, "--max-worlds", "2", "--max-message-bytes", "65536", "--threads", "1") as small:
        conn = connect(small.address)
        step_req = pb.StepRequest(actions={1: pack(np.zeros(18, np.float32))}, requested_observations=[1])
        _expect(conn, step_req, "FAILED_PRECONDITION", "join")
        _expect(conn, pb.ResetRequest(), "FAILED_PRECONDITION", "join")
        _expect(conn, pb.JoinWorldRequest(world_name="nope"), "NOT_FOUND", "nope")
        _expect(conn, pb.DestroyWorldRequest(world_name="nope"), "NOT_FOUND", "nope")
        _expect(conn, pb.ResetWorldRequest(world_name="nope"), "NOT_FOUND", "nope")
        bad_settings = [
            ({"gravity": pack(1.0)}, "unknown world setting", "gravity"),
            ({"terrain": pack("lava")}, "terrain", "flat"),
            ({"obstacle_height": pack(0.5)}, "terrain.obstacle_height", "0.15"),
            ({"density": pack(np.nan)}, "density"),
            ({"max_episode_steps": pack(np.int64(0))}, "max_episode_steps", "[1,"),
            ({"path": pack(np.int64(9)), "task": pack("path")}, "path", "[1, 3]"),
            ({"robot": pack("{\"wings\": 2}")}, "robot", "wings"),
        ]
        for settings, *words in bad_settings:
            _expect(conn, pb.CreateWorldRequest(settings=settings), "INVALID_ARGUMENT", *words)
        world = create(conn, terrain="obstacles")
        conn.send(pb.JoinWorldRequest(world_name=world))
        _expect(conn, pb.JoinWorldRequest(world_name=world), "FAILED_PRECONDITION", "already joined")
        other = connect(small.address)
        _expect(other, pb.JoinWorldRequest(world_name=world), "FAILED_PRECONDITION", "already joined")
        _expect(other, pb.DestroyWorldRequest(world_name=world), "FAILED_PRECONDITION", "joined")
        conn.send(pb.StepRequest())  # the first step begins the sequence
        bad_actions = [
            (pack(np.zeros(18, np.float64)), "float32"),
            (pack(np.zeros(19, np.float32)), "shape [18]"),
            (pack(np.full(18, 1.5, np.float32)), "action[0] = 1.5", "[-1, 1]"),
            (pack(np.full(18, np.nan, np.float32)), "action[0] = NaN"),
            (pack(np.zeros((18, 1), np.float32)), "shape [18]"),
        ]
        for tensor, *words in bad_actions:
            _expect(conn, pb.StepRequest(actions={1: tensor}), "INVALID_ARGUMENT", *words)
        _expect(conn, pb.StepRequest(actions={7: pack(np.float32(0))}), "INVALID_ARGUMENT", "unknown action uid 7")
        _expect(conn, pb.StepRequest(requested_observations=[99]), "INVALID_ARGUMENT", "99")
        _expect(conn, pb.ResetRequest(settings={"seed": pack("x")}), "INVALID_ARGUMENT", "seed")
        _expect(conn, pb.ResetRequest(settings={"nope": pack(1)}), "INVALID_ARGUMENT", "unknown reset setting")
        # Past --max-worlds.
        create(other)
        _expect(other, pb.CreateWorldRequest(), "RESOURCE_EXHAUSTED", "--max-worlds")
        # The world still steps, after all of that.
        r = conn.send(step_req)
        assert r.state == pb.EnvironmentStateType.RUNNING
        assert tensor_utils.unpack_tensor(r.observations[1]).shape == (29,)
        # A message over --max-message-bytes ends its own stream with RESOURCE_EXHAUSTED ...
        big = pb.CreateWorldRequest(settings={"path": pack(np.zeros((10_000, 2)))})
        with pytest.raises(grpc.RpcError) as e:
            other.send(big)
        assert e.value.code() == grpc.StatusCode.RESOURCE_EXHAUSTED
        # ... and no other.
        assert conn.send(step_req).state == pb.EnvironmentStateType.RUNNING
        conn.close()
        other.close()


def test_a_step_holds_the_parameters_when_no_action_is_sent_and_states_follow_the_sequence():
    conn = connect()
    world = create(conn, max_episode_steps=np.int64(3), control_period=0.25)
    conn.send(pb.JoinWorldRequest(world_name=world))
    states = [conn.send(pb.StepRequest(requested_observations=[2])).state for _ in range(5)]
    S = pb.EnvironmentStateType
    # FIRST (running), 2 running, INTERRUPTED at 3 steps, then a new sequence begins.
    assert states == [S.RUNNING, S.RUNNING, S.RUNNING, S.INTERRUPTED, S.RUNNING]
    conn.send(pb.LeaveWorldRequest())
    conn.send(pb.DestroyWorldRequest(world_name=world))
    conn.close()


def test_specs_name_the_info_entries_and_bounds_hold():
    with connect() as conn:
        world = create(conn)
        specs = conn.send(pb.JoinWorldRequest(world_name=world)).specs
        names = {s.name for s in specs.observations.values()}
        assert {"observation", "reward", "info/fall_cause", "info/params", "info/progress",
                "info/cross_track"} <= names
        act = specs.actions[1]
        assert act.name == "action" and list(act.shape) == [18] and act.dtype == pb.DataType.FLOAT
        obs = next(s for s in specs.observations.values() if s.name == "observation")
        assert list(obs.shape) == [29] and math.isclose(obs.max.floats.array[0], hexcpg.env.OBS_BOUND)
        conn.send(pb.LeaveWorldRequest())
        conn.send(pb.DestroyWorldRequest(world_name=world))


def test_load_and_fault_loops(tmp_path):
    """scripts/load_server.py at its full size: 32 concurrent clients x 200 steps, a client
    killed with SIGKILL mid-episode, 1,000 create/join/leave/destroy cycles."""
    import subprocess
    import sys
    out = tmp_path / "load.json"
    p = subprocess.run([sys.executable, str(ROOT / "scripts" / "load_server.py"), "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout + p.stderr
    r = json.loads(out.read_text())
    assert r["concurrent"]["errors"] == 0 and r["concurrent"]["steps"] == 32 * 200
    assert r["sigkill"]["next_client_steps"] > 0
    assert r["sigkill"]["worlds_after"] == r["sigkill"]["worlds_before"]
    assert r["cycles"]["cycles"] == 1000 and r["cycles"]["rss_growth_mib"] <= 10.0
    assert r["passed"] is True


@pytest.mark.parametrize("args, words", [
    (["--listen", "0.0.0.0:0"], ["--listen", "not a loopback address", "--insecure"]),
    (["--listen", "localhost"], ["--listen", "IP:PORT"]),
    (["--max-worlds", "0"], ["--max-worlds", "[1, 100000]"]),
    (["--threads", "9999"], ["--threads"]),
    (["--max-message-bytes", "10"], ["--max-message-bytes"]),
    (["--idle-timeout=-1"], ["--idle-timeout"]),
    (["--tls-cert", "/nonexistent.pem", "--tls-key", "/nonexistent.key"], ["--tls-cert", "/nonexistent.pem"]),
])
def test_bad_serve_flags_are_one_error_line_and_exit_2(args, words):
    import subprocess
    p = subprocess.run([str(BIN), "serve", *args], capture_output=True, text=True, timeout=30)
    assert p.returncode == 2, (p.stdout, p.stderr)
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error:"), p.stderr
    for w in words:
        assert w in p.stderr, (w, p.stderr)
