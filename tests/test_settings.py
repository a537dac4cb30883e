"""Every setting is checked when given, whether or not the task reads it (docs/design.md section
13, "Settings"): property-based tests (hypothesis) over every per-episode setting for every task,
through every front end a user reaches them by: the env's keywords, its ``reset`` options, the
vector env's keywords, and a remote world's CreateWorld settings and Reset options
(``hexcpg serve`` on loopback). An out-of-range value is always rejected (``ValueError`` /
``TypeError`` naming the setting; the server's in-band INVALID_ARGUMENT arrives as
``ValueError``), never silently used; a valid value of a setting the task ignores changes
nothing."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings, strategies as st

from hexcpg import _core
from hexcpg.env import HexCPGEnv
from hexcpg.vector import HexCPGVectorEnv

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release" / "hexcpg"
TASKS = ("curvature", "path")

non_finite = st.sampled_from([math.nan, math.inf, -math.inf])


def _outside(lo: float, hi: float) -> st.SearchStrategy:
    """Numbers outside ``[lo, hi]`` (and the non-finite ones)."""
    return st.one_of(st.floats(max_value=lo, exclude_max=True, allow_infinity=False, allow_nan=False)
                     .filter(lambda x: x < lo - 1e-9),
                     st.floats(min_value=hi, exclude_min=True, allow_infinity=False, allow_nan=False)
                     .filter(lambda x: x > hi + 1e-9),
                     non_finite)


#: Words that are no setting's value (no digits, none of the names a setting accepts).
ACCEPTED_WORDS = {"random", "flat", "obstacles", "course", *_core.ROBOT_PRESETS}
word = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_-", min_size=1, max_size=8).filter(
    lambda s: s not in ACCEPTED_WORDS)

#: Each setting's bad values: out of its range or of the wrong kind.
BAD = {
    "curvature": st.one_of(_outside(-2.0, 2.0), word),
    "path": st.one_of(st.integers(max_value=0), st.integers(min_value=4, max_value=2**62), word,
                      st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), max_size=1),
                      st.lists(st.tuples(non_finite, st.floats(-5, 5)), min_size=2, max_size=3)),
    "terrain": word,
    "obstacle_height": _outside(0.0, 0.15),
    "density": _outside(0.0, 20.0),
    "robot": word,
}
#: A valid value of each setting other than its default.
GOOD = {"curvature": 1.5, "path": 2}


def _names(option: str, e: Exception) -> bool:
    return option in str(e)


def _case():
    return st.tuples(st.sampled_from(TASKS), st.sampled_from(sorted(BAD))).flatmap(
        lambda to: st.tuples(st.just(to[0]), st.just(to[1]), BAD[to[1]]))


def _value(v):
    return [list(p) for p in v] if isinstance(v, list) else v


PROPERTY = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@seed(37)
@PROPERTY
@given(_case())
def test_a_bad_setting_is_rejected_at_construction_for_every_task(case):
    task, option, v = case
    with pytest.raises((ValueError, TypeError)) as e:
        HexCPGEnv(task=task, **{option: _value(v)})
    assert _names(option, e.value), f"{task}/{option}={v!r}: {e.value}"


@seed(37)
@PROPERTY
@given(_case())
def test_a_bad_reset_option_is_rejected_for_every_task(case):
    task, option, v = case
    env = HexCPGEnv(task=task, path=1)
    with pytest.raises((ValueError, TypeError)) as e:
        env.reset(seed=0, options={option: _value(v)})
    assert _names(option, e.value), f"{task}/{option}={v!r}: {e.value}"


@seed(37)
@settings(PROPERTY, max_examples=20)
@given(_case())
def test_a_bad_setting_is_rejected_by_the_vector_env(case):
    task, option, v = case
    with pytest.raises((ValueError, TypeError)) as e:
        HexCPGVectorEnv(num_envs=2, task=task, **{option: _value(v)})
    assert _names(option, e.value), f"{task}/{option}={v!r}: {e.value}"


@pytest.mark.parametrize("task,option", [("curvature", "path"), ("path", "curvature")])
def test_a_valid_ignored_setting_changes_nothing(task, option):
    base = HexCPGEnv(task=task, path=1)
    other = HexCPGEnv(task=task, **{"path": 1, option: GOOD[option]})
    a, _ = base.reset(seed=3)
    b, _ = other.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    for _ in range(3):
        act = np.zeros(18, np.float32)
        ra, rb = base.step(act), other.step(act)
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[1] == rb[1]


# -- remote ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def server():
    pytest.importorskip("dm_env_rpc")
    from hexcpg.remote import LocalServer

    with LocalServer(BIN, "--threads", "1", "--max-worlds", "8") as s:
        yield s


@seed(37)
@settings(PROPERTY, max_examples=25)
@given(case=_case())
def test_a_bad_setting_is_rejected_by_a_remote_world(server, case):
    from hexcpg.remote import RemoteEnv

    task, option, v = case
    with pytest.raises((ValueError, TypeError)) as e:
        RemoteEnv(server.address, task=task, **{option: _value(v)}).close()
    assert _names(option, e.value), f"{task}/{option}={v!r}: {e.value}"


@seed(37)
@settings(PROPERTY, max_examples=25)
@given(case=_case())
def test_a_bad_reset_option_is_rejected_by_a_remote_world(server, case):
    from hexcpg.remote import RemoteEnv

    task, option, v = case
    env = RemoteEnv(server.address, task=task, path=1)
    try:
        with pytest.raises((ValueError, TypeError)) as e:
            env.reset(seed=0, options={option: _value(v)})
        assert _names(option, e.value), f"{task}/{option}={v!r}: {e.value}"
    finally:
        env.close()
