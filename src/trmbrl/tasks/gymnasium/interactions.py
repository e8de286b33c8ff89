"""Counting environment interactions from scratch, the unit of every Gymnasium target.

Every ``env.step`` is one interaction, random exploration included; with an action repeat
of r, one control step is r interactions. A trial's interactions are counted before the
trial (:func:`before_each`) and within it, so "interactions to success" is the number of
environment steps taken from the very first reset until the success event.
"""

from __future__ import annotations

import numpy as np


def before_each(steps_per_trial, repeat: int = 1) -> np.ndarray:
    """Interactions taken before each trial, (K,), from the control steps of each trial."""
    steps = np.asarray(steps_per_trial, dtype=np.int64) * int(repeat)
    return np.concatenate([[0], np.cumsum(steps)[:-1]]).astype(np.int64)


def first_success(success, before, at) -> tuple[int | None, float]:
    """(trial, interactions) of the first successful trial; (None, nan) if none.

    Args:
        success: per-trial booleans (K,).
        before: interactions before each trial (K,).
        at: interactions into each trial at which its success happened (K,); NaN if none.
    """
    success = np.asarray(success, dtype=bool)
    if not success.any():
        return None, float("nan")
    k = int(np.argmax(success))
    return k, float(np.asarray(before)[k] + np.asarray(at, dtype=np.float64)[k])
