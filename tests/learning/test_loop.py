"""Algorithm 1 on the toy arm with a fast least-squares stand-in model (no LGM-FF needed)."""

import dataclasses

import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, learn
from trmbrl.planning import LinearChanging
from trmbrl.tasks.toy.task import make_toy

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")


def lstsq_fit(X, Y, key):
    """x' ≈ A x + B u + c by least squares; residual variances as process noise."""
    d = Y.shape[1]
    Z = np.hstack([X, np.ones((len(X), 1))])
    W, *_ = np.linalg.lstsq(Z, Y, rcond=None)
    res = Y - Z @ W
    return _lg.LinearGaussian.create(W[:d].T, W[d:-1].T, W[-1], res.var(axis=0))


_TOY = make_toy(iterations=8)  # one planner for all tests: it compiles once


def small_toy(seed=0):
    return _TOY, LoopConfig(trials=3, max_steps=30, seed=seed)


def with_space(task, space):
    phase = dataclasses.replace(task.phases["main"], space=space)
    return dataclasses.replace(task, phases={"main": phase})


def test_loop_logs_and_samples_follow_algorithm_1():
    toy, cfg = small_toy()
    seen, cache = [], []

    def on_end(i, log, models):
        seen.append((i, log, models.get("main")))
        cache.append(toy.phases["main"].planner.jitted_step._cache_size())

    res = learn(toy, cfg, fit=lstsq_fit, on_trial_end=on_end)
    assert [i for i, _, _ in seen] == [0, 1, 2]
    assert cache[1] == cache[2], "a retrained model must not recompile the planner"
    assert seen[0][2] is None and seen[1][2] is not None  # trial 0 explores, no model
    assert len(res.dataset) == 90 and list(np.bincount(res.dataset.trials)) == [30, 30, 30]
    log = res.trials[2]
    assert not log.exploration and res.trials[0].exploration
    # the samples are (x_t, u_t) -> x_{t+1}, consecutive in time
    X, Y = res.dataset.inputs[60:], res.dataset.targets[60:]
    np.testing.assert_array_equal(X[:, :6], log.states)
    np.testing.assert_array_equal(X[:, 6:], log.controls)
    np.testing.assert_array_equal(Y, log.next_states)
    np.testing.assert_array_equal(log.states[1:], log.next_states[:-1])
    # every applied control lies in the bounds logged for it
    assert np.all(log.controls >= log.lo - 1e-9) and np.all(log.controls <= log.hi + 1e-9)
    assert np.all((log.k_s > 0) & (log.k_s <= 1))
    assert log.extras["tracking_error"].shape == (30,)
    assert np.all(log.plan_time > 0) and np.all(log.plan_iterations == 8)
    # the logged prediction is the model's one-step prediction of the outcome
    m, v = seen[2][2].propagate(log.states[3], np.zeros(6), log.controls[3])
    np.testing.assert_allclose(log.predicted_mean[3], m, rtol=1e-9)
    assert set(log.as_dict()) >= {"states", "controls", "k_s", "info.tracking_error"}


def test_loop_is_deterministic_under_a_seed():
    def run(seed):
        toy, cfg = small_toy(seed=seed)
        res = learn(toy, cfg, fit=lstsq_fit)
        return np.concatenate([t.controls for t in res.trials])

    a = run(0)
    np.testing.assert_array_equal(a, run(0))
    assert not np.array_equal(a, run(1))


def test_linear_changing_space_gets_the_sample_count():
    toy, cfg = small_toy()
    space = LinearChanging.create(
        -0.2, 0.2, alpha_s=50.0, alpha_t=50.0, velocity_indices=toy.state.velocity_indices
    )
    res = learn(with_space(toy, space), cfg, fit=lstsq_fit)
    ks = [float(np.mean(t.k_s)) for t in res.trials[1:]]
    np.testing.assert_allclose(ks[0], 0.7 * np.exp(-50.0 / 30) + 0.3)
    np.testing.assert_allclose(ks[1], 0.7 * np.exp(-50.0 / 60) + 0.3)


@pytest.mark.parametrize("explore_in", ["standard", "control_space"])
def test_exploration_samples_the_standard_space_unless_asked_otherwise(explore_in):
    toy, cfg = small_toy()
    cfg = LoopConfig(trials=1, max_steps=30, explore_in=explore_in)
    # with N = 0 samples the linear-changing space is at its narrowest: K_s = beta_s
    space = LinearChanging.create(
        -0.2, 0.2, alpha_s=50.0, alpha_t=0.0, beta_s=0.3, velocity_indices=toy.state.velocity_indices
    )
    res = learn(with_space(toy, space), cfg, fit=lstsq_fit)
    u, lo, hi = res.trials[0].controls, res.trials[0].lo, res.trials[0].hi
    limit = 0.2 if explore_in == "standard" else 0.3 * 0.2
    np.testing.assert_allclose(hi, limit)
    np.testing.assert_allclose(lo, -limit)
    assert np.all(np.abs(u) <= limit) and np.abs(u).max() > 0.7 * limit
    with pytest.raises(ConfigError, match="explore_in"):
        LoopConfig(explore_in="box")


def test_unknown_config_keys_are_rejected():
    with pytest.raises(ConfigError, match="tirals"):
        LoopConfig.from_dict({"tirals": 3})


def test_a_phase_with_one_sample_is_not_fitted_and_keeps_exploring():
    """The biped's box run, seed 4, from a moving start reached DS once in its exploration
    trial. Fitting that phase on N = 1 failed the whole run; now it keeps exploring."""
    import itertools

    toy = make_toy(iterations=3, dt=0.05)
    calls = itertools.count()
    task = dataclasses.replace(
        toy,
        phases={"a": toy.phases["main"], "b": toy.phases["main"]},
        phase_of=lambda x, info: "b" if next(calls) == 0 else "a",
    )
    seen = []

    def fit(X, Y, key):  # like LGMFF.fit, which cannot normalise one sample
        if len(X) < 2:
            raise ValueError(f"N = {len(X)}")
        seen.append(len(X))
        return lstsq_fit(X, Y, key)

    res = learn(task, LoopConfig(trials=2, max_steps=10, seed=0), fit=fit)
    assert len(res.datasets["b"]) == 1 and "b" not in res.models
    assert "a" in res.models and seen == [9]
    assert not res.trials[1].exploration
