"""State reformulation of ``Pendulum-v1`` (thesis §5.2 steps 1-3).

Gymnasium observes o = [cos θ, sin θ, θ̇] (θ = 0 upright, rad and rad/s). The model state
is x = [sin θ, cos θ, θ̇]: the angle enters through its sine and cosine, so the state has
no wrap-around at ±π and the upright pose is one point, (0, 1, 0). Positions (whose
variances the uncertainty-aware space reads, Eq. 3.6) are entries 0-1, the velocity is 2.
"""

from __future__ import annotations

import numpy as np

from trmbrl.errors import ShapeError

POSITION_INDICES = (0, 1)
VELOCITY_INDICES = (2,)


class PendulumState:
    """x = [sin θ, cos θ, θ̇] from Gymnasium's observation [cos θ, sin θ, θ̇]."""

    dim = 3
    position_indices = POSITION_INDICES
    velocity_indices = VELOCITY_INDICES

    def __call__(self, observation, info: dict | None = None) -> np.ndarray:
        o = np.asarray(observation, dtype=np.float64)
        if o.shape != (3,):
            raise ShapeError(f"Pendulum-v1 observations have shape (3,), got {o.shape}")
        return np.array([o[1], o[0], o[2]])

    @staticmethod
    def angle(x) -> np.ndarray:
        """θ in (-π, π] (0 upright) from states x (..., 3)."""
        x = np.asarray(x, dtype=np.float64)
        return np.arctan2(x[..., 0], x[..., 1])
