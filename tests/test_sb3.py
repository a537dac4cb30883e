"""HexCPGSB3VecEnv: the same episodes as DummyVecEnv over gymnasium.make, SB3 API, PPO on it."""

import json

import gymnasium
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

import hexcpg  # noqa: F401  (registers HexCPG-v0)
from hexcpg.env import HexCPGEnv
from hexcpg.sb3 import HexCPGSB3VecEnv

KW = dict(task="path", path="random", terrain="obstacles", obstacle_height=0.05, density=3.0)


def dummy(n, T, **kw):
    return DummyVecEnv([lambda: gymnasium.make("HexCPG-v0", max_episode_steps=T, **kw) for _ in range(n)])


def run(venv, seed, actions):
    venv.seed(seed)
    obs = venv.reset()
    out = dict(obs=[obs], rew=[], done=[], trunc=[], term_obs=[], infos=[], reset_infos=[list(venv.reset_infos)])
    for a in actions:
        obs, rew, done, infos = venv.step(a)
        out["obs"].append(obs)
        out["rew"].append(rew)
        out["done"].append(done)
        out["trunc"].append([i["TimeLimit.truncated"] for i in infos])
        out["term_obs"].append([i.get("terminal_observation") for i in infos])
        out["infos"].append(infos)
        out["reset_infos"].append(list(venv.reset_infos))
    return out


@pytest.mark.parametrize("kw", [KW, dict(task="path", path="random", terrain="random")], ids=["obstacles", "random"])
def test_same_episodes_as_dummy_vec_env(kw):
    n, T, seed, steps = 2, 4, 3, 10
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, n, 18)).astype(np.float32)
    a = run(dummy(n, T, **kw), seed, actions)
    b = run(HexCPGSB3VecEnv(n, max_episode_steps=T, **kw), seed, actions)
    for x, y in zip(a["obs"], b["obs"]):
        assert x.dtype == y.dtype == np.float32
        np.testing.assert_array_equal(x, y)
    for x, y in zip(a["rew"], b["rew"]):
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(np.array(a["done"]), np.array(b["done"]))
    np.testing.assert_array_equal(np.array(a["trunc"]), np.array(b["trunc"]))
    assert a["reset_infos"] == b["reset_infos"]
    n_term = 0
    for xs, ys in zip(a["term_obs"], b["term_obs"]):
        for x, y in zip(xs, ys):
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_array_equal(x, y)
                n_term += 1
    for xs, ys in zip(a["infos"], b["infos"]):
        for x, y in zip(xs, ys):
            assert set(x) == set(y)
            for k in ("reward_line_integral", "fell", "reached_goal", "cross_track", "sim_time", "progress"):
                assert x[k] == y[k], k
            np.testing.assert_array_equal(x["params"], y["params"])
    # 10 steps with a 4-step limit: every sub-env ended at least twice (resets covered).
    dones = np.array(b["done"])
    assert dones.sum(axis=0).min() >= 2 and n_term == dones.sum()
    assert np.array(b["trunc"]).any()
    # A different seed gives different episodes: other episode seeds, other terrains, so other
    # observations once the robot walks. (The reset observations can be equal: the robot
    # settles the same way wherever no obstacle lies within the roughness radius.)
    c = run(HexCPGSB3VecEnv(n, max_episode_steps=T, **kw), seed + 100, actions[:1])
    def seeds(r):
        return [i["episode_seed"] for i in r["reset_infos"][0]]
    assert set(seeds(c)).isdisjoint(seeds(b))
    assert not np.array_equal(c["obs"][1], b["obs"][1])


def test_sub_env_i_equals_single_env_seeded_seed_plus_i_and_reset_without_seed_continues():
    venv = HexCPGSB3VecEnv(3, max_episode_steps=2, **KW)
    assert venv.seed(7) == [7, 8, 9]
    obs = venv.reset()
    for i in range(3):
        o, _ = HexCPGEnv(**KW).reset(seed=7 + i)
        np.testing.assert_array_equal(obs[i], o)
    # Seeds are used once: a second reset continues each generator (new episodes, whose
    # observations differ from the first ones' once the robot walks).
    first = [i["episode_seed"] for i in venv.reset_infos]
    a = np.zeros((3, 18), dtype=np.float32)
    step1 = venv.step(a)[0]
    venv.reset()
    assert set(i["episode_seed"] for i in venv.reset_infos).isdisjoint(first)
    assert not np.array_equal(venv.step(a)[0], step1)


def test_options_attrs_methods_and_wrappers():
    venv = HexCPGSB3VecEnv(2, max_episode_steps=3, task="path", path=1, terrain="flat")
    assert venv.get_attr("task") == ["path", "path"]
    venv.set_attr("task", "path", indices=[1])
    p = venv.env_method("action_to_params", np.zeros(18), indices=[0])[0]
    assert p.shape == (18,)
    assert venv.env_is_wrapped(gymnasium.wrappers.TimeLimit) == [False, False]
    assert venv.has_attr("task") and not venv.has_attr("no_such_attribute")
    venv.set_options({"terrain": "course"})
    venv.seed(1)
    obs = venv.reset()
    ref, _ = HexCPGEnv(task="path", path=1, terrain="flat").reset(seed=1, options={"terrain": "course"})
    np.testing.assert_array_equal(obs[0], ref)


def test_set_options_replays_an_evaluation_episode_exactly():
    from hexcpg import _core

    eps = _core.evaluation_episodes(0, [2], ["nonflat"], 2)
    venv = HexCPGSB3VecEnv(2, max_episode_steps=3, task="path")
    venv.set_options([{"episode_seed": e["episode_seed"], "config_json": e["config_json"]} for e in eps])
    obs = venv.reset()
    assert [r["episode_seed"] for r in venv.reset_infos] == [e["episode_seed"] for e in eps]
    for i, e in enumerate(eps):
        ref, _ = HexCPGEnv(task="path").reset(options={"episode_seed": e["episode_seed"],
                                                       "config_json": e["config_json"]})
        np.testing.assert_array_equal(obs[i], ref)
    with pytest.raises(TypeError, match="config_json"):
        venv.set_options({"config_json": 5})
        venv.reset()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(num_envs=0), "num_envs"),
        (dict(num_envs=2, max_episode_steps=0), "max_episode_steps"),
        (dict(num_envs=2, threads=-1), "threads"),
        (dict(num_envs=2, terrain="moon"), "terrain"),
        (dict(num_envs=2, render_mode="rgb_array"), "render_mode"),
    ],
)
def test_bad_arguments_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        HexCPGSB3VecEnv(**kwargs)


def test_bad_actions_raise_and_env_stays_usable():
    venv = HexCPGSB3VecEnv(2, max_episode_steps=5)
    venv.reset()
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 18)))
    bad = np.zeros((2, 18))
    bad[1, 4] = np.nan
    with pytest.raises(ValueError, match="finite"):
        venv.step(bad)
    obs, rew, done, infos = venv.step(np.zeros((2, 18)))
    assert obs.shape == (2, 29) and len(infos) == 2


def test_random_terrain_draws_all_kinds_deterministically():
    env = HexCPGEnv(task="path", terrain="random")

    def draw(seed, n=30):
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(n):
            t = json.loads(env._episode_spec(env._options(None), rng)[1])["terrain"]
            out.append((t["kind"], t["obstacle_height"]))
        return out

    kinds = draw(5)
    assert {k for k, _ in kinds} == {"flat", "obstacles", "course"}
    assert {h for k, h in kinds if k == "obstacles"} <= set(hexcpg.env.RANDOM_OBSTACLE_HEIGHTS)
    assert len({h for k, h in kinds if k == "obstacles"}) >= 2
    assert draw(5) == kinds and draw(6) != kinds


def test_ppo_learns_a_few_steps_on_the_adapter():
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    venv = VecMonitor(HexCPGSB3VecEnv(2, max_episode_steps=8, task="path", path="random", terrain="random"))
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.set_logger(Logger(None, []))  # SB3's default makes an empty /tmp/SB3-* folder
    model.learn(total_timesteps=64)
    assert model.num_timesteps >= 64
    changed = any(not (a == b.detach()).all() for a, b in zip(before, model.policy.parameters()))
    assert changed
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (2, 18)
