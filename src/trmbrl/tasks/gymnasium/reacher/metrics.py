"""Success of one ``Reacher-v5`` episode and the target's success rate (issue 17).

Success: the fingertip within 1 cm of the target at the episode's end (the env's own
distance after the last step). The target asks for ≥ 90 % successful episodes after at
most 1,000 interactions: :func:`rate_after` is the success rate of the model-based
episodes that start once that many interactions were collected (random exploration
included).
"""

from __future__ import annotations

import numpy as np

SUCCESS_RADIUS = 0.01  # m
TARGET_INTERACTIONS = 1000
TARGET_RATE = 0.9


def reached(distance, radius: float = SUCCESS_RADIUS) -> bool:
    """Whether the last of the per-step distances [m] is below ``radius``."""
    d = np.asarray(distance, dtype=np.float64)
    return bool(d.size and d[-1] < radius)


def rate_after(success, before, exploration, budget: int = TARGET_INTERACTIONS) -> tuple[float, int]:
    """(success rate, episodes) of the model-based episodes starting at ≥ ``budget``
    interactions; (nan, 0) if there are none."""
    success = np.asarray(success, dtype=bool)
    late = (np.asarray(before) >= budget) & ~np.asarray(exploration, dtype=bool)
    n = int(late.sum())
    return (float(success[late].mean()) if n else float("nan")), n
