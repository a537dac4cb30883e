"""scripts/train_rl.py: a CPU-second budget, checkpoints with their records, and a resumed run
that continues from the latest checkpoint (its CPU seconds counted towards the budget)."""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

TINY = {"n_steps": 64, "batch_size": 64, "n_epochs": 1}


def test_a_cpu_budget_checkpoints_and_resumes(tmp_path):
    import train_rl

    kw = dict(seed=3, out=tmp_path, max_episode_steps=16, progress=False, hyper=TINY, checkpoint_cpu=1.0)
    m1 = train_rl.train("ppo", cpu_seconds=2.0, **kw)
    assert m1["resumes"] == 0 and m1["cpu_seconds"] >= 2.0 and m1["env_steps"] > 0
    folder = tmp_path / "ppo-seed3"
    recs = train_rl.checkpoints(folder)
    assert len(recs) >= 2 and recs[-1]["env_steps"] == m1["env_steps"]
    assert all((folder / "checkpoints" / f"step{r['env_steps']}.vecnormalize.pkl").is_file() for r in recs)
    # The same budget again: the finished run is left alone.
    assert train_rl.train("ppo", cpu_seconds=2.0, **kw) == m1
    # A larger budget resumes from the latest checkpoint.
    m2 = train_rl.train("ppo", cpu_seconds=3.5, **kw)
    assert m2["resumes"] == 1 and m2["env_steps"] > m1["env_steps"] and m2["cpu_seconds"] >= 3.5
    assert json.loads((folder / "model.json").read_text())["env_steps"] == m2["env_steps"]
