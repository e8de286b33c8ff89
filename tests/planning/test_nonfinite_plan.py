"""pMPC reports unusable plans instead of returning a silent u (issue 16).

Before ``PlanInfo.finite``, a NaN belief or a NaN loss gave u = 0 and no sign of trouble.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import ConfigError, ShapeError
from trmbrl.planning import PMPC, Belief, Box
from trmbrl.planning.budget import Budget
from trmbrl.planning.gradient import GradientOptimizer
from trmbrl.planning.sampling import CEMOptimizer

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")

MODEL = _lg.LinearGaussian.create(np.eye(2), np.array([[0.0], [0.1]]), np.zeros(2), np.full(2, 1e-3))
SPACE = Box.create(-1.0, 1.0, 1)


def quadratic(s, u, t):
    return jnp.sum(s[:2] ** 2) + jnp.sum(s[2:])


def nan_after(t0):
    return lambda s, u, t: jnp.where(t >= t0, jnp.nan, quadratic(s, u, t))


def _plan(loss, belief, optimizer=None, t=0.0):
    pmpc = PMPC(
        loss, horizon=3, control_dim=1, optimizer=optimizer or GradientOptimizer(Budget(iterations=5))
    )
    import jax

    return pmpc.plan(pmpc.init(jax.random.key(0)), belief, MODEL, SPACE, t)


GOOD = Belief(jnp.array([1.0, 0.0]), jnp.zeros(2))


@pytest.mark.parametrize("optimizer", [None, CEMOptimizer(Budget(iterations=2), population=8, elites=2)])
def test_a_finite_plan_is_flagged_finite(optimizer):
    u, _, info = _plan(quadratic, GOOD, optimizer)
    assert bool(info.finite) and np.all(np.isfinite(np.asarray(u)))


@pytest.mark.parametrize(
    "case, loss, belief",
    [
        ("nan mean", quadratic, Belief(jnp.array([np.nan, 0.0]), jnp.zeros(2))),
        ("inf var", quadratic, Belief(jnp.array([1.0, 0.0]), jnp.array([np.inf, 0.0]))),
        ("negative var", quadratic, Belief(jnp.array([1.0, 0.0]), jnp.array([-1.0, 0.0]))),
        ("nan loss", lambda s, u, t: jnp.nan * jnp.sum(s), GOOD),
        ("nan at the horizon's end", nan_after(3.0), GOOD),
    ],
)
def test_an_unusable_plan_is_flagged(case, loss, belief):
    _, _, info = _plan(loss, belief)
    assert not bool(info.finite), case


def test_the_horizon_before_the_nan_is_finite():
    _, _, info = _plan(nan_after(4.0), GOOD)  # the loss sees t = 1, 2, 3
    assert bool(info.finite)


def test_a_vector_valued_loss_is_a_shape_error():
    with pytest.raises(ShapeError, match="scalar"):
        _plan(lambda s, u, t: s, GOOD)


@pytest.mark.parametrize("lr", [float("inf"), float("nan"), 0.0, -1.0])
def test_gradient_optimizer_needs_a_finite_positive_rate(lr):
    with pytest.raises(ConfigError, match="learning_rate"):
        GradientOptimizer(learning_rate=lr)


def test_cem_needs_a_finite_initial_spread():
    with pytest.raises(ConfigError, match="init_std"):
        CEMOptimizer(init_std=float("inf"))
