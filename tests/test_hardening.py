"""Hardening: the inputs that used to escape as a stray exception type, hostile arguments to every
``_core`` entry point, a Rust panic arriving as a Python exception, bounded cost, and threads."""

import subprocess
import sys
import textwrap
import threading

import gymnasium
import numpy as np
import pytest

import hexcpg
from hexcpg import _core
from hexcpg.env import HexCPGEnv


# -- the cases of issue 18, each a clean error naming the argument ---------------------------------

@pytest.mark.parametrize("kwargs, name", [
    (dict(control_period=0), "control_period"),
    (dict(control_period=1e-320), "control_period"),
    (dict(control_period="0.5"), "control_period"),
    (dict(control_period=float("inf")), "control_period"),
    (dict(task="path", path=-1), "path"),
    (dict(task="path", path=4), "path"),
    (dict(task="path", path=[[0, 0], [1e300, 0]]), "waypoints"),
    (dict(task="path", path=[[0, 0], [150, 150], [-150, 150], [150, -150], [-150, -150]] * 3), "waypoints"),
    (dict(density=None), "density"),
    (dict(obstacle_height="high"), "obstacle_height"),
    (dict(curvature=[1]), "curvature"),
    (dict(robot=3), "robot"),
    (dict(config=[1, 2]), "config"),
    (dict(joints=None), "joints"),
    (dict(task="path", terrain="course", path=[[0, 0], [200, 200]], density=20.0), "density"),
])
def test_bad_constructor_arguments_name_the_argument(kwargs, name):
    with pytest.raises((ValueError, TypeError)) as e:
        HexCPGEnv(**kwargs)
    assert name in str(e.value), str(e.value)


def test_step_and_summary_before_reset_say_reset_needed():
    env = HexCPGEnv()
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(18))
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.summary()
    assert env.render() is None


def test_bad_reset_options_and_seeds():
    env = HexCPGEnv(task="path")
    with pytest.raises(TypeError, match="options"):
        env.reset(options=5)
    with pytest.raises(ValueError, match="path"):
        env.reset(options={"path": 0})
    with pytest.raises(ValueError, match="episode_seed"):
        env.reset(options={"episode_seed": -1})
    with pytest.raises(gymnasium.error.Error):
        env.reset(seed=-3)


def test_vector_and_sb3_arguments_are_bounded():
    from hexcpg.sb3 import HexCPGSB3VecEnv

    for cls in (hexcpg.HexCPGVectorEnv, HexCPGSB3VecEnv):
        with pytest.raises(ValueError, match="threads"):
            cls(num_envs=1, threads=10**9)
        with pytest.raises(ValueError, match="num_envs"):
            cls(num_envs=10**7)
        with pytest.raises(TypeError, match="num_envs"):
            cls(num_envs=float("inf"))
        with pytest.raises(ValueError, match="max_episode_steps"):
            cls(num_envs=1, max_episode_steps=0)
    vec = hexcpg.HexCPGVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=[1])
    with pytest.raises(TypeError, match="seed"):
        vec.reset(seed="1")
    venv = HexCPGSB3VecEnv(num_envs=2)
    with pytest.raises(ValueError, match="seed"):
        venv.seed(-1)


def test_a_million_waypoints_are_refused_at_once():
    wp = np.stack([np.linspace(0, 100, 1_000_000), np.zeros(1_000_000)], axis=1)
    with pytest.raises(ValueError, match="waypoints"):
        HexCPGEnv(task="path", path=wp)
    assert _core.MAX_WAYPOINTS == 10_000 and _core.MAX_PATH_LENGTH_M == 1000.0


# -- a panic is an exception, never an abort ------------------------------------------------------

def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=600)


def test_a_rust_panic_arrives_as_runtime_error_and_the_interpreter_goes_on():
    r = _run("""
        from hexcpg import _core
        try:
            _core._panic_for_tests("deliberate")
        except RuntimeError as e:
            assert "internal error" in str(e) and "deliberate" in str(e), e
            print("caught")
        env_ok = _core.EpisodeHandle(0, _core.default_config_json()).observe().shape
        print("alive", env_ok)
    """)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "caught" in r.stdout and "alive (29,)" in r.stdout


HOSTILE_CORE = r"""
import inspect, json, random, sys
import numpy as np
from hexcpg import _core

pool = [None, True, -1, 0, 3, 2**64, 2**70, -2**63, float("nan"), float("inf"), -1e300, 1e-320, "", "{",
        "standard", "nonflat", "[]", '{"k_e": 1e9}', "x" * 50, [], [1, 2], [[1e300, 0], [0, 0]], [-1] * 3,
        np.zeros(0), np.zeros(18), np.full(18, np.nan), np.zeros((0, 29)), np.full((2, 29), np.inf),
        np.zeros((2, 18)), np.zeros((3, 9)), np.zeros((1, 29), dtype=np.float32), {}, {"a": 1}, b"\x00",
        object()]
rng = random.Random(18)
allowed = (ValueError, TypeError, OverflowError)
counts = {"ok": 0, "rejected": 0}
bad = []

def call(name, f):
    for _ in range(60):
        args = [rng.choice(pool) for _ in range(rng.randint(0, 4))]
        try:
            f(*args)
            counts["ok"] += 1
        except allowed:
            counts["rejected"] += 1
        except BaseException as e:  # PanicException derives from BaseException
            bad.append(f"{name}{tuple(map(repr, args))}: {type(e).__name__}: {e}"[:300])

skip = {"_panic_for_tests", "GeneticAlgorithm", "GASweep"}
for name, obj in sorted(vars(_core).items()):
    if name.startswith("__") or name in skip or not callable(obj):
        continue
    call(name, obj)

# Methods of live objects.
cfg = _core.default_config_json()
objects = {
    "EpisodeHandle": _core.EpisodeHandle(0, cfg),
    "BatchHandle": _core.BatchHandle([0, 1], [cfg, cfg], 1),
    "PgmCore": _core.PgmCore(None),
    "TripodCore": _core.TripodCore("tripod"),
    "MeteredBatch": _core.MeteredBatch([0], [cfg], [2], 1),
}
for cname, o in objects.items():
    for mname, m in inspect.getmembers(o, callable):
        if not mname.startswith("_"):
            call(f"{cname}.{mname}", m)
print(json.dumps({"counts": counts, "bad": bad}))
"""


def test_every_core_entry_point_survives_hostile_arguments():
    r = _run(HOSTILE_CORE)
    assert r.returncode == 0, f"interpreter died (rc {r.returncode}): {r.stderr[-3000:]}"
    import json

    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert not out["bad"], "\n".join(out["bad"][:10])
    assert out["counts"]["rejected"] > 500, out["counts"]


# -- threads -------------------------------------------------------------------------------------

def _walk(env, n, action):
    obs = []
    for _ in range(n):
        o, *_ = env.step(action)
        obs.append(o)
    return np.array(obs)


def test_threads_stepping_their_own_envs_match_a_sequential_run():
    action = HexCPGEnv().params_to_action(_core.gait_params("tripod"))
    seeds = [3, 4, 5]

    def fresh(s):
        e = HexCPGEnv(task="path", path=2, terrain="course")
        e.reset(seed=s)
        return e

    sequential = [_walk(fresh(s), 6, action) for s in seeds]
    envs = [fresh(s) for s in seeds]
    out = [None] * len(seeds)

    def work(i):
        out[i] = _walk(envs[i], 6, action)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(seeds))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(sequential, out):
        assert np.array_equal(a, b)


def test_one_env_shared_by_two_threads_serialises_its_steps():
    action = HexCPGEnv().params_to_action(_core.gait_params("tripod"))
    shared = HexCPGEnv()
    shared.reset(seed=7)
    errors = []

    def work():
        try:
            _walk(shared, 5, action)
        except Exception as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    alone = HexCPGEnv()
    alone.reset(seed=7)
    last = _walk(alone, 10, action)[-1]
    # Ten whole periods, one after another: the same state as ten steps on one thread.
    assert shared.summary()["sim_seconds"] == alone.summary()["sim_seconds"]
    assert np.array_equal(shared._ep.observe(), last)


def test_cli_refuses_a_path_of_hundreds_of_km(tmp_path):
    """Before: accepted with an 18-million-second time limit. Now: the path bounds."""
    from pathlib import Path

    exe = Path(__file__).resolve().parent.parent / "target" / "release" / "hexcpg"
    far = tmp_path / "far.json"
    far.write_text('{"waypoints": [[0, 0], [300000, 0], [300000, 300000]]}')
    r = subprocess.run([str(exe), "evaluate", "--path", str(far), "--runs", "1"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stderr.startswith("error:") and "waypoints" in r.stderr, r.stderr
    long = tmp_path / "long.json"
    long.write_text('{"waypoints": ' + str([[0, 0]] + [[150 * (i % 2), 10 * i] for i in range(1, 20)]) + "}")
    r = subprocess.run([str(exe), "evaluate", "--path", str(long), "--runs", "1"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "1000 m" in r.stderr, r.stderr
