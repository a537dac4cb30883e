"""hexcpg.benchmarking: policy specs, the episode runner's measures, determinism."""

import json

import numpy as np
import pytest

from hexcpg import _core
from hexcpg.benchmarking import (StandardModelView, TripodPurePursuit, env_episode_specs, load_policy,
                                 polyline_distance, run_episodes)


def test_polyline_distance():
    w = [[0, 0], [1, 0], [1, 0], [1, 1]]
    assert polyline_distance(w, (0.5, 0.2)) == pytest.approx(0.2)
    assert polyline_distance(w, (2.0, 0.5)) == pytest.approx(1.0)
    assert polyline_distance(w, (-3.0, -4.0)) == pytest.approx(5.0)


def test_tripod_law_matches_the_rust_controller_constants():
    t = TripodPurePursuit()
    p = t.params(np.array([0.0, 1.0, -1.0]))
    assert np.allclose(p[0], _core.gait_params("tripod"))
    assert p[1, 0] == pytest.approx(0.08 * 1.35) and p[1, 3] == pytest.approx(0.08 * 0.65)
    assert p[2, 0] == pytest.approx(0.08 * 0.65) and p[2, 5] == pytest.approx(0.08 * 1.35)
    a, _ = t.predict(np.zeros((2, 29), dtype=np.float32))
    assert a.shape == (2, 18) and a.dtype == np.float32


def test_mblind_shows_the_standard_model_features():
    seen = []

    class Spy:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            seen.append(np.array(obs))
            return np.zeros((len(obs), 18), np.float32), state

    obs = np.full((2, 29), 0.5, dtype=np.float32)
    StandardModelView(Spy()).predict(obs)
    assert np.array_equal(seen[0][:, 2:6], np.tile([1, 0, 1, 0], (2, 1)))
    assert np.array_equal(seen[0][:, 6:], obs[:, 6:]) and obs[0, 2] == 0.5  # input untouched
    assert isinstance(load_policy("mblind:tripod"), StandardModelView)


@pytest.mark.parametrize("spec, err", [("dqn", ValueError), ("sb3:/no/such.zip", ValueError), ("", TypeError),
                                       ("oracle:/no/such.json", ValueError), (3, TypeError)])
def test_bad_specs(spec, err):
    with pytest.raises(err):
        load_policy(spec)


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
