"""RLlib (Ray) trains PPO on HexCPG-v0 with its own env runner: one training iteration, its
checkpoint, and a resumed second iteration (``scripts/rllib_train.py``, the ``hexcpg[rllib]``
extra)."""

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))


def test_one_rllib_iteration_trains_checkpoints_and_resumes(tmp_path):
    pytest.importorskip("ray.rllib", reason="needs the hexcpg[rllib] extra (scripts/setup.sh installs it)")
    import rllib_train

    meta = rllib_train.train(iterations=1, env_runners=1, envs=1, out=tmp_path, max_episode_steps=20, batch=200,
                             progress=False)
    assert meta["engine"] == "rllib" and meta["iterations"] == 1
    assert meta["env_steps"] >= 200 and meta["env_steps_per_s"] > 0
    folder = tmp_path / "rllib-ppo-seed0"
    assert (folder / "checkpoint").is_dir() and json.loads((folder / "model.json").read_text())["iterations"] == 1
    meta2 = rllib_train.train(iterations=2, env_runners=1, envs=1, out=tmp_path, max_episode_steps=20, batch=200,
                              progress=False)
    assert meta2["iterations"] == 2 and meta2["env_steps"] > meta["env_steps"]
