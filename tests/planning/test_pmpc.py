"""pMPC against finite-horizon LQR, bounds at every step, determinism and no recompilation."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import ConfigError
from trmbrl.planning import (
    PMPC,
    Belief,
    Box,
    Budget,
    CEMOptimizer,
    GradientOptimizer,
    QuadraticLoss,
    UncertaintyAware,
)

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")
LinearGaussian = _lg.LinearGaussian

DT = 0.1
A = np.array([[1.0, DT], [0.0, 1.0]])
B = np.array([[0.5 * DT**2], [DT]])
Q = np.diag([1.0, 0.1])
R = np.array([[0.01]])


def lqr_first_gain(a, b, q, r, horizon):
    """Backward Riccati recursion for min Σ_{k=0}^{H-1} u_kᵀRu_k + x_{k+1}ᵀQx_{k+1}."""
    p = np.zeros_like(q)
    for _ in range(horizon):
        s = q + p
        k = np.linalg.solve(r + b.T @ s @ b, b.T @ s @ a)
        p = a.T @ s @ a - a.T @ s @ b @ k
    return k  # u_0 = -K x_0


@pytest.mark.parametrize("horizon", [1, 3, 5])
def test_first_control_matches_finite_horizon_lqr(horizon):
    model = LinearGaussian.create(A, B)
    loss = QuadraticLoss.create(Q, R)
    space = Box.create([-5.0], [5.0])
    pmpc = PMPC(loss, horizon, 1, GradientOptimizer(Budget(iterations=1500), learning_rate=0.01))
    x0 = jnp.array([1.0, -0.5])
    u, _, info = pmpc.plan(pmpc.init(jax.random.key(0)), Belief.observed(x0), model, space, 0)
    u_lqr = -lqr_first_gain(A, B, Q, R, horizon) @ np.asarray(x0)
    assert np.all(np.abs(u_lqr) < 5.0), "the test needs an interior optimum"
    np.testing.assert_allclose(u, u_lqr, rtol=2e-3, atol=1e-4)
    # the reported cost is the cost of the reported controls under the model
    x, cost = np.asarray(x0), 0.0
    for uk in np.asarray(info.controls):
        x = A @ x + B @ uk
        cost += x @ Q @ x + uk @ R @ uk
    np.testing.assert_allclose(info.cost, cost, rtol=1e-10)


def test_cem_first_control_approaches_lqr():
    model = LinearGaussian.create(A, B)
    pmpc = PMPC(
        QuadraticLoss.create(Q, R),
        3,
        1,
        CEMOptimizer(Budget(iterations=30), population=128, elites=12, min_std=1e-4),
    )
    x0 = jnp.array([1.0, -0.5])
    u, _, _ = pmpc.plan(
        pmpc.init(jax.random.key(1)), Belief.observed(x0), model, Box.create([-2.0], [2.0]), 0
    )
    u_lqr = -lqr_first_gain(A, B, Q, R, 3) @ np.asarray(x0)
    np.testing.assert_allclose(u, u_lqr, rtol=2e-2)


def _arm_like_problem():
    """D = 4 (pos, pos, vel, vel), U = 2, growing noise so the uncertainty-aware space moves."""
    a = np.eye(4)
    a[0, 2] = a[1, 3] = DT
    b = np.zeros((4, 2))
    b[2, 0] = b[3, 1] = 1.0  # u is the per-step velocity change
    model = LinearGaussian.create(a, b, w=[1e-3, 1e-3, 1e-4, 1e-4])
    space = UncertaintyAware.create(
        -0.2, 0.2, alpha_s=np.exp(6), alpha_t=np.exp(6), position_indices=(0, 1), velocity_indices=(2, 3)
    )
    loss = QuadraticLoss.create(np.diag([1.0, 1.0, 0.0, 0.0]), np.zeros((2, 2)), target=[1.0, -1.0, 0.0, 0.0])
    return model, space, loss


@pytest.mark.parametrize(
    "opt", [GradientOptimizer(Budget(iterations=30)), CEMOptimizer(Budget(iterations=4), population=32)]
)
def test_bounds_respected_at_every_horizon_step(opt):
    model, space, loss = _arm_like_problem()
    pmpc = PMPC(loss, 5, 2, opt)
    belief = Belief(jnp.array([0.0, 0.0, 0.8, -0.3]), jnp.array([1e-3, 2e-3, 0.0, 0.0]))
    _, _, info = pmpc.plan(pmpc.init(jax.random.key(0)), belief, model, space, 0)
    for k in range(5):
        lo, hi, _, _ = space.bounds(info.states[k])  # recomputed independently from ŝ_k
        np.testing.assert_allclose(info.lo[k], lo, rtol=1e-12)
        np.testing.assert_allclose(info.hi[k], hi, rtol=1e-12)
        assert np.all(np.asarray(info.controls[k]) >= np.asarray(lo) - 1e-12)
        assert np.all(np.asarray(info.controls[k]) <= np.asarray(hi) + 1e-12)
    # the uncertainty-aware space actually shrank and translated (not just the box)
    assert np.all(np.asarray(info.hi - info.lo) < 0.4 - 1e-3)
    # and the predicted states are the model's rollout of the controls
    s = belief
    for k in range(5):
        s = Belief(*model.propagate(s.mean, s.var, info.controls[k]))
        np.testing.assert_allclose(info.states[k + 1], np.concatenate([s.mean, s.var]), rtol=1e-12)


def test_deterministic_under_a_seed():
    model, space, loss = _arm_like_problem()
    pmpc = PMPC(loss, 3, 2, CEMOptimizer(Budget(iterations=3), population=16))
    belief = Belief.observed(jnp.array([0.1, 0.0, 0.2, 0.0]))

    def run(seed):
        ps = pmpc.init(jax.random.key(seed))
        us = []
        for t in range(4):
            u, ps, _ = pmpc.plan(ps, belief, model, space, t)
            us.append(np.asarray(u))
        return np.stack(us)

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_plan_never_recompiles_across_control_steps():
    model, space, loss = _arm_like_problem()
    pmpc = PMPC(loss, 3, 2, GradientOptimizer(Budget(iterations=5)))
    ps = pmpc.init(jax.random.key(0))
    x = jnp.array([0.0, 0.0, 0.1, 0.1])
    u, ps, _ = pmpc.plan(ps, Belief.observed(x), model, space, 0)  # compile once
    n0 = pmpc.jitted_plan._cache_size()
    # a "retrained" model and new observations with equal shapes, new values, made up front
    # so that the compile log below can only come from plan
    models = [LinearGaussian.create(model.a * (1 + 0.01 * t), model.b, w=model.w) for t in range(1, 6)]
    beliefs = [Belief.observed(x + 0.01 * t) for t in range(1, 6)]
    times = [jnp.asarray(t) for t in range(1, 6)]
    with jax.log_compiles(True):
        import logging

        records = []
        handler = logging.Handler()
        handler.emit = records.append
        logger = logging.getLogger("jax")
        logger.addHandler(handler)
        try:
            for m, b, t in zip(models, beliefs, times):
                u, ps, info = pmpc.plan(ps, b, m, space, t)
        finally:
            logger.removeHandler(handler)
    assert pmpc.jitted_plan._cache_size() == n0
    assert not [r for r in records if "ompil" in r.getMessage()], [r.getMessage() for r in records]


def test_warm_start_is_the_shifted_solution():
    model, space, loss = _arm_like_problem()
    pmpc = PMPC(loss, 4, 2, GradientOptimizer(Budget(iterations=10)))
    belief = Belief.observed(jnp.array([0.0, 0.0, 0.1, 0.1]))
    _, ps, info = pmpc.plan(pmpc.init(jax.random.key(0)), belief, model, space, 0)
    lo, hi = np.asarray(info.lo), np.asarray(info.hi)
    z = 2 * (np.asarray(info.controls) - lo) / (hi - lo) - 1
    np.testing.assert_allclose(ps.z[:3], z[1:], atol=1e-9)
    np.testing.assert_allclose(ps.z[3], z[3], atol=1e-9)


def test_wall_clock_budget_stops_early():
    model, space, loss = _arm_like_problem()
    opt = GradientOptimizer(Budget(iterations=10**7, time_s=0.05, check_every=8))
    pmpc = PMPC(loss, 3, 2, opt)
    belief = Belief.observed(jnp.array([0.0, 0.0, 0.1, 0.1]))
    _, _, info = pmpc.plan(pmpc.init(jax.random.key(0)), belief, model, space, 0)
    assert 0 < int(info.iterations) < 10**7
    assert np.isfinite(float(info.cost))


def test_config_errors():
    with pytest.raises(ConfigError, match="horizon"):
        PMPC(lambda s, u, t: 0.0, 0, 1, GradientOptimizer())
    with pytest.raises(ConfigError, match="rule"):
        GradientOptimizer(rule="newton")
    with pytest.raises(ConfigError, match="elites"):
        CEMOptimizer(population=4, elites=5)
    with pytest.raises(ConfigError, match="iterations"):
        Budget(iterations=0)
