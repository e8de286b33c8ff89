"""Success and cost of one ``Pendulum-v1`` episode (issue 17's target).

Success: |θ| < 0.2 rad over the last 50 steps of an episode. Its interaction count is the
step at which the pendulum entered the upright band for good (the first step from which
|θ| stays below the limit to the episode's end), so a swing-up within a trial is counted
when it happened, not at the trial's end. The cost is Gymnasium's own, -reward =
θ² + 0.1 θ̇² + 0.001 u² per step.
"""

from __future__ import annotations

import numpy as np

SUCCESS_ANGLE = 0.2
SUCCESS_WINDOW = 50


def upright(theta, limit: float = SUCCESS_ANGLE, window: int = SUCCESS_WINDOW) -> bool:
    """Whether |θ| < ``limit`` over the last ``window`` steps (an episode shorter fails)."""
    theta = np.asarray(theta, dtype=np.float64)
    return bool(theta.shape[0] >= window and np.all(np.abs(theta[-window:]) < limit))


def settle_step(theta, limit: float = SUCCESS_ANGLE) -> float:
    """Interactions into the episode until |θ| < ``limit`` for good; NaN if the last step
    is outside the band. θ has one entry per step t (the state the t-th step produced)."""
    out = np.abs(np.asarray(theta, dtype=np.float64)) >= limit
    if out.size == 0 or out[-1]:
        return float("nan")
    late = np.flatnonzero(out)
    return float(late[-1] + 2 if late.size else 1)
