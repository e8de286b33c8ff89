"""trmbrl: task-relevant model-based reinforcement learning.

The engine (``trmbrl.models``, ``trmbrl.planning``, ``trmbrl.learning``) learns a robot's
dynamics with a Fourier-featured linear Gaussian model (thesis ch. 2), propagates
uncertainty by exact moment matching and plans with probabilistic MPC. The task-relevant
pieces (``trmbrl.states``, objectives and control spaces) are small user-written objects.
"""

from trmbrl.errors import TrmbrlError

__version__ = "0.1.0"

__all__ = ["TrmbrlError", "__version__"]
