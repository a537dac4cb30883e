"""Property-based tests of the Python API (hypothesis; the strategies and checks are
``scripts/fuzz.py``'s): every generated input to the env's constructor, ``reset`` options and
actions, the vector env, the SB3 adapter and ``PGMPolicy`` either works, with finite in-space
output, or raises ``ValueError``/``TypeError``/a ``gymnasium.error.Error`` with a message.

CI runs 30 examples per target from a fixed seed; ``pytest tests/test_fuzz.py --long`` runs
2,000 (``scripts/fuzz.py --examples N`` counts the outcomes instead of stopping at the first)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
import fuzz  # noqa: E402


@pytest.mark.parametrize("target", list(fuzz.TARGETS))
def test_generated_inputs_work_or_are_rejected_cleanly(target, request):
    examples = 2000 if request.config.getoption("--long") else 30
    fuzz.fuzz(target, examples, seed=18)


def test_the_checker_catches_a_bad_outcome():
    """The classification is not vacuous: a wrong exception type and an out-of-space value are
    caught, a clean rejection is not."""
    def raises(e):
        def run(_case):
            raise e
        return run

    assert fuzz.classify(raises(ZeroDivisionError("x")), {})[0] == "unexpected"
    assert fuzz.classify(raises(OverflowError("x")), {})[0] == "unexpected"
    assert fuzz.classify(raises(ValueError("")), {})[0] == "unexpected"
    assert fuzz.classify(raises(ValueError("density = -1 is out of range")), {})[0] == "rejected"
    assert fuzz.classify(raises(fuzz.OutOfSpace("obs")), {})[0] == "out_of_space"
    import gymnasium
    import numpy as np

    space = gymnasium.spaces.Box(-1000, 1000, (29,), np.float32)
    with pytest.raises(fuzz.OutOfSpace):
        fuzz._check_obs(np.full(29, np.nan, np.float32), space, "t")
    with pytest.raises(fuzz.OutOfSpace):
        fuzz._check_obs(np.full(29, 2e3, np.float32), space, "t")
    fuzz._check_obs(np.zeros(29, np.float32), space, "t")
