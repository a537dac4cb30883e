"""hexcpg.benchmarking: the Python policies are the Rust controllers of ``hexcpg evaluate``, the
episode runner measures what the evaluation measures, policy specs, determinism."""

import json
import pathlib

import gymnasium
import numpy as np
import pytest

from hexcpg import _core
from hexcpg.benchmarking import (EpisodeSpec, StandardModelView, TripodPurePursuit, env_episode_specs,
                                 load_policy, run_episodes)

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATASET = ROOT / "policy" / "data" / "ga_dataset.json"
#: One episode of ``hexcpg evaluate`` per (terrain, path), seed 0.
EPISODES = _core.evaluation_episodes(0, [1, 2, 3], ["flat", "nonflat"], 1)
#: The evaluation's tripod controller, as ``hexcpg evaluate`` builds and runs it.
TRIPOD = _core.EvalController("tripod")


def actions_of(params: np.ndarray) -> np.ndarray:
    """The float32 actions of rows of 18 CPG parameters (the env's action map, in Rust)."""
    return np.stack([_core.params_to_action(p) for p in params]).astype(np.float32)


@pytest.mark.parametrize("ep", EPISODES, ids=lambda e: f"{e['terrain']}-path{e['path']}")
def test_tripod_policy_decides_as_the_rust_controller_through_the_gym_env(ep):
    """The Python tripod drives ``HexCPG-v0`` on an evaluation episode; at every control period its
    action is the Rust evaluation controller's decision for the same observation."""
    policy = load_policy("tripod")
    env = gymnasium.make("HexCPG-v0", task="path")
    obs, info = env.reset(options={"episode_seed": ep["episode_seed"], "config_json": ep["config_json"]})
    assert info["episode_seed"] == ep["episode_seed"]
    seen, acted = [], []
    for _ in range(ep["max_steps"]):
        action, _ = policy.predict(obs)
        assert action.shape == (18,) and action.dtype == np.float32
        seen.append(obs)
        acted.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    seen = np.array(seen, dtype=np.float64)
    rust = TRIPOD.decisions(seen)
    assert rust.shape == (len(seen), 18)
    np.testing.assert_array_equal(np.array(acted), actions_of(rust))
    # The env ran the decisions (up to the float32 action) and the episode is the evaluation's:
    # the same first observation as the Rust runner's.
    np.testing.assert_allclose(info["params"], rust[-1], atol=1e-6)
    trace = TRIPOD.run_episode(ep)
    np.testing.assert_array_equal(trace["observations"][0].astype(np.float32), seen[0].astype(np.float32))


def test_tripod_policy_on_the_rust_runners_own_observations_gives_its_decisions():
    """Given the exact (float64) observations of ``hexcpg evaluate``'s runner, the Python tripod
    returns the runner's decisions, bit for bit."""
    trace = TRIPOD.run_episode(EPISODES[4])
    obs, params = trace["observations"], trace["params"]
    assert 0 < len(obs) == len(params) <= EPISODES[4]["max_steps"]
    acts, _ = TripodPurePursuit().predict(obs)
    np.testing.assert_array_equal(acts, actions_of(params))
    single, _ = TripodPurePursuit().predict(obs[3])
    np.testing.assert_array_equal(single, acts[3])
    # Pure Pursuit steers: a left turn (B > 0) lengthens the right legs' steps (a0) over the left's (a5).
    left = obs[:, _core.OBS_CURVATURE] > 0.05
    assert left.any() and np.all(params[left, 0] > params[left, 5])


def test_tuned_tripod_policy_decides_as_the_rust_controller(tmp_path):
    """``tuned-tripod`` is the Rust ``tuned-tripod`` controller of ``hexcpg evaluate``: the tripod's law
    with the base gait ``a0, b, h`` of the embedded tuned-tripod file, or of a given one."""
    obs = TRIPOD.run_episode(EPISODES[4])["observations"]
    shipped = _core.tuned_tripod()
    policy = load_policy("tuned-tripod")
    assert policy.gait == shipped["winner"]
    acts, _ = policy.predict(obs)
    rust = _core.EvalController("tuned-tripod").decisions(obs)
    np.testing.assert_array_equal(acts, actions_of(rust))
    w = shipped["winner"]
    assert np.all(rust[:, 6:12] == w["b"]) and np.all(rust[:, 17] == w["h"])
    np.testing.assert_array_equal(rust[:, 12:17], TRIPOD.decisions(obs)[:, 12:17])  # the tripod's phases
    # Another file: its winner is the gait.
    other = dict(shipped, winner={"a0": 0.07, "b": 0.045, "h": 0.23})
    path = tmp_path / "tuned.json"
    path.write_text(json.dumps(other))
    mine = load_policy(f"tuned-tripod:{path}")
    assert mine.gait == other["winner"]
    got, _ = mine.predict(obs)
    want = _core.EvalController("tuned-tripod", tuned_tripod_json=path.read_text()).decisions(obs)
    np.testing.assert_array_equal(got, actions_of(want))
    assert np.all(want[:, 6:12] == 0.045) and np.all(want[:, 17] == 0.23)
    # The shipped gait through the tuned controller: the tripod's decisions.
    same = dict(shipped, winner={"a0": 0.08, "b": 0.06, "h": 0.20})
    np.testing.assert_array_equal(_core.TripodCore("tuned-tripod", json.dumps(same)).act(obs),
                                  load_policy("tripod").predict(obs)[0])
    with pytest.raises(ValueError, match="winner.b"):
        _core.TripodCore("tuned-tripod", json.dumps(dict(shipped, winner={"a0": 0.08, "b": 0.5, "h": 0.2})))
    with pytest.raises(ValueError, match="not a tripod"):
        _core.TripodCore("pgm")
    with pytest.raises(ValueError, match="only the tuned-tripod"):
        _core.TripodCore("tripod", json.dumps(shipped))


def test_oracle_policy_decides_as_the_rust_oracle():
    trace = TRIPOD.run_episode(EPISODES[3])
    obs = trace["observations"]
    acts, _ = load_policy(f"oracle:{DATASET}").predict(obs)
    rust = _core.EvalController("oracle", dataset_json=DATASET.read_text()).decisions(obs)
    np.testing.assert_array_equal(acts, actions_of(rust))
    with pytest.raises(ValueError, match="observations"):
        _core.OracleCore().act(np.zeros((2, 5)))


def test_run_episodes_measures_what_the_rust_evaluation_measures():
    """``run_episodes`` on the evaluation's flat episodes gives the outcomes of ``hexcpg
    evaluate``'s runner; the only difference is the float32 observations and actions of the env's
    interface, so the cross-track errors agree to a few millimetres."""
    flat = [e for e in EPISODES if e["terrain"] == "flat"]
    specs = [EpisodeSpec(e["episode_seed"], e["config_json"], e["max_steps"]) for e in flat]
    got = run_episodes(TripodPurePursuit(), specs)
    for e, r in zip(flat, got):
        want = TRIPOD.run_episode(e)["result"]
        assert (r.success, r.fell) == (want["success"], want["fell"])
        assert r.sim_time == pytest.approx(want["time_s"], abs=0.5)
        assert r.mean_cross_track == pytest.approx(want["mean_cross_track_m"], abs=0.005)
        assert r.time_to_goal == (r.sim_time if r.success else None)


def test_mblind_shows_the_standard_model_features():
    seen = []

    class Spy:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            seen.append(np.array(obs))
            return np.zeros((len(obs), 18), np.float32), state

    m = slice(*_core.OBS_MODEL)
    obs = np.full((2, 29), 0.5, dtype=np.float32)
    StandardModelView(Spy()).predict(obs)
    assert np.array_equal(seen[0][:, m], np.tile(_core.robot_features("standard"), (2, 1)))
    assert np.array_equal(seen[0][:, m.stop:], obs[:, m.stop:]) and obs[0, m.start] == 0.5  # input untouched
    assert isinstance(load_policy("mblind:tripod"), StandardModelView)


@pytest.mark.parametrize("spec, err", [("dqn", ValueError), ("sb3:/no/such.zip", ValueError), ("", TypeError),
                                       ("oracle:/no/such.json", ValueError), (3, TypeError),
                                       ("tuned-tripod:/no/such.json", ValueError)])
def test_bad_specs(spec, err):
    with pytest.raises(err):
        load_policy(spec)


def test_bad_observations_and_actions_are_value_errors():
    with pytest.raises(ValueError, match=r"observations: expected shape \(n, 29\)"):
        _core.tripod_actions(np.zeros((1, 5)))
    bad = np.zeros((1, 29))
    bad[0, _core.OBS_ROUGHNESS] = np.nan
    with pytest.raises(ValueError, match=r"observations\[0\]: observation\[1\] \(roughness_E\)"):
        _core.tripod_actions(bad)
    # The env's own float32 observations are taken as they are (converted once in Rust).
    env = gymnasium.make("HexCPG-v0")
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32
    np.testing.assert_array_equal(_core.tripod_actions(obs[None]), _core.tripod_actions(obs[None].astype(np.float64)))
    with pytest.raises(ValueError, match="unknown controller"):
        _core.EvalController("dqn")
    with pytest.raises(ValueError, match="beam_width"):
        _core.EvalController("pgm", beam_width=0)
    batch = _core.MeteredBatch([EPISODES[0]["episode_seed"]], [EPISODES[0]["config_json"]], [2], 1)
    with pytest.raises(ValueError, match=r"actions: expected shape \(1, 18\)"):
        batch.step_actions(np.zeros((2, 18)))
    with pytest.raises(ValueError, match=r"actions\[0\]"):
        batch.step_actions(np.full((1, 18), np.nan))
    with pytest.raises(ValueError, match="max_steps"):
        _core.MeteredBatch([1, 2], [EPISODES[0]["config_json"]] * 2, [2], 1)


def test_run_episodes_is_deterministic_and_ends_every_episode():
    kw = dict(task="path", path=2, terrain="obstacles", obstacle_height=0.05,
              config={"param_ramp_seconds": 0.25, "random_start_phase": True})
    specs = env_episode_specs(kw, [0, 1, 2], 12, meta={"tag": "x"})
    assert len({s.episode_seed for s in specs}) == 3
    a = [r.to_dict() for r in run_episodes(TripodPurePursuit(), specs)]
    b = [r.to_dict() for r in run_episodes(TripodPurePursuit(), specs)]
    for x, y in zip(a, b):
        x.pop("policy_seconds"), y.pop("policy_seconds")
        assert x == y
    assert all(r["steps"] <= 12 and r["tag"] == "x" for r in a)
    assert all(r["steps"] == 12 or r["fell"] or r["success"] for r in a)
    # 12 periods of 0.5 s: 6 samples at 1 Hz; the cross-track error stays small for the tripod
    assert all(0 <= r["mean_cross_track"] < 1.0 for r in a)
    # the episodes are the env's own: same first observation as HexCPGEnv.reset(seed)
    from hexcpg.env import HexCPGEnv

    o, info = HexCPGEnv(**kw).reset(seed=1)
    assert info["episode_seed"] == specs[1].episode_seed
    assert json.loads(specs[1].config_json)["param_ramp_seconds"] == 0.25
