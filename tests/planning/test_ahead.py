"""Ahead pMPC (§2.3.2, Alg. 1): u_{t+n} is planned from the prediction x̂_{t+n}."""

import jax
import jax.numpy as jnp
import numpy as np

from support import TESTS, load_module
from trmbrl.planning import (
    PMPC,
    AheadPMPC,
    Belief,
    Budget,
    GradientOptimizer,
    QuadraticLoss,
    UncertaintyAware,
    predict_ahead,
)

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")

DT = 0.1


def problem(w=(1e-4, 1e-4, 0.0, 0.0)):
    a = np.eye(4)
    a[0, 2] = a[1, 3] = DT
    b = np.zeros((4, 2))
    b[2, 0] = b[3, 1] = 1.0
    model = _lg.LinearGaussian.create(a, b, w=list(w))
    space = UncertaintyAware.create(
        -0.2, 0.2, alpha_s=50.0, alpha_t=50.0, position_indices=(0, 1), velocity_indices=(2, 3)
    )
    loss = QuadraticLoss.create(
        np.diag([1.0, 1.0, 0.01, 0.01]), 1e-3 * np.eye(2), target=[0.3, -0.2, 0.0, 0.0]
    )
    return model, space, PMPC(loss, 3, 2, GradientOptimizer(Budget(iterations=10)))


# One noise-free problem (x̂_{t+n} has zero variance too) and planners shared by the tests,
# so that each jitted step compiles once.
MODEL, SPACE, PMPC_ = problem(w=(0.0,) * 4)
DIRECT, AHEAD2 = AheadPMPC(PMPC_, 0), AheadPMPC(PMPC_, 2)


def simulate(model, x0, steps, controller):
    """Run the true (= model mean) system under ``controller(x, t) -> u``."""
    x, us = jnp.asarray(x0), []
    for t in range(steps):
        u = controller(x, t)
        us.append(np.asarray(u))
        x = model.a @ x + model.b @ u
    return np.stack(us)


def test_predict_ahead_matches_manual_propagation():
    model, _, _ = problem()
    b0 = Belief.observed(jnp.array([0.0, 0.1, 0.2, -0.1]))
    us = jnp.array([[0.1, -0.1], [0.05, 0.2]])
    out = predict_ahead(model, b0, us)
    m, v = b0
    for u in us:
        m, v = model.propagate(m, v, u)
    np.testing.assert_allclose(out.mean, m)
    np.testing.assert_allclose(out.var, v)
    same = predict_ahead(model, b0, jnp.zeros((0, 2)))
    np.testing.assert_array_equal(same.mean, b0.mean)


def test_ahead_with_a_perfect_model_applies_the_same_controls_as_no_delay():
    """With exact predictions x̂_{t+n} = x_{t+n}, ahead planning removes the delay entirely."""
    model, space = MODEL, SPACE
    x0 = jnp.array([0.0, 0.0, 0.0, 0.0])
    key = jax.random.key(0)

    def make(planner):
        st = {}

        def ctrl(x, t):
            if t == 0:
                st["s"], _ = planner.start(key, x, model, space, 0)
            u, st["s"], info, _ = planner.step(st["s"], x, model, space, t)
            return u

        return ctrl

    u0 = simulate(model, x0, 8, make(DIRECT))
    un = simulate(model, x0, 8, make(AHEAD2))
    np.testing.assert_allclose(un, u0, rtol=1e-9, atol=1e-12)
    assert np.abs(u0).max() > 0.05  # the task actually moves


def test_ahead_step_returns_the_pending_control_and_plans_from_the_prediction():
    model, space, ahead = MODEL, SPACE, AHEAD2
    x0 = jnp.array([0.0, 0.0, 0.1, 0.0])
    state, infos = ahead.start(jax.random.key(0), x0, model, space, 0)
    assert len(infos) == 2 and state.pending.shape == (2, 2)
    pending = state.pending
    u, state2, info, belief = ahead.step(state, x0, model, space, 0)
    np.testing.assert_array_equal(u, pending[0])
    m, v = model.propagate(x0, jnp.zeros(4), pending[0])
    m, v = model.propagate(m, v, pending[1])
    np.testing.assert_allclose(belief.mean, m)
    np.testing.assert_allclose(info.states[0], np.concatenate([m, v]))
    np.testing.assert_allclose(state2.pending[0], pending[1])
    np.testing.assert_allclose(state2.pending[1], info.controls[0])
    n0 = ahead.jitted_step._cache_size()
    for t in range(1, 4):
        u, state2, info, belief = ahead.step(state2, x0 + 0.01 * t, model, space, t)
    assert ahead.jitted_step._cache_size() == n0
