"""The toy task learns from scratch with LGM-FF + pMPC (< 2 cm mean tracking error).

The default run uses a shortened schedule (1 random trial + 2 learnt trials, one hyper-
parameter restart); the full 8-trial check is marked slow. Both go through the public API.
"""

import numpy as np
import pytest

from trmbrl.learning import LoopConfig, learn
from trmbrl.models import LGMFF, FitOptions
from trmbrl.tasks.toy.task import TOY_LOOP, make_toy

TARGET_M = 0.02


def _fit(restarts):
    def fit(X, Y, key):
        return LGMFF.fit(X, Y, num_frequencies=32, key=key, options=FitOptions(restarts=restarts))

    return fit


def _run(trials, seed, restarts, iterations, stop_early=True):
    loop = LoopConfig(**{**TOY_LOOP.__dict__, "trials": trials, "seed": seed})
    toy = make_toy(iterations=iterations, loop=loop)
    errors, cache = [], []

    def on_end(i, log, m):
        errors.append(log.extras["tracking_error"].mean())
        cache.append(toy.phases["main"].planner.jitted_step._cache_size())

    res = learn(
        toy,
        fit=_fit(restarts),
        on_trial_end=on_end,
        stop=(lambda i, log: log.extras["tracking_error"].mean() < TARGET_M) if stop_early else None,
    )
    return np.asarray(errors), res, cache


def test_toy_task_learns_below_2cm_shortened():
    errors, res, _ = _run(trials=3, seed=0, restarts=1, iterations=10)
    assert errors[0] > 0.05, "the random first trial should not already track"
    assert errors.min() < TARGET_M, errors
    assert res.model.num_features == 65


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_toy_task_learns_below_2cm_within_8_trials(seed):
    errors, _, cache = _run(trials=8, seed=seed, restarts=3, iterations=20, stop_early=False)
    assert errors.min() < TARGET_M, errors
    assert len(set(cache[1:])) == 1, f"plan recompiled after an LGM-FF refit: {cache}"
