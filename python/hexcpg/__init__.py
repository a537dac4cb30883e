"""hexcpg: an 18-joint hexapod driven by a task-space CPG, simulated in Rust (rapier3d).

Importing the package registers ``HexCPG-v0`` to ``HexCPG-v3`` with Gymnasium::

    import gymnasium, hexcpg
    env = gymnasium.make("HexCPG-v0", task="path", terrain="obstacles")
    vec = gymnasium.make_vec("HexCPG-v0", num_envs=4, vectorization_mode="vector_entry_point")

``HexCPG-v1`` (``HexCPGEnvV1``) is the same environment with the obstacle ahead ``H`` appended
to the observation (entry 29), the terrain input of models trained with
``hexcpg train --descriptor obstacle-ahead``. ``HexCPG-v2`` and ``-v3`` are v0 and v1 on the
default physics (120 Hz, 2 x 4 PGS passes; v0 and v1 keep 240 Hz, 1 x 4), the physics of
``hexcpg evaluate`` and of every shipped result.

and ``HexCPGRemote-v0`` to ``-v3``, the same envs served by ``hexcpg serve`` (dm_env_rpc over gRPC; the
extra ``hexcpg[server]``)::

    env = gymnasium.make("HexCPGRemote-v0", address="127.0.0.1:50051", terrain="obstacles")
"""

import gymnasium

from . import _core
from .env import HexCPGEnv, HexCPGEnvV1, HexCPGEnvV2, HexCPGEnvV3
from .pgm import PGMPolicy
from .vector import HexCPGVectorEnv, HexCPGVectorEnvV1, HexCPGVectorEnvV2, HexCPGVectorEnvV3

# The genetic algorithm (Rust): ask/tell, the batch evaluator, the sweep of ``hexcpg ga``.
GeneticAlgorithm = _core.GeneticAlgorithm
GASweep = _core.GASweep
score_genomes = _core.score_genomes
evaluate_jobs = _core.evaluate_jobs
sweep_config = _core.sweep_config

__all__ = [
    "HexCPGEnv",
    "HexCPGEnvV1",
    "HexCPGEnvV2",
    "HexCPGEnvV3",
    "HexCPGVectorEnv",
    "HexCPGVectorEnvV1",
    "HexCPGVectorEnvV2",
    "HexCPGVectorEnvV3",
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
    ("HexCPG-v2", "hexcpg.env:HexCPGEnvV2", "hexcpg.vector:HexCPGVectorEnvV2"),
    ("HexCPG-v3", "hexcpg.env:HexCPGEnvV3", "hexcpg.vector:HexCPGVectorEnvV3"),
    ("HexCPGRemote-v0", "hexcpg.remote:RemoteEnv", None),
    ("HexCPGRemote-v1", "hexcpg.remote:RemoteEnvV1", None),
    ("HexCPGRemote-v2", "hexcpg.remote:RemoteEnvV2", None),
    ("HexCPGRemote-v3", "hexcpg.remote:RemoteEnvV3", None),
)
for _id, _entry, _vector in _REGISTRATIONS:
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, vector_entry_point=_vector,
                           max_episode_steps=MAX_EPISODE_STEPS)
del _id, _entry, _vector
