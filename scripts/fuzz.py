#!/usr/bin/env python3
"""Property-based fuzzing of the Python API with hypothesis: generated (mostly hostile) inputs to
``HexCPGEnv`` (constructor, ``reset`` options, actions), ``HexCPGVectorEnv``,
``HexCPGSB3VecEnv`` and ``PGMPolicy.predict``.

Every case must end in one of two ways:

- ``ok``: the call worked, and every observation it returned has the observation space's shape
  and dtype, is finite and lies inside the space; rewards and the numeric infos are finite;
  actions (``PGMPolicy``) are finite and in ``[-1, 1]``;
- ``rejected``: it raised ``ValueError``, ``TypeError`` or a ``gymnasium.error.Error`` with a
  message.

Anything else is counted as ``unexpected`` (another exception type) or ``out_of_space`` and
printed with its input. A crash (an abort of the interpreter) ends the run with a non-zero exit.

    .venv/bin/python scripts/fuzz.py --examples 2000 --json docs/data/fuzz.json

runs ``--examples`` cases per target (6 targets) from a fixed seed; ``tests/test_fuzz.py``
runs the same strategies in pytest (a few dozen examples per target; ``--long`` for thousands),
where the first bad case fails the test with hypothesis's shrunk input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any, Callable

import gymnasium
import numpy as np
from hypothesis import HealthCheck, given, seed as hseed, settings, strategies as st

import hexcpg
from hexcpg import _core
from hexcpg.env import HexCPGEnv
from hexcpg.pgm import PGMPolicy
from hexcpg.vector import HexCPGVectorEnv

#: The exception types a bad input may raise.
CLEAN_ERRORS = (ValueError, TypeError, gymnasium.error.Error)

# -- strategies ----------------------------------------------------------------------------------

#: Values of the wrong kind or out of every range.
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-320, 1e300, -1e300, float("nan"), float("inf"), 2**64, np.int64(-1),
                     np.float32("nan"), np.uint8(7)]),
    st.text(max_size=6),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
    st.just(object()),
).map(lambda x: x)  # one opaque branch: `a | junk` must not flatten junk's 9 branches into `a`'s


def _weighted(*pairs: tuple[int, st.SearchStrategy]) -> st.SearchStrategy:
    """Strategy ``s_i`` with probability about ``w_i / sum(w)`` (``one_of`` flattens and weighs
    branches equally)."""
    table = [s for w, s in pairs for _ in range(w)]
    return st.integers(0, len(table) - 1).flatmap(lambda i: table[i])


def _or_junk(s: st.SearchStrategy) -> st.SearchStrategy:
    """``s`` most of the time (about 9 in 10), else junk: most cases have one bad argument at most."""
    return _weighted((9, s), (1, junk))


coord = st.floats(-300.0, 300.0, allow_nan=False) | st.sampled_from([1e300, -1e6, float("nan"), float("inf")])
waypoints = st.lists(st.lists(coord, min_size=2, max_size=2), min_size=0, max_size=6)
waypoints |= st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=5)
robot_dict = st.fixed_dictionaries({}, optional={
    "leg_scale": _or_junk(st.floats(0.0, 2.0)),
    "degraded_leg": _or_junk(st.none() | st.integers(-1, 7)),
    "degraded_strength": _or_junk(st.floats(-0.5, 1.5)),
    "degraded_locked": _or_junk(st.booleans()),
})
config = _weighted((1, junk), (6, st.fixed_dictionaries({}, optional={
    "k_e": _or_junk(st.floats(-1, 200)),
    "lookahead": _or_junk(st.floats(0, 20)),
    "goal_radius": _or_junk(st.floats(0, 20)),
    "fall_tilt_deg": _or_junk(st.floats(0, 200)),
    "settle_seconds": _or_junk(st.floats(-1, 3)),
    "param_ramp_seconds": _or_junk(st.floats(-1, 3)),
    "random_start_phase": _or_junk(st.booleans()),
    "physics": st.fixed_dictionaries({}, optional={
        "rate_hz": _or_junk(st.floats(30, 3000)),
        "solver_iterations": _or_junk(st.integers(0, 40)),
        "pgs_iterations": _or_junk(st.integers(0, 40)),
        "joint_row_reuse_deg": _or_junk(st.floats(-1, 15)),
    }),
    "terrain": st.fixed_dictionaries({}, optional={
        "arena": _or_junk(st.lists(st.floats(-300, 300), min_size=4, max_size=4)),
        "friction": _or_junk(st.floats(-1, 6)),
        "clear_radius": _or_junk(st.floats(-1, 12)),
    }),
})), (1, st.just({"unknown_key": 1})))

env_kwargs = st.fixed_dictionaries({}, optional={
    "task": _or_junk(st.sampled_from(["curvature", "path"])),
    "curvature": _or_junk(st.floats(-3, 3) | st.just("random")),
    "path": _or_junk(st.sampled_from([1, 2, 3, "random", "2"]) | st.integers(-3, 6) | waypoints),
    "terrain": _or_junk(st.sampled_from(["flat", "obstacles", "course", "random"])),
    "obstacle_height": _or_junk(st.floats(-0.1, 0.3)),
    "density": _or_junk(st.floats(-1, 30)),
    "robot": _or_junk(st.sampled_from(["standard", "weak-leg"]) | robot_dict),
    "control_period": _or_junk(st.floats(-1, 3) | st.sampled_from([0.5, 1e-3, 0.0, 11.0])),
    "joints": _or_junk(st.sampled_from(["impulse", "multibody"])),
    "config": st.none() | config,
    "render_mode": st.sampled_from([None, None, "rgb_array", "rgb_array_list", "human", 3]),
    "width": _or_junk(st.integers(-5, 5000) | st.sampled_from([16, 64])),
    "height": _or_junk(st.integers(-5, 5000) | st.sampled_from([16, 48])),
    "camera": _or_junk(st.sampled_from(["chase", "side", "top", "front"])),
    "render_fps": _or_junk(st.floats(-1, 2000) | st.sampled_from([30, 1e-3])),
})
#: Constructor arguments that an env accepts cheaply (for the targets that need a working env).
plain_kwargs = st.fixed_dictionaries({}, optional={
    "task": st.sampled_from(["curvature", "path"]),
    "terrain": st.sampled_from(["flat", "obstacles", "course", "random"]),
    "path": st.sampled_from([1, 2, 3, "random"]),
    "curvature": st.floats(-2, 2) | st.just("random"),
    "robot": st.sampled_from(["standard", "weak-leg"]),
})
reset_options = _weighted((1, st.none()), (1, junk), (6, st.fixed_dictionaries({}, optional={
    "curvature": _or_junk(st.floats(-3, 3)),
    "path": _or_junk(st.sampled_from([1, 3, "random"]) | waypoints),
    "terrain": _or_junk(st.sampled_from(["flat", "obstacles", "course"])),
    "obstacle_height": _or_junk(st.floats(-0.1, 0.3)),
    "density": _or_junk(st.floats(-1, 30)),
    "robot": _or_junk(st.sampled_from(["standard", "weak-leg"]) | robot_dict),
    "episode_seed": _or_junk(st.integers(-5, 2**64 + 5)),
    "config_json": _or_junk(st.sampled_from(["{}", "{", '{"k_e": 1e9}', "[]", '{"control_period": 0}'])),
})), (1, st.just({"bogus": 1})))
reset_seed = _or_junk(st.none() | st.integers(0, 2**64 - 1) | st.integers(-5, 2**64 + 5))
action_values = st.floats(allow_nan=True, allow_infinity=True, width=32)


def _action(n: int | None) -> st.SearchStrategy:
    shape = (18,) if n is None else (n, 18)
    good = st.lists(st.floats(-1.5, 1.5), min_size=int(np.prod(shape)), max_size=int(np.prod(shape))).map(
        lambda v: np.array(v, dtype=np.float32).reshape(shape))
    wild = st.lists(action_values, min_size=int(np.prod(shape)), max_size=int(np.prod(shape))).map(
        lambda v: np.array(v, dtype=np.float32).reshape(shape))
    wrong = st.sampled_from([np.zeros(17), np.zeros((1, 18)), np.zeros((2, 2, 18)), "a" * 18, [None] * 18,
                             np.zeros(18, dtype=complex), np.zeros(18, dtype=object), [[0.0] * 18] * 3])
    return _weighted((12, good), (1, wild), (1, wrong), (1, junk))


observation = _weighted(
    (6, st.lists(st.floats(-2, 2), min_size=_core.OBS_DIM, max_size=_core.OBS_DIM).map(np.array)),
    (3, st.integers(1, 3).flatmap(lambda n: st.lists(st.floats(-5, 5, width=32), min_size=n * _core.OBS_DIM,
                                                  max_size=n * _core.OBS_DIM)
                              .map(lambda v, n=n: np.array(v, dtype=np.float32).reshape(n, _core.OBS_DIM)))),
    (1, st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=_core.OBS_DIM, max_size=_core.OBS_DIM)
     .map(np.array)),
    (1, st.sampled_from([np.zeros(28), np.zeros((2, 2, 29)), np.zeros((0, 29)), "obs", np.zeros(29, dtype=object)])),
    (1, junk),
)

# -- checks ------------------------------------------------------------------------------------


class OutOfSpace(Exception):
    """An accepted input produced a value outside its space or a non-finite value."""


def _check_obs(obs: Any, space: gymnasium.spaces.Box, what: str) -> None:
    a = np.asarray(obs)
    if a.shape != space.shape or a.dtype != space.dtype:
        raise OutOfSpace(f"{what}: shape {a.shape} dtype {a.dtype}, space {space.shape} {space.dtype}")
    if not np.all(np.isfinite(a)):
        raise OutOfSpace(f"{what}: non-finite observation {a}")
    if not space.contains(a):
        raise OutOfSpace(f"{what}: observation outside the space: {a}")


def _check_finite(x: Any, what: str) -> None:
    v = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(v)):
        raise OutOfSpace(f"{what}: non-finite value {x}")


def _check_info(info: dict, what: str) -> None:
    for k, v in info.items():
        if isinstance(v, (float, int, np.ndarray, np.floating)) and not isinstance(v, bool):
            if np.asarray(v).dtype.kind in "fiu":
                _check_finite(v, f"{what} info[{k!r}]")


def run_env(case: dict) -> None:
    """Constructor, reset (seed, options), then up to 2 steps."""
    env = HexCPGEnv(**case["kwargs"])
    obs, info = env.reset(seed=case["seed"], options=case["options"])
    _check_obs(obs, env.observation_space, "reset")
    for a in case["actions"]:
        obs, r, term, trunc, info = env.step(a)
        _check_obs(obs, env.observation_space, "step")
        _check_finite(r, "reward")
        _check_info(info, "step")
        if term:
            break
    if case["render"] and env.render_mode is not None:
        # Frames are drawn at the env's size (hypothesis may ask for 4096 x 4096: keep those to
        # the constructor's checks).
        w, h = env.unwrapped._size
        if w * h <= 256 * 256:
            out = env.render()
            frames = out if env.render_mode == "rgb_array_list" else [out]
            if not frames or any(f is None or f.shape != (h, w, 3) for f in frames):
                raise OutOfSpace("render: no frame of the env's size")


def run_step_before_reset(case: dict) -> None:
    """Stepping, rendering or summarising an env that was never reset."""
    env = HexCPGEnv(**case["kwargs"])
    getattr(env, case["call"])(*([case["action"]] if case["call"] == "step" else []))


def run_vector(case: dict) -> None:
    vec = HexCPGVectorEnv(num_envs=case["num_envs"], max_episode_steps=case["max_steps"],
                          threads=case["threads"], **case["kwargs"])
    obs, info = vec.reset(seed=case["seed"])
    _check_obs(obs, vec.observation_space, "vector reset")
    for a in case["actions"]:
        obs, r, term, trunc, info = vec.step(a)
        _check_obs(obs, vec.observation_space, "vector step")
        _check_finite(r, "vector rewards")


def run_sb3(case: dict) -> None:
    from hexcpg.sb3 import HexCPGSB3VecEnv

    venv = HexCPGSB3VecEnv(num_envs=case["num_envs"], max_episode_steps=case["max_steps"],
                           threads=case["threads"], **case["kwargs"])
    venv.seed(case["seed"])
    space = gymnasium.spaces.Box(-hexcpg.env.OBS_BOUND, hexcpg.env.OBS_BOUND, (venv.num_envs, _core.OBS_DIM),
                                 np.float32)
    obs = venv.reset()
    _check_obs(obs, space, "sb3 reset")
    for a in case["actions"]:
        obs, r, dones, infos = venv.step(a)
        _check_obs(obs, space, "sb3 step")
        _check_finite(r, "sb3 rewards")


_POLICY: PGMPolicy | None = None


def run_pgm(case: dict) -> None:
    global _POLICY
    if case["fresh"]:
        pol = PGMPolicy(beam_width=case["beam_width"], switch_margin=case["switch_margin"])
    else:
        _POLICY = _POLICY or PGMPolicy()
        pol = _POLICY
    actions, state = pol.predict(case["observation"], state=case["state"], episode_start=case["episode_start"],
                                 deterministic=case["deterministic"])
    a = np.asarray(actions)
    n = 1 if a.ndim == 1 else a.shape[0]
    if a.shape[-1:] != (18,) or a.dtype != np.float32 or not np.all(np.isfinite(a)) or np.abs(a).max() > 1.0:
        raise OutOfSpace(f"pgm: actions {a}")
    if np.asarray(state).shape != (n, len(hexcpg.pgm.PGM_PARAM_NAMES)):
        raise OutOfSpace(f"pgm: state shape {np.asarray(state).shape}")


def _vec_case(n_max: int) -> st.SearchStrategy:
    return st.integers(1, n_max).flatmap(lambda n: st.fixed_dictionaries({
        "num_envs": _or_junk(st.just(n)),
        "max_steps": _or_junk(st.none() | st.integers(1, 3) | st.integers(-2, 0)),
        "threads": _or_junk(st.just(0) | st.integers(1, 3) | st.sampled_from([-1, 10**9])),
        "kwargs": plain_kwargs,
        "seed": _or_junk(st.none() | st.integers(0, 2**31)),
        "actions": st.lists(_action(n), max_size=2),
    }))


#: name -> (strategy of cases, runner)
TARGETS: dict[str, tuple[st.SearchStrategy, Callable[[dict], None]]] = {
    "env_constructor": (st.fixed_dictionaries({
        "kwargs": env_kwargs, "seed": st.none() | st.integers(0, 2**31), "options": st.none(),
        "actions": st.lists(_action(None), max_size=1), "render": st.booleans()}), run_env),
    "env_reset": (st.fixed_dictionaries({
        "kwargs": plain_kwargs, "seed": reset_seed, "options": reset_options,
        "actions": st.lists(_action(None), max_size=1), "render": st.just(False)}), run_env),
    "env_step": (st.fixed_dictionaries({
        "kwargs": plain_kwargs, "seed": st.integers(0, 2**31), "options": st.none(),
        "actions": st.lists(_action(None), min_size=1, max_size=3), "render": st.booleans()}), run_env),
    "env_unreset": (st.fixed_dictionaries({
        "kwargs": plain_kwargs, "call": st.sampled_from(["step", "summary", "render"]),
        "action": _action(None)}), run_step_before_reset),
    "vector_env": (_vec_case(3), run_vector),
    "sb3_vec_env": (_vec_case(3), run_sb3),
    "pgm_predict": (st.fixed_dictionaries({
        "fresh": st.sampled_from([False, False, False, True]),
        "beam_width": _or_junk(st.integers(1, 40)),
        "switch_margin": _or_junk(st.floats(0, 5)),
        "observation": observation,
        "state": _or_junk(st.none() | st.lists(st.floats(allow_nan=True), min_size=9, max_size=9).map(np.array)),
        "episode_start": _or_junk(st.none() | st.booleans()),
        "deterministic": _or_junk(st.booleans())}), run_pgm),
    "pgm_constructor": (st.fixed_dictionaries({
        "fresh": st.just(True),
        "beam_width": _or_junk(st.integers(-2, 2000)),
        "switch_margin": _or_junk(st.floats(-1, 5)),
        "observation": st.just(np.zeros(_core.OBS_DIM)),
        "state": st.none(), "episode_start": st.none(), "deterministic": st.just(True)}), run_pgm),
}


def classify(runner: Callable[[dict], None], case: dict) -> tuple[str, str]:
    """``(outcome, detail)``: ``ok``, ``rejected``, ``unexpected`` or ``out_of_space``."""
    try:
        runner(case)
    except OutOfSpace as e:
        return "out_of_space", str(e)
    except CLEAN_ERRORS as e:
        if not str(e):
            return "unexpected", f"{type(e).__name__} without a message"
        return "rejected", f"{type(e).__name__}: {e}"
    except Exception as e:  # noqa: BLE001 - counting them is the point
        return "unexpected", f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=4)}"
    except BaseException as e:  # a pyo3 PanicException derives from BaseException
        if isinstance(e, (KeyboardInterrupt, SystemExit)):
            raise
        return "unexpected", f"{type(e).__name__}: {e}"
    return "ok", ""


def fuzz(target: str, examples: int, seed: int, on_case: Callable[[str, str, dict], None] | None = None) -> None:
    """Runs ``examples`` hypothesis cases of ``target`` from ``seed``, calling
    ``on_case(outcome, detail, case)`` for each. Without ``on_case`` the first bad case raises
    ``AssertionError`` and hypothesis shrinks it to a minimal input (the tests' mode)."""
    strategy, runner = TARGETS[target]

    @hseed(seed)
    @settings(max_examples=examples, deadline=None, database=None, derandomize=False,
              suppress_health_check=list(HealthCheck), print_blob=False)
    @given(case=strategy)
    def go(case):
        outcome, detail = classify(runner, case)
        if on_case is not None:
            on_case(outcome, detail, case)
        elif outcome in ("unexpected", "out_of_space"):
            raise AssertionError(f"{target}: {outcome}: {detail}")

    go()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=int, default=200, help="cases per target (default 200)")
    ap.add_argument("--seed", type=int, default=0, help="hypothesis seed (default 0)")
    ap.add_argument("--targets", default=",".join(TARGETS), help="comma-separated targets (default: all)")
    ap.add_argument("--json", type=Path, help="write the counts to this JSON file")
    args = ap.parse_args(argv)
    if args.examples < 1:
        ap.error("--examples must be at least 1")
    targets = [t for t in args.targets.split(",") if t]
    for t in targets:
        if t not in TARGETS:
            ap.error(f"--targets: unknown target {t!r}; allowed: {', '.join(TARGETS)}")
    report: dict[str, Any] = {"command": "scripts/fuzz.py " + " ".join(argv if argv is not None else sys.argv[1:]),
                              "seed": args.seed, "examples_per_target": args.examples, "targets": {}}
    bad_total = 0
    t_start = time.time()
    for t in targets:
        counts: Counter[str] = Counter()
        bad: list[dict] = []
        t0 = time.time()

        def on_case(outcome: str, detail: str, case: dict, counts=counts, bad=bad) -> None:
            counts[outcome] += 1
            if outcome in ("unexpected", "out_of_space") and len(bad) < 20:
                bad.append({"outcome": outcome, "detail": detail[:2000], "case": repr(case)[:2000]})

        fuzz(t, args.examples, args.seed, on_case)
        n = sum(counts.values())
        bad_total += counts["unexpected"] + counts["out_of_space"]
        report["targets"][t] = {"cases": n, **{k: counts[k] for k in ("ok", "rejected", "unexpected", "out_of_space")},
                                "seconds": round(time.time() - t0, 1), "examples_of_bad": bad}
        print(f"{t:>16}: {n:6d} cases  ok {counts['ok']:6d}  rejected {counts['rejected']:6d}  "
              f"unexpected {counts['unexpected']:3d}  out_of_space {counts['out_of_space']:3d}  "
              f"({time.time() - t0:.0f} s)", flush=True)
        for b in bad[:5]:
            print(f"  {b['outcome']}: {b['detail'][:600]}\n    case: {b['case'][:600]}", flush=True)
    total = sum(v["cases"] for v in report["targets"].values())
    report["total_cases"] = total
    report["total_bad"] = bad_total
    report["seconds"] = round(time.time() - t_start, 1)
    print(f"total: {total} cases, {bad_total} unexpected or out of space ({report['seconds']:.0f} s)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    return 1 if bad_total else 0


if __name__ == "__main__":
    sys.exit(main())
