"""State reformulation of ``Reacher-v5`` (thesis §5.2 steps 1-3): the arm only.

Gymnasium observes o = [cos q, sin q, target (x, y), q̇, fingertip - target (x, y, z)]
(q = the two joint angles, rad; positions in m). The model state is the arm's,
x = [sin q₁, sin q₂, cos q₁, cos q₂, q̇₁, q̇₂]: angles enter through their sines and cosines
(q₁ turns without limit, so x has no wrap-around). The target is drawn per episode and
does not move, so it is no model state: the objective reads it from the observation
(``Phase.loss_of``). Positions (whose variances the uncertainty-aware space reads,
Eq. 3.6) are entries 0-3, the velocities 4-5.
"""

from __future__ import annotations

import numpy as np

from trmbrl.errors import ShapeError

OBSERVATION_SHAPE = (10,)
POSITION_INDICES = (0, 1, 2, 3)
VELOCITY_INDICES = (4, 5)


def _checked(observation) -> np.ndarray:
    o = np.asarray(observation, dtype=np.float64)
    if o.shape != OBSERVATION_SHAPE:
        raise ShapeError(f"Reacher-v5 observations have shape {OBSERVATION_SHAPE}, got {o.shape}")
    return o


class ReacherState:
    """x = [sin q, cos q, q̇] (6,) from Gymnasium's observation (10,)."""

    dim = 6
    position_indices = POSITION_INDICES
    velocity_indices = VELOCITY_INDICES

    def __call__(self, observation, info: dict | None = None) -> np.ndarray:
        o = _checked(observation)
        return np.concatenate([o[2:4], o[0:2], o[6:8]])

    @staticmethod
    def target(observation) -> np.ndarray:
        """The episode's target (x, y) [m] in the observation (the target joints' qpos)."""
        return _checked(observation)[4:6].copy()

    @staticmethod
    def angles(x) -> np.ndarray:
        """q in (-π, π] from states x (..., 6), (..., 2)."""
        x = np.asarray(x, dtype=np.float64)
        return np.arctan2(x[..., 0:2], x[..., 2:4])
