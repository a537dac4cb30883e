"""hexcpg: an 18-joint hexapod driven by a task-space CPG, simulated in Rust (rapier3d).

Importing the package registers ``HexCPG-v0`` with Gymnasium::

    import gymnasium, hexcpg
    env = gymnasium.make("HexCPG-v0", task="path", terrain="obstacles")
    vec = gymnasium.make_vec("HexCPG-v0", num_envs=4, vectorization_mode="vector_entry_point")

and ``HexCPGRemote-v0``, the same env served by ``hexcpg serve`` (dm_env_rpc over gRPC; the
extra ``hexcpg[server]``)::

    env = gymnasium.make("HexCPGRemote-v0", address="127.0.0.1:50051", terrain="obstacles")
"""

import gymnasium

from . import _core
from .env import HexCPGEnv
from .pgm import PGMPolicy
from .vector import HexCPGVectorEnv

# The genetic algorithm (Rust): ask/tell, the batch evaluator, the sweep of ``hexcpg ga``.
GeneticAlgorithm = _core.GeneticAlgorithm
GASweep = _core.GASweep
score_genomes = _core.score_genomes
evaluate_jobs = _core.evaluate_jobs
sweep_config = _core.sweep_config

__all__ = [
    "HexCPGEnv",
    "HexCPGVectorEnv",
    "PGMPolicy",
    "GeneticAlgorithm",
    "GASweep",
    "score_genomes",
    "evaluate_jobs",
    "sweep_config",
    "_core",
]

#: Default time limit of ``HexCPG-v0``: 200 control periods (100 s of simulated time).
MAX_EPISODE_STEPS = 200

if "HexCPG-v0" not in gymnasium.registry:
    gymnasium.register(
        id="HexCPG-v0",
        entry_point="hexcpg.env:HexCPGEnv",
        vector_entry_point="hexcpg.vector:HexCPGVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )

if "HexCPGRemote-v0" not in gymnasium.registry:
    gymnasium.register(
        id="HexCPGRemote-v0",
        entry_point="hexcpg.remote:RemoteEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
