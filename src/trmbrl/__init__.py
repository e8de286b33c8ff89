"""trmbrl: task-relevant model-based reinforcement learning.

The engine (``trmbrl.models``, ``trmbrl.planning``, ``trmbrl.learning``, ``trmbrl.states``)
learns a robot's dynamics with a Fourier-featured linear Gaussian model (thesis ch. 2),
propagates uncertainty by exact moment matching and plans with probabilistic MPC. Each
task (``trmbrl.tasks.<name>``) is one folder: env, state, objective, control space, the
:class:`~trmbrl.learning.Task` and its experiments; ``trmbrl.lab`` is the experiment
tooling. Importing ``trmbrl`` registers the Gymnasium ids (``trmbrl/ToyArm-v0``, ...).
"""

from trmbrl.envs import register_envs
from trmbrl.errors import TrmbrlError

__version__ = "0.1.0"

register_envs()

__all__ = ["TrmbrlError", "__version__", "register_envs"]
