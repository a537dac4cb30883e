"""``hexcpg.PGMPolicy``: the paper's PGM controller as a stable-baselines3-style policy.

Each call to :meth:`PGMPolicy.predict` is one control period of the closed loop: the
observation's commanded curvature ``B`` (Pure Pursuit's on a path task), roughness ``E`` and robot
model ``M`` go through the PGM's beam search (in Rust); the most probable parameter set ``P*``
(with the phase-pattern hysteresis of ``switch_margin``) is expanded to the 18 CPG parameters and
returned as an action in ``[-1, 1]^18``::

    import gymnasium, hexcpg
    # E over 1 m, as in ``hexcpg evaluate`` (the environment's default is 0.5 m).
    env = gymnasium.make("HexCPG-v0", task="path", path=2, terrain="course",
                         config={"heightmap": {"roughness_radius": 1.0, "half_extent": 1.0}})
    policy = hexcpg.PGMPolicy.default()
    obs, info = env.reset(seed=0)
    state, start = None, True
    while True:
        action, state = policy.predict(obs, state=state, episode_start=start)
        obs, reward, terminated, truncated, info = env.step(action)
        start = False
        if terminated or truncated:
            break

Observations are float32 in the environment, so ``E`` and ``B`` reach the PGM rounded to float32;
``hexcpg evaluate`` (Rust) uses the float64 values, which can change a decision at a bin boundary.
"""
from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from . import _core
from .env import _integer, observation_batch

#: Default beam width ``K`` (Rust ``controller::DEFAULT_BEAM_WIDTH``).
DEFAULT_BEAM_WIDTH = _core.DEFAULT_BEAM_WIDTH
#: Default phase-pattern hysteresis (nats; Rust ``controller::DEFAULT_SWITCH_MARGIN``); 0 is the
#: paper's plain controller.
DEFAULT_SWITCH_MARGIN = _core.DEFAULT_SWITCH_MARGIN
#: Names of the 9 PGM parameters (the state's columns; Rust ``PGM_PARAM_NAMES``).
PGM_PARAM_NAMES = tuple(_core.pgm_param_names())


class PGMPolicy:
    """The PGM controller with the ``predict`` interface of stable-baselines3 policies.

    ``model`` is a path to a model file (``hexcpg train --out``), its JSON text, or ``None``
    for the model embedded in this build (also :meth:`default`). ``beam_width`` is ``K``;
    ``switch_margin`` (nats) keeps the current phase pattern unless the unconstrained most
    probable set beats the best set with the pattern kept by more than it (0 = replan freely).

    The controller state of each batch index is the PGM parameter set in force, an array of
    shape ``(n, 9)`` (columns :data:`PGM_PARAM_NAMES`; a row of NaN = no state). ``predict``
    returns it; pass it back with ``state=`` (or leave ``state=None`` to use the state the
    policy keeps itself), and set ``episode_start[i]`` when episode ``i`` has just been reset.
    """

    def __init__(self, model: str | os.PathLike | None = None, beam_width: int = DEFAULT_BEAM_WIDTH,
                 switch_margin: float = DEFAULT_SWITCH_MARGIN):
        if model is None:
            text = None
        elif isinstance(model, (str, os.PathLike)):
            s = os.fspath(model)
            if s.lstrip().startswith("{"):
                text = s
            else:
                try:
                    with open(s, encoding="utf-8") as f:
                        text = f.read()
                except OSError as e:
                    raise ValueError(f"cannot read model {s}: {e}") from None
        else:
            raise TypeError(f"model must be a path, JSON text or None, got {type(model).__name__}")
        beam_width = _integer("beam_width", beam_width, 1, 1000)
        try:
            margin = float(switch_margin)
        except (TypeError, ValueError):
            raise TypeError(f"switch_margin must be a number, got {switch_margin!r}") from None
        if not (np.isfinite(margin) and margin >= 0.0):
            raise ValueError(f"switch_margin = {switch_margin} must be finite and >= 0")
        self._core = _core.PgmCore(text)
        self.beam_width = beam_width
        self.switch_margin = margin
        self._state: np.ndarray | None = None

    @classmethod
    def default(cls, **kwargs: Any) -> "PGMPolicy":
        """The policy with the model shipped in this build (``policy/data/pgm_model.json``)."""
        return cls(None, **kwargs)

    @property
    def training_report(self) -> dict:
        """The model's training report (per-factor held-out accuracy and log-likelihood)."""
        return json.loads(self._core.report_json())

    def reset(self) -> None:
        """Forgets the state the policy keeps for ``state=None`` calls."""
        self._state = None

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Actions for a single observation (shape ``(29,)`` -> ``(18,)``) or a batch
        (``(n, 29)`` -> ``(n, 18)``), float32 in ``[-1, 1]``, and the new state ``(n, 9)``.

        The PGM controller is deterministic (the most probable set); ``deterministic=False``
        is accepted for interface compatibility and gives the same actions.
        """
        obs, single = observation_batch(observation)
        n, n_params = obs.shape[0], len(PGM_PARAM_NAMES)
        if state is None:
            st = self._state if self._state is not None and self._state.shape == (n, n_params) else None
            st = np.full((n, n_params), np.nan) if st is None else st.copy()
        else:
            try:
                st = np.array(state, dtype=np.float64)
            except (TypeError, ValueError) as e:
                raise TypeError(f"state must be convertible to a float array: {e}") from None
            if st.shape == (n_params,) and n == 1:
                st = st[None, :]
            if st.shape != (n, n_params):
                raise ValueError(f"state must have shape ({n}, {n_params}), got {st.shape}")
        if episode_start is not None:
            es = np.asarray(episode_start)
            if es.ndim == 0:
                es = np.full(n, bool(es))
            if es.shape != (n,):
                raise ValueError(f"episode_start must have shape ({n},), got {es.shape}")
            st[es.astype(bool)] = np.nan
        actions, new_state, _ = self._core.act(obs, np.ascontiguousarray(st), self.beam_width, self.switch_margin)
        self._state = new_state.copy()
        return (actions[0] if single else actions), new_state

    def distribution(self, observation: Any, k: int | None = None) -> list[dict] | list[list[dict]]:
        """The beam search's top-``k`` parameter sets (default ``k`` = beam width) for an
        observation (or each row of a batch): dicts with ``params`` (the 9 named values),
        ``probability`` (normalised over the ``k``) and ``log_prob``, most probable first."""
        obs, single = observation_batch(observation)
        k = self.beam_width if k is None else k
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise TypeError(f"k must be an int, got {type(k).__name__}")
        out = [[{"params": dict(zip(PGM_PARAM_NAMES, p)), "probability": prob, "log_prob": lp} for p, prob, lp in top]
               for top in self._core.distribution(obs, int(k))]
        return out[0] if single else out
