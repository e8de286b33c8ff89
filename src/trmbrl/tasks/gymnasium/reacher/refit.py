"""Hyperparameter searches when the data have doubled; exact posterior updates between.

Algorithm 1 refits the LGM-FF (evidence maximisation over its hyperparameters) before
every trial. With 50-step episodes that is 30 searches for 1,500 interactions, each of
about a minute on this project's shared 2-core CPU, while the evidence optimum moves
little until the data grow by a sizeable factor. :func:`doubling_fit` searches the
hyperparameters only when the sample count has at least doubled since the last search
and otherwise returns that search's model with every newer sample added by
``LGMFF.update`` (the exact Bayesian posterior for the kept hyperparameters and features),
so every trial's model still holds every sample collected so far.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from trmbrl.learning.config import LoopConfig
from trmbrl.learning.loop import default_fit


def doubling_fit(config: LoopConfig, factor: float = 2.0) -> Callable[[np.ndarray, np.ndarray, Any], Any]:
    """``fit(X, Y, key) -> LGMFF``: a search at N ≥ ``factor`` × the last search's N, else
    an update of the last searched model with samples N_last..N."""
    search = default_fit(config)
    last: dict = {"model": None, "n": 0}

    def fit(X, Y, key):
        n = len(X)
        if last["model"] is None or n >= factor * last["n"]:
            last["model"], last["n"] = search(X, Y, key), n
            return last["model"]
        return last["model"].update(X[last["n"] :], Y[last["n"] :])

    return fit
