"""``LoopConfig.belief_noise``: the planner's belief carries the model's ε (Eq. 4.12)."""

from __future__ import annotations

import jax
import numpy as np

from trmbrl.learning import LoopConfig, learn
from trmbrl.models import LGMFF, FitOptions
from trmbrl.models.process_noise import WithProcessNoise
from trmbrl.tasks.toy.task import make_toy


def _model():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(50, 3))
    return LGMFF.fit(X, np.sin(X[:, :2]) + 0.05 * rng.normal(size=(50, 2)), num_frequencies=4)


def test_wrapped_propagation_adds_the_noise_variance():
    model = _model()
    mean, var, u = np.array([0.3, -0.2]), np.array([0.01, 0.02]), np.array([0.5])
    m0, v0 = model.propagate(mean, var, u)
    m1, v1 = jax.jit(lambda mdl: mdl.propagate(mean, var, u))(WithProcessNoise(model))
    np.testing.assert_allclose(np.asarray(m1), np.asarray(m0), rtol=1e-6)
    np.testing.assert_allclose(
        np.asarray(v1) - np.asarray(v0), np.asarray(model.predictive.noise_var), rtol=1e-4
    )
    X = np.random.default_rng(1).normal(size=(5, 3))
    updated = WithProcessNoise(model).update(X, np.sin(X[:, :2]))
    assert isinstance(updated, WithProcessNoise) and float(updated.model.count) == 55


def test_the_loop_plans_with_the_noisy_belief_and_keeps_the_plain_model():
    toy = make_toy(iterations=3)
    seen = {}
    fit_options = FitOptions(restarts=1, candidates=2, max_steps=10)

    def fit(X, Y, key):
        return LGMFF.fit(X, Y, num_frequencies=4, key=key, options=fit_options)

    config = LoopConfig(trials=2, max_steps=12, seed=0, belief_noise=True)
    res = learn(toy, config, fit=fit, on_trial_end=lambda i, log, models: seen.update({i: models}))
    model = seen[1]["main"]
    assert isinstance(model, LGMFF) and isinstance(res.model, LGMFF)  # saved models stay plain
    log = res.trials[1]
    # the logged one-step prediction is the noisy propagation of (x_t, 0) under u_t
    for t in (0, 5, 11):
        _, v = model.propagate(log.states[t], np.zeros(6), log.controls[t], include_noise=True)
        np.testing.assert_allclose(log.predicted_var[t], np.asarray(v), rtol=1e-4)
    assert np.all(log.predicted_var >= np.asarray(model.predictive.noise_var) * (1 - 1e-4))
