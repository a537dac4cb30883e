"""The PGM: ``hexcpg.PGMPolicy`` (stable-baselines3-style ``predict``) driving ``HexCPG-v0``,
``hexcpg train`` / ``hexcpg evaluate`` through the CLI, and exact replay of the evaluation's
episodes from Python (``hexcpg._core.evaluation_episodes``)."""

import json
import pathlib
import subprocess

import gymnasium
import numpy as np
import pytest

import hexcpg
from hexcpg import _core

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release" / "hexcpg"


def run(*args, check=True):
    p = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A tiny GA dataset (hexcpg ga) and a PGM trained on it (hexcpg train)."""
    d = tmp_path_factory.mktemp("pgm")
    ds = d / "ds.json"
    run("ga", "--heights", "0,0.05", "--curvatures", "0,0.4", "--population", "6", "--generations", "2",
        "--fields", "1", "--seconds", "3", "--out", ds, "--quiet")
    model = d / "model.json"
    run("train", "--dataset", ds, "--out", model, "--epochs", "150")
    return ds, model


def test_a_model_on_the_obstacle_ahead_reads_v1_observations(files, tmp_path):
    """``hexcpg train --descriptor obstacle-ahead``: the terrain input is labelled by the GA run's
    obstacle height (the normalisation's range is the dataset's heights) and the policy reads
    ``H`` from entry 29 of ``HexCPG-v1``'s observation; a v0 observation is refused."""
    model = tmp_path / "h.json"
    run("train", "--dataset", files[0], "--out", model, "--epochs", "150", "--descriptor", "obstacle-ahead")
    m = json.loads(model.read_text())
    assert m["report"]["config"]["descriptor"] == "obstacle-ahead"
    assert (m["normalisation"]["min"][0], m["normalisation"]["max"][0]) == (0.0, 0.05)
    p = hexcpg.PGMPolicy(model)
    env = hexcpg.HexCPGEnvV1(task="path", path=2, terrain="course")
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match=r"obstacle ahead H.*\(n, 30\)"):
        p.predict(obs[:29])
    a, _ = p.predict(obs)
    assert a.shape == (18,)
    # The input is H, not E: changing E leaves every decision as it was, changing H moves one.
    rows = np.tile(obs, (2, 1)).astype(np.float64)
    rows[1, _core.OBS_ROUGHNESS] += 0.05
    d = p.distribution(rows)
    assert d[0] == d[1]
    rows[1, _core.OBS_ROUGHNESS] = rows[0, _core.OBS_ROUGHNESS]
    rows[1, _core.OBS_OBSTACLE_AHEAD] = 0.05 - rows[0, _core.OBS_OBSTACLE_AHEAD]
    d = p.distribution(rows)
    assert d[0] != d[1]
    # The shipped model (on E) takes either version's observation.
    default = hexcpg.PGMPolicy.default()
    np.testing.assert_array_equal(default.predict(obs)[0], default.predict(obs[:29])[0])
    with pytest.raises(ValueError, match="HexCPG-v1"):
        default.predict(np.zeros(31))


@pytest.fixture(scope="module")
def policy(files):
    return hexcpg.PGMPolicy(files[1])


def test_policy_drives_the_path_task(policy):
    env = gymnasium.make("HexCPG-v0", task="path", path=2, terrain="flat")
    obs, _ = env.reset(seed=0)
    state, start = None, True
    for _ in range(6):
        action, state = policy.predict(obs, state=state, episode_start=start)
        assert action.shape == (18,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0)
        assert state.shape == (1, 9) and np.all(np.isfinite(state))
        obs, reward, terminated, truncated, info = env.step(action)
        start = False
        # The parameters the env ran are the expansion of the policy's P* (a1 right, a2 left).
        p = info["params"]
        np.testing.assert_allclose(p[0:3], state[0, 0], atol=1e-6)
        np.testing.assert_allclose(p[3:6], state[0, 1], atol=1e-6)
        np.testing.assert_allclose(p[17], state[0, 3], atol=1e-6)
        assert np.isfinite(reward)
        if terminated or truncated:
            break


def test_default_policy_decides_as_the_rust_controller_through_the_gym_env():
    """PGMPolicy drives ``HexCPG-v0`` on an evaluation episode; its actions are the decisions of
    the evaluation's PGM controller (beam search, hysteresis) given the same observations."""
    policy = hexcpg.PGMPolicy.default()
    ep = hexcpg._core.evaluation_episodes(0, [2], ["nonflat"], 1)[0]
    env = gymnasium.make("HexCPG-v0", task="path")
    obs, _ = env.reset(options={"episode_seed": ep["episode_seed"], "config_json": ep["config_json"]})
    seen, acted = [], []
    state, start = None, True
    for _ in range(ep["max_steps"]):
        action, state = policy.predict(obs, state=state, episode_start=start)
        seen.append(obs)
        acted.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        start = False
        if terminated or truncated:
            break
    rust = hexcpg._core.EvalController("pgm").decisions(np.array(seen, dtype=np.float64))
    want = np.stack([hexcpg._core.params_to_action(p) for p in rust]).astype(np.float32)
    np.testing.assert_array_equal(np.array(acted), want)


def test_batched_predict_and_episode_start(policy):
    env = gymnasium.make("HexCPG-v0", task="path", path=1, terrain="flat")
    rows = []
    for s in range(3):
        obs, _ = env.reset(seed=s)
        rows.append(obs)
    obs = np.stack(rows)
    actions, state = policy.predict(obs, episode_start=np.ones(3, bool))
    assert actions.shape == (3, 18) and state.shape == (3, 9)
    # A fresh start on row 1 equals that row predicted alone from no state.
    alone, _ = policy.predict(obs[1], state=None, episode_start=True)
    np.testing.assert_array_equal(actions[1], alone)
    # Passing the state back keeps the phase pattern (hysteresis), row by row.
    again, state2 = policy.predict(obs, state=state, episode_start=np.array([False, True, False]))
    assert state2.shape == (3, 9)
    policy.reset()


def test_distribution_is_sorted_and_normalised(policy):
    env = gymnasium.make("HexCPG-v0", task="path", path=3, terrain="course")
    obs, _ = env.reset(seed=1)
    top = policy.distribution(obs, k=5)
    assert len(top) == 5
    probs = [t["probability"] for t in top]
    assert abs(sum(probs) - 1.0) < 1e-9 and probs == sorted(probs, reverse=True)
    assert set(top[0]["params"]) == {"a1", "a2", "b", "h", "k1", "k2", "k3", "k4", "k5"}
    assert len(policy.distribution(np.stack([obs, obs]), k=2)) == 2


def test_bad_input_is_value_or_type_error(policy, tmp_path):
    with pytest.raises(ValueError, match="shape"):
        policy.predict(np.zeros(5))
    with pytest.raises(TypeError):
        policy.predict("not an observation")
    with pytest.raises(ValueError, match="finite"):
        policy.predict(np.full(29, np.nan))
    with pytest.raises(ValueError, match="state"):
        policy.predict(np.zeros((2, 29)), state=np.zeros((3, 9)))
    with pytest.raises(ValueError, match="state"):
        policy.predict(np.zeros(29), state=np.full((1, 9), 5.0))
    bad = tmp_path / "bad.json"
    bad.write_text("{\"format\": \"hexcpg-pgm-model\"")
    with pytest.raises(ValueError, match="not a valid PGM model file"):
        hexcpg.PGMPolicy(bad)
    with pytest.raises(ValueError, match="cannot read model"):
        hexcpg.PGMPolicy(tmp_path / "missing.json")
    with pytest.raises(ValueError, match="beam_width"):
        hexcpg.PGMPolicy(bad, beam_width=0)
    with pytest.raises(TypeError):
        hexcpg.PGMPolicy(3.5)


def test_default_policy_loads_the_embedded_model():
    # The build always embeds the shipped model (policy/src/defaults.rs).
    p = hexcpg.PGMPolicy.default()
    report = p.training_report
    assert len(report["factors"]) == 9
    action, state = p.predict(np.zeros(29, np.float32))
    assert action.shape == (18,) and state.shape == (1, 9)


def evaluate_json(model, ds, *extra):
    out = run("evaluate", "--model", model, "--dataset", ds, "--runs", "1", "--paths", "2", "--json", *extra)
    return json.loads(out.stdout)


def test_train_writes_a_model_that_evaluates_and_the_json_contract(files):
    ds, model = files
    a = evaluate_json(model, ds, "--terrains", "flat", "--seed", "2")
    rows = a["results"]
    assert [r["controller"] for r in rows] == ["pgm", "tripod", "tuned-tripod", "oracle"]
    for r in rows:
        assert {"terrain", "path", "controller", "runs", "successes", "mean_cross_track_m",
                "mean_cross_track_worst_removed_m", "mean_cross_track_success_m"} <= set(r)
        assert r["terrain"] == "flat" and r["path"] == 2 and r["runs"] == 1
        assert (r["mean_cross_track_success_m"] is None) == (r["successes"] == 0)
    b = evaluate_json(model, ds, "--terrains", "flat", "--seed", "2", "--threads", "1")
    assert a == b, "same seed, same JSON, whatever the thread count"


def test_evaluation_episodes_replay_in_the_gym_env(files, tmp_path):
    eps = hexcpg._core.evaluation_episodes(5, [2], ["nonflat"], 2)
    assert [e["run"] for e in eps] == [0, 1]
    for e in eps:
        assert set(e) >= {"terrain", "path", "run", "episode_seed", "config_json", "max_steps"}
        assert e["terrain"] == "nonflat" and e["path"] == 2 and e["max_steps"] > 100
    assert eps == hexcpg._core.evaluation_episodes(5, [2], ["nonflat"], 2)
    assert eps[0]["episode_seed"] != eps[1]["episode_seed"]
    # The same episode as `hexcpg evaluate`: its obstacles match the evaluation's scene.
    out = tmp_path / "eval"
    run("evaluate", "--controllers", "tripod", "--runs", "1", "--paths", "2", "--terrains", "nonflat",
        "--seed", "5", "--out", out)
    scene = json.loads((out / "results.json").read_text())["scenes"][0]
    assert scene["episode_seed"] == eps[0]["episode_seed"]
    env = gymnasium.make("HexCPG-v0", task="path")
    obs, info = env.reset(options={"episode_seed": eps[0]["episode_seed"], "config_json": eps[0]["config_json"]})
    assert info["episode_seed"] == eps[0]["episode_seed"]
    mine = np.round(env.unwrapped._ep.obstacles(), 3)
    np.testing.assert_allclose(mine, np.array(scene["obstacles"]), atol=1.5e-3)
    with pytest.raises(ValueError):
        env.reset(options={"config_json": "{\"bogus\": 1}"})
    with pytest.raises(TypeError):
        env.reset(options={"episode_seed": "seven"})
    with pytest.raises(ValueError):
        hexcpg._core.evaluation_episodes(0, [7], ["flat"], 1)
    # The evaluation's roughness estimate averages 1 m around the robot (the env's default is
    # 0.5 m); the map covers the disc, and the replayed env measures E with it.
    hm = json.loads(eps[0]["config_json"])["heightmap"]
    assert hm["roughness_radius"] == 1.0 and hm["half_extent"] == 1.0
    wide = hexcpg._core.evaluation_episodes(5, [2], ["nonflat"], 1, roughness_radius=0.7)
    assert json.loads(wide[0]["config_json"])["heightmap"]["roughness_radius"] == 0.7
    with pytest.raises(ValueError, match="roughness_radius"):
        hexcpg._core.evaluation_episodes(5, [2], ["nonflat"], 1, roughness_radius=0.0)
