"""hexcpg: an 18-joint hexapod driven by a task-space CPG, simulated in Rust (rapier3d).

Importing the package registers ``HexCPG-v0`` and ``HexCPG-v1`` with Gymnasium::

    import gymnasium, hexcpg
    env = gymnasium.make("HexCPG-v0", task="path", terrain="obstacles")
    vec = gymnasium.make_vec("HexCPG-v0", num_envs=4, vectorization_mode="vector_entry_point")

``HexCPG-v1`` (``HexCPGEnvV1``) is the same environment with the obstacle ahead ``H`` appended
to the observation (entry 29), the terrain input of models trained with
``hexcpg train --descriptor obstacle-ahead``.

and ``HexCPGRemote-v0``, the same env served by ``hexcpg serve`` (dm_env_rpc over gRPC; the
extra ``hexcpg[server]``)::

    env = gymnasium.make("HexCPGRemote-v0", address="127.0.0.1:50051", terrain="obstacles")
"""

import gymnasium

from . import _core
from .env import HexCPGEnv, HexCPGEnvV1
from .pgm import PGMPolicy
from .vector import HexCPGVectorEnv, HexCPGVectorEnvV1

# The genetic algorithm (Rust): ask/tell, the batch evaluator, the sweep of ``hexcpg ga``.
GeneticAlgorithm = _core.GeneticAlgorithm
GASweep = _core.GASweep
score_genomes = _core.score_genomes
evaluate_jobs = _core.evaluate_jobs
sweep_config = _core.sweep_config

__all__ = [
    "HexCPGEnv",
    "HexCPGEnvV1",
    "HexCPGVectorEnv",
    "HexCPGVectorEnvV1",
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

# The ids, their classes and (for the in-process envs) their vector classes.
_REGISTRATIONS = (
    ("HexCPG-v0", "hexcpg.env:HexCPGEnv", "hexcpg.vector:HexCPGVectorEnv"),
    ("HexCPG-v1", "hexcpg.env:HexCPGEnvV1", "hexcpg.vector:HexCPGVectorEnvV1"),
    ("HexCPGRemote-v0", "hexcpg.remote:RemoteEnv", None),
    ("HexCPGRemote-v1", "hexcpg.remote:RemoteEnvV1", None),
)
for _id, _entry, _vector in _REGISTRATIONS:
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, vector_entry_point=_vector,
                           max_episode_steps=MAX_EPISODE_STEPS)
del _id, _entry, _vector
