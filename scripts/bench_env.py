#!/usr/bin/env python3
"""Environment throughput: ``--env`` (default HexCPG-v3, the newest version: on the
default physics, the physics ``hexcpg rollout`` runs) through gymnasium.make versus the Rust episode
API, the native vector env at 1 and 2 envs, and Gymnasium's MuJoCo Ant-v5, all in one run.

Every figure is the fastest of ``--repeats`` runs (the machine is shared and noisy). The Rust
figure comes from ``hexcpg rollout`` (the same tripod, flat ground, 0.5 s control period), whose
wall time covers the same per-period work (CPG, IK, physics, height map, observation).

``--physics RATE:ITERATIONS:PGS:STABILIZATION`` also times ``--env`` at that solver setting
(``config={"physics": ...}``), interleaved with its default in the same run: ``240:1:4:1`` is
HexCPG-v0's physics, the default before issue 36's switch (bit for bit the binary before it)."""

import argparse
import json
import pathlib
import subprocess
import time

import gymnasium
import numpy as np

import hexcpg
from hexcpg import _core
from rate_sweep import parse_setting  # scripts/: RATE:ITERATIONS:PGS:STABILIZATION

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Simulated seconds per env step: the default control period of the Rust ``EpisodeConfig``.
PERIOD = json.loads(_core.default_config_json())["control_period"]


def best(fn, repeats):
    return max(fn() for _ in range(repeats))


def rust_rate(steps):
    out = subprocess.run([str(ROOT / "target/release/hexcpg"), "rollout", "--seconds", str(steps * PERIOD), "--json"],
                         check=True, capture_output=True, text=True).stdout
    return steps / json.loads(out)["wall_seconds"]


def gym_rate(env_id, steps, physics=None):
    kw = {"config": {"physics": physics}} if physics else {}
    env = gymnasium.make(env_id, max_episode_steps=10 * steps, **kw)
    env.reset(seed=0)
    a = env.unwrapped.params_to_action(_core.gait_params("tripod"))
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(a)
    return steps / (time.perf_counter() - t0)


def vec_rate(env_id, n, steps):
    venv = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                              max_episode_steps=10 * steps, threads=n)
    venv.reset(seed=0)
    a = np.tile(hexcpg.HexCPGEnv().params_to_action(_core.gait_params("tripod")), (n, 1))
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(a)
    return n * steps / (time.perf_counter() - t0)


def ant_rate(steps):
    env = gymnasium.make("Ant-v5", max_episode_steps=10 * steps)
    env.reset(seed=0)
    env.action_space.seed(0)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0), env.unwrapped.dt


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="env steps per measurement (0.5 s each)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--env", default="HexCPG-v3", choices=["HexCPG-v0", "HexCPG-v1", "HexCPG-v2", "HexCPG-v3"],
                    help="the env timed (default HexCPG-v3, the newest, on the default physics)")
    ap.add_argument("--physics", metavar="RATE:ITERATIONS:PGS:STABILIZATION",
                    help="also time --env at this solver setting, interleaved with its default")
    args = ap.parse_args()
    phys = parse_setting(args.physics, "--physics") if args.physics else None
    r = {"env": args.env}
    r["rust_env_steps_per_s"] = best(lambda: rust_rate(args.steps), args.repeats)
    r["gym_env_steps_per_s"] = best(lambda: gym_rate(args.env, args.steps), args.repeats)
    r["gym_over_rust"] = r["gym_env_steps_per_s"] / r["rust_env_steps_per_s"]
    if phys:
        d, s = [], []
        for _ in range(args.repeats):
            d.append(gym_rate(args.env, args.steps))
            s.append(gym_rate(args.env, args.steps, phys))
        r["physics_setting"] = phys
        r["gym_default_interleaved_steps_per_s"] = max(d)
        r["gym_setting_steps_per_s"] = max(s)
        r["setting_over_default"] = max(s) / max(d)
    # Interleaved (1 env, 2 envs, 1 env, ...) so that a slow spell of the machine hits both.
    v1, v2 = [], []
    for _ in range(args.repeats):
        v1.append(vec_rate(args.env, 1, args.steps))
        v2.append(vec_rate(args.env, 2, args.steps))
    r["vector_1_env_steps_per_s"] = max(v1)
    r["vector_2_env_steps_per_s"] = max(v2)
    r["vector_2_over_1_per_repeat"] = [b / a for a, b in zip(v1, v2)]
    r["vector_2_over_1"] = r["vector_2_env_steps_per_s"] / r["vector_1_env_steps_per_s"]
    ant, ant_dt = max((ant_rate(20 * args.steps) for _ in range(args.repeats)), key=lambda x: x[0])
    r["ant_v5_env_steps_per_s"] = ant
    r["ant_v5_sim_s_per_wall_s"] = ant * ant_dt
    r["hexcpg_sim_s_per_wall_s"] = r["gym_env_steps_per_s"] * PERIOD
    r["hexcpg_over_ant_sim_time"] = r["hexcpg_sim_s_per_wall_s"] / r["ant_v5_sim_s_per_wall_s"]
    if args.json:
        print(json.dumps(r))
        return
    print(f"Rust episode API        {r['rust_env_steps_per_s']:8.1f} env steps/s ({PERIOD} s each)")
    print(f"gymnasium.make          {r['gym_env_steps_per_s']:8.1f} env steps/s = {r['gym_over_rust']:.3f}x Rust")
    if "physics_setting" in r:
        print(f"{args.env} at {args.physics}  {r['gym_setting_steps_per_s']:8.1f} env steps/s = "
              f"{r['setting_over_default']:.2f}x the default in the same run")
    print(f"vector env, 1 env       {r['vector_1_env_steps_per_s']:8.1f} env steps/s")
    print(f"vector env, 2 envs      {r['vector_2_env_steps_per_s']:8.1f} env steps/s = {r['vector_2_over_1']:.2f}x one env")
    print(f"Ant-v5 (MuJoCo)         {r['ant_v5_env_steps_per_s']:8.1f} env steps/s of {ant_dt} s = "
          f"{r['ant_v5_sim_s_per_wall_s']:.1f} sim s per wall s")
    print(f"{args.env:<24}{r['hexcpg_sim_s_per_wall_s']:8.1f} sim s per wall s = "
          f"{r['hexcpg_over_ant_sim_time']:.2f}x Ant-v5")


if __name__ == "__main__":
    main()
