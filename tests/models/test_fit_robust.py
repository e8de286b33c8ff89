"""Hyperparameter fits that do not settle in a bad optimum, and fits that do not recompile
for every sample count (issue 11)."""

import jax
import jax.monitoring
import numpy as np

from support import TESTS, load_module
from trmbrl.models import LGMFF
from trmbrl.models.hyperfit import capacity

arm = load_module(TESTS / "models" / "arm_problem.py")


def _train_rmse(model, X, Y):
    return np.sqrt(np.mean((np.asarray(model.predict(X)[0]) - Y) ** 2, axis=0))


def test_every_key_finds_an_optimum_as_good_as_the_best_key():
    """Exploration data of a velocity-commanded arm: with e95c0dc's fit, key 5 explained
    cos q₁ as noise (σ_n·y_std 0.046, RMSE 0.062 against 0.001 for the other keys)."""
    X, Y = arm.exploration_data(400, seed=0)
    keys = (0, 5, 13, 17)
    rmse = np.array(
        [_train_rmse(LGMFF.fit(X, Y, num_frequencies=32, key=jax.random.key(k)), X, Y) for k in keys]
    )
    ratio = rmse / rmse.min(axis=0)
    assert ratio.max() <= 2.0, (
        f"key {keys[np.argmax(ratio.max(axis=1))]} output {np.argmax(ratio.max(axis=0))}: "
        f"RMSE {ratio.max():.1f}× the best key's"
    )
    assert np.all(rmse[:, :4] < 3e-3)  # the sin/cos outputs are learnt to ~the 1e-3 noise


def test_growing_data_compiles_once_per_capacity():
    counts = []
    jax.monitoring.register_event_duration_secs_listener(
        lambda name, _d, **kw: (
            counts.append(name) if name == "/jax/core/compile/backend_compile_duration" else None
        )
    )
    X, Y = arm.exploration_data(1200, seed=1)
    per_fit, seen = [], set()
    model = None
    for n in range(100, 1201, 100):  # a 12-trial learning loop, warm-started like learn()
        before = len(counts)
        model = LGMFF.fit(X[:n], Y[:n], num_frequencies=16, key=jax.random.key(n), init=model)
        per_fit.append((n, capacity(n) in seen, len(counts) - before))
        seen.add(capacity(n))
    # a sample count whose capacity was seen before compiles nothing (only tiny transfers)
    assert all(c <= 3 for n, old, c in per_fit[1:] if old), per_fit
    assert sum(c for _, _, c in per_fit[1:]) <= 8 * len(seen), per_fit
