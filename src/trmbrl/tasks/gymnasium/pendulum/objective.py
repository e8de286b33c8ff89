"""The objective of the swing-up: the upright pose (thesis §5.2 step 4, Eq. 3.2).

ℓ(s) = E[(sin θ)² + (cos θ - 1)²] + w_θ̇ E[θ̇²] + w_u u², the expected squared distance of
the pendulum's tip (unit length) from upright plus small velocity and torque terms, under
the predicted belief x ~ N(μ, diag Σ) read from s = [μ, diag Σ]. It is the generic
:class:`~trmbrl.planning.QuadraticLoss` with Q = diag(1, 1, w_θ̇), R = w_u and
x* = (0, 1, 0); its expectation adds the variances, so uncertain predictions cost more.
The weights follow the ratios of Gymnasium's own reward (θ² + 0.1 θ̇² + 0.001 u²).
"""

from __future__ import annotations

import numpy as np

from trmbrl.planning import QuadraticLoss

#: x* of the upright pose in x = [sin θ, cos θ, θ̇].
UPRIGHT = (0.0, 1.0, 0.0)


def upright_loss(velocity_weight: float = 0.1, torque_weight: float = 0.001) -> QuadraticLoss:
    """ℓ(s) of the module docstring (velocity weight w_θ̇, torque weight w_u)."""
    return QuadraticLoss.create(np.diag([1.0, 1.0, velocity_weight]), np.array([[torque_weight]]), UPRIGHT)
