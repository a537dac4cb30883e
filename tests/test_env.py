"""HexCPG-v0: Gymnasium/SB3 conformance, determinism, errors, GIL release, vector env, PPO."""

import json
import sys
import threading
import time
import warnings

import gymnasium
import numpy as np
import pytest

import hexcpg
from hexcpg import _core

TASKS = [dict(task="curvature", curvature=0.4, terrain="obstacles"), dict(task="path", path=2, terrain="course")]


@pytest.mark.parametrize("kwargs", TASKS, ids=["curvature", "path"])
def test_gymnasium_and_sb3_checkers_pass_without_warnings(kwargs):
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Gymnasium's make says that v1 exists; nothing else may warn.
        warnings.filterwarnings("ignore", message=".*HexCPG-v0 is out of date.*")
        env = gymnasium.make("HexCPG-v0", render_mode="rgb_array", **kwargs)
        gym_check(env.unwrapped)
        sb3_check(gymnasium.make("HexCPG-v0", **kwargs))
    env.close()


@pytest.mark.parametrize("version", [1, 2, 3])
@pytest.mark.parametrize("kwargs", TASKS, ids=["curvature", "path"])
def test_v1_to_v3_pass_the_checkers_without_warnings(kwargs, version):
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Gymnasium's make says that a later version exists; nothing else may warn.
        warnings.filterwarnings("ignore", message=f".*HexCPG-v{version} is out of date.*")
        env = gymnasium.make(f"HexCPG-v{version}", render_mode="rgb_array", **kwargs)
        assert env.observation_space.shape == ((_core.OBS_DIM_V1,) if version % 2 else (_core.OBS_DIM,))
        gym_check(env.unwrapped)
        sb3_check(gymnasium.make(f"HexCPG-v{version}", **kwargs))
    env.close()


def test_v1_is_v0_bit_for_bit_with_the_obstacle_ahead_appended():
    from hexcpg.env import OBS_NAMES, OBS_NAMES_V1

    assert OBS_NAMES_V1 == OBS_NAMES + ("obstacle_ahead_H",)
    assert OBS_NAMES_V1[_core.OBS_OBSTACLE_AHEAD] == "obstacle_ahead_H"
    v0 = hexcpg.HexCPGEnv(task="path", path=2, terrain="course")
    v1 = hexcpg.HexCPGEnvV1(task="path", path=2, terrain="course")
    rng = np.random.default_rng(3)
    seen = []
    for seed in (0, 1):
        o0, i0 = v0.reset(seed=seed)
        o1, i1 = v1.reset(seed=seed)
        assert i0 == i1 and o1.dtype == np.float32
        np.testing.assert_array_equal(o1[:29], o0)
        for _ in range(40):
            a = rng.uniform(-1, 1, 18).astype(np.float32)
            r0 = v0.step(a)
            r1 = v1.step(a)
            np.testing.assert_array_equal(r1[0][:29], r0[0])
            assert r1[1:4] == r0[1:4]
            assert r1[0][29] == np.float32(r1[4]["obstacle_ahead"]) == np.float32(r0[4]["obstacle_ahead"])
            seen.append(float(r1[0][29]))
            if r0[2]:
                break
    # H reads boxes of the course (heights rising to 0.10 m along the path), never above them.
    assert max(seen) > 0.0 and max(seen) <= 0.10 + 1e-6 and min(seen) >= 0.0


def test_v2_and_v3_are_v0_and_v1_on_the_default_physics():
    """v0/v1 keep 240 Hz with 1 x 4 PGS passes, v2/v3 take the default (120 Hz, 2 x 4); the
    observation layouts are v0's and v1's; ``config`` still overrides a version's physics."""
    want = {0: (240.0, 1, 4), 1: (240.0, 1, 4), 2: (120.0, 2, 4), 3: (120.0, 2, 4)}
    for v, (rate, it, pgs) in want.items():
        env = gymnasium.make(f"HexCPG-v{v}").unwrapped
        ph = json.loads(env._base)["physics"]
        assert (ph["rate_hz"], ph["solver_iterations"], ph["pgs_iterations"]) == (rate, it, pgs), v
        assert env.observation_space.shape == ((30,) if v % 2 else (29,))
    default = json.loads(_core.evaluation_episodes(0, [1], ["flat"], 1)[0]["config_json"])["physics"]
    assert (default["rate_hz"], default["solver_iterations"], default["pgs_iterations"]) == want[2]
    over = hexcpg.HexCPGEnv(config={"physics": {"rate_hz": 120.0, "solver_iterations": 2, "pgs_iterations": 4}})
    v2, v3 = hexcpg.HexCPGEnvV2(terrain="obstacles"), hexcpg.HexCPGEnvV3(terrain="obstacles")
    v0 = hexcpg.HexCPGEnv(terrain="obstacles")
    a = np.full(18, 0.2, np.float32)
    for e in (over, v2, v3, v0):
        e.reset(seed=4)
    rows = [e.step(a) for e in (over, v2, v3, v0)]
    np.testing.assert_array_equal(rows[0][0], rows[1][0])
    np.testing.assert_array_equal(rows[2][0][:29], rows[1][0])
    assert not np.array_equal(rows[3][0], rows[1][0]), "v0's physics differs from v2's"
    with pytest.raises(ValueError, match="version"):
        _core.base_config(0.5, "impulse", None, 4)


def test_a_period_that_falls_within_the_goal_radius_ends_as_a_fall_only():
    """One outcome per episode: on a path whose end is within the goal radius from the start,
    the first period reaches the goal unless the robot falls in it (a 5 degree tilt limit and
    random gaits make it fall on some seeds); a fall is then reported alone."""
    env = hexcpg.HexCPGEnvV2(task="path", path=[[0, 0], [0.5, 0]], config={"goal_radius": 10.0, "fall_tilt_deg": 5.0})
    rng = np.random.default_rng(0)
    seen = {"fell": 0, "reached_goal": 0}
    for seed in range(16):
        env.reset(seed=seed)
        _, _, terminated, _, info = env.step(rng.uniform(-1, 1, 18).astype(np.float32))
        assert terminated and info["fell"] != info["reached_goal"], info
        seen["fell" if info["fell"] else "reached_goal"] += 1
    assert seen["fell"] > 0 and seen["reached_goal"] > 0, seen


def test_v3_vector_env_matches_the_single_env():
    vec = gymnasium.make_vec("HexCPG-v3", num_envs=2, vectorization_mode="vector_entry_point", terrain="obstacles")
    single = hexcpg.HexCPGEnvV3(terrain="obstacles")
    obs, _ = vec.reset(seed=5)
    o, _ = single.reset(seed=6)
    np.testing.assert_array_equal(obs[1], o)
    a = np.zeros((2, 18), np.float32)
    obs, *_ = vec.step(a)
    o, *_ = single.step(a[1])
    np.testing.assert_array_equal(obs[1], o)
    vec.close()


def test_v1_vector_env_matches_the_single_env():
    vec = gymnasium.make_vec("HexCPG-v1", num_envs=2, vectorization_mode="vector_entry_point", terrain="obstacles")
    single = hexcpg.HexCPGEnvV1(terrain="obstacles")
    assert vec.single_observation_space == single.observation_space
    obs, _ = vec.reset(seed=5)
    o, _ = single.reset(seed=6)
    np.testing.assert_array_equal(obs[1], o)
    a = np.zeros((2, 18), np.float32)
    obs, *_rest, info = vec.step(a)
    o, *_ = single.step(a[1])
    np.testing.assert_array_equal(obs[1], o)
    assert obs[1][29] == np.float32(info["obstacle_ahead"][1])
    vec.close()


def test_make_by_module_path_and_spaces():
    env = gymnasium.make("hexcpg:HexCPG-v0")
    assert env.spec.max_episode_steps == hexcpg.MAX_EPISODE_STEPS
    assert env.action_space == gymnasium.spaces.Box(-1, 1, (18,), np.float32)
    assert env.observation_space.shape == (29,) and env.observation_space.dtype == np.float32
    tripod = _core.gait_params("tripod")
    a = env.unwrapped.params_to_action(tripod)
    np.testing.assert_allclose(env.unwrapped.action_to_params(a), tripod, atol=1e-6)


def rollout(env, seed, n=100):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out_obs, out_r = [obs], []
    for _ in range(n):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        out_obs.append(obs)
        out_r.append(r)
        if term or trunc:
            obs, _ = env.reset()
            out_obs.append(obs)
    return np.array(out_obs), np.array(out_r)


def test_same_seed_same_trajectory_over_100_random_actions():
    kw = dict(task="path", path="random", terrain="obstacles", obstacle_height=0.025)
    a = rollout(gymnasium.make("HexCPG-v0", **kw), 11)
    b = rollout(gymnasium.make("HexCPG-v0", **kw), 11)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    c = rollout(gymnasium.make("HexCPG-v0", **kw), 12, n=10)
    assert not np.array_equal(a[0][:5], c[0][:5])


def test_vector_env_episode_i_equals_single_env_seeded_seed_plus_i():
    kw = dict(task="curvature", curvature="random", terrain="obstacles")
    n, seed, steps = 3, 5, 8
    venv = gymnasium.make_vec("HexCPG-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)
    assert isinstance(venv, gymnasium.vector.VectorEnv)
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, n, 18))
    vobs, _ = venv.reset(seed=seed)
    vo, vr, vd = [vobs], [], []
    for t in range(steps):
        o, r, term, trunc, info = venv.step(actions[t])
        vo.append(o)
        vr.append(r)
        vd.append(term | trunc)
    compared = 0
    for i in range(n):
        env = gymnasium.make("HexCPG-v0", **kw)
        o, _ = env.reset(seed=seed + i)
        assert np.array_equal(o, vo[0][i])
        for t in range(steps):
            o, r, term, trunc, _ = env.step(actions[t, i])
            assert np.array_equal(o, vo[t + 1][i]) and r == vr[t][i], (i, t)
            assert (term or trunc) == vd[t][i]
            compared += 1
            if term or trunc:
                break
    assert compared >= n * 3


def test_vector_env_autoresets_on_the_next_step():
    venv = gymnasium.make_vec("HexCPG-v0", num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=2)
    venv.reset(seed=0)
    a = np.zeros((2, 18))
    _, _, term, trunc, _ = venv.step(a)
    assert not trunc.any()
    _, _, term, trunc, _ = venv.step(a)
    assert trunc.all()
    obs, r, term, trunc, _ = venv.step(a)
    assert (r == 0).all() and not (term.any() or trunc.any())
    z = obs[:, hexcpg.env.OBS_NAMES.index("height")]
    assert np.allclose(z, z.mean(), atol=0.05), "fresh episodes stand at the start height"


def test_bad_input_is_a_clear_error_and_the_env_stays_usable():
    env = gymnasium.make("HexCPG-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(17))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(18, np.nan))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.r_[np.zeros(17), np.inf])
    with pytest.raises(TypeError):
        env.step(["a"] * 18)
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"speed": 1})
    with pytest.raises(ValueError, match="terrain.density"):
        env.reset(options={"terrain": "obstacles", "density": 100.0})
    with pytest.raises(ValueError, match="curvature = 7 is out of range"):
        env.reset(options={"curvature": 7.0})
    with pytest.raises(TypeError):
        gymnasium.make("HexCPG-v0", colour="red")
    with pytest.raises(ValueError, match="task"):
        gymnasium.make("HexCPG-v0", task="swim")
    with pytest.raises(ValueError, match="config.physics: unknown key"):
        gymnasium.make("HexCPG-v0", config={"physics": {"hz": 100}})
    with pytest.raises(ValueError, match="control_period"):
        gymnasium.make("HexCPG-v0", control_period=-1)
    with pytest.raises(ValueError, match="waypoints"):
        gymnasium.make("HexCPG-v0", task="path", path=[[0, 0]])
    with pytest.raises(ValueError, match="path"):
        gymnasium.make("HexCPG-v0", task="path", path=9)
    # Still usable after every error.
    env.reset(seed=1)
    obs, r, term, trunc, info = env.step(np.zeros(18, dtype=np.float32))
    assert obs.shape == (29,) and np.isfinite(r)
    # Python ints and float32 arrays convert.
    env.step([0] * 18)


def test_step_releases_the_gil_another_thread_runs_during_a_step():
    # Behaviour, not speed (no free core needed): with a huge GIL switch interval a thread that
    # holds the GIL keeps it until it blocks, so the counting thread (which yields the GIL at
    # every count) can run only while the main thread is blocked or inside a call that released
    # the GIL. The main thread, holding the GIL, reads the count, makes one long step (a 10 s
    # control period) and reads it again: the count moved only if `step` released the GIL.
    long_env = gymnasium.make("HexCPG-v0", control_period=10.0)
    long_env.reset(seed=0)
    a = np.zeros(18)
    count = [0]
    stop = threading.Event()
    started = threading.Event()

    def counter():
        started.set()
        while not stop.is_set():
            count[0] += 1
            time.sleep(0)

    old = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    t = threading.Thread(target=counter)
    try:
        t.start()
        started.wait()
        moved = []
        for _ in range(3):
            before = count[0]
            long_env.step(a)
            moved.append(count[0] - before)
    finally:
        stop.set()
        sys.setswitchinterval(old)
        t.join()
    assert max(moved) > 0, f"counts made by the other thread during each step: {moved}"


def test_render_rgb_array_and_record_video(tmp_path):
    from gymnasium.wrappers import RecordVideo

    env = gymnasium.make("HexCPG-v0", task="path", path=1, terrain="course", render_mode="rgb_array")
    env = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda i: True, disable_logger=True)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    for _ in range(4):
        env.step(np.zeros(18))
    env.close()
    assert list((tmp_path / "videos").glob("*.mp4")), "RecordVideo wrote no video"


def test_short_ppo_run_completes():
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    env = gymnasium.make("HexCPG-v0", task="path", path="random", max_episode_steps=20)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, verbose=0, device="cpu")
    model.set_logger(Logger(None, []))  # SB3's default makes an empty /tmp/SB3-* folder
    model.learn(total_timesteps=192)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert action.shape == (18,)


def test_info_says_why_the_robot_fell():
    env = gymnasium.make("HexCPG-v0", terrain="obstacles", obstacle_height=0.05, config={"fall_tilt_deg": 5.0})
    obs, info = env.reset(seed=0)
    tripod = env.unwrapped.params_to_action(hexcpg._core.gait_params("tripod"))
    causes = []
    for _ in range(40):
        obs, r, term, trunc, info = env.step(tripod)
        causes.append(info["fall_cause"])
        if term:
            break
    assert term and info["fell"]
    assert info["fall_cause"] == "tilt"
    assert all(c is None for c in causes[:-1])
