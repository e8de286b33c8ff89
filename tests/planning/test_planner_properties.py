"""Property tests (hypothesis) of pMPC (Eq. 2.15 / 3.4) and its finiteness flag (issue 16).

Random horizons, control sizes, scales and beliefs, with and without non-finite entries:
``plan`` either raises our error, or returns ``PlanInfo.finite`` that is True exactly when
the belief is valid, and then every control lies inside its own bounds and the reported
cost is the horizon loss recomputed from the returned controls (an independent rollout).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from support import TESTS, load_module
from trmbrl.errors import TrmbrlError
from trmbrl.planning import PMPC, Belief, Box, UncertaintyAware
from trmbrl.planning.budget import Budget
from trmbrl.planning.gradient import GradientOptimizer

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")

PROPERTY = settings(max_examples=20, deadline=None, derandomize=True)
D = 2
_PLANNERS: dict = {}


def planner(h: int, u: int) -> PMPC:
    """One planner per (H, U), so the examples share compilations."""
    if (h, u) not in _PLANNERS:

        def loss(s, u_, t):
            return jnp.sum(s[:D] ** 2) + 0.1 * jnp.sum(s[D:]) + 0.01 * jnp.sum(u_**2)

        _PLANNERS[h, u] = PMPC(
            loss, horizon=h, control_dim=u, optimizer=GradientOptimizer(Budget(iterations=3))
        )
    return _PLANNERS[h, u]


def model(u: int, noise: float):
    b = np.zeros((D, u))
    b[1, 0] = 0.1
    return _lg.LinearGaussian.create(np.array([[1.0, 0.1], [0.0, 1.0]]), b, np.zeros(D), np.full(D, noise))


VALUES = st.one_of(
    st.floats(-1e3, 1e3, allow_subnormal=False),
    st.sampled_from([np.nan, np.inf, -np.inf]),
)


@PROPERTY
@given(
    h=st.integers(1, 4),
    u=st.integers(1, 2),
    mean=st.lists(VALUES, min_size=D, max_size=D),
    var=st.lists(
        st.one_of(st.sampled_from([0.0, 1e-9, 1.0, 1e6, -1.0, np.nan]), VALUES), min_size=D, max_size=D
    ),
    scale=st.integers(-3, 3),
    uncertainty=st.booleans(),
)
def test_plan_is_flagged_exactly_when_unusable(h, u, mean, var, scale, uncertainty):
    lim = 10.0**scale
    if uncertainty:
        space = UncertaintyAware.create(
            -lim, lim, alpha_s=10.0, alpha_t=10.0, position_indices=(0,), velocity_indices=tuple(range(u))
        )
    else:
        space = Box.create(-lim, lim, u)
    belief = Belief(jnp.asarray(mean), jnp.asarray(var))
    pmpc, m = planner(h, u), model(u, 1e-4)
    try:
        ctrl, _, info = pmpc.plan(pmpc.init(jax.random.key(0)), belief, m, space, 0.0)
    except TrmbrlError:
        return
    valid = np.all(np.isfinite(mean)) and np.all(np.isfinite(var)) and np.all(np.asarray(var) >= 0)
    assert bool(info.finite) == bool(valid)
    if not valid:
        return
    c, lo, hi = np.asarray(info.controls), np.asarray(info.lo), np.asarray(info.hi)
    assert np.all(c >= lo - 1e-5 * np.abs(lo)) and np.all(c <= hi + 1e-5 * np.abs(hi))
    np.testing.assert_array_equal(np.asarray(ctrl), c[0])
    # the reported cost is the loss of the reported controls, rolled out again here
    b, cost = (np.asarray(mean, np.float64), np.asarray(var, np.float64)), 0.0
    a_, b_, w_ = (np.asarray(x, np.float64) for x in (m.a, m.b, m.w))
    for k in range(h):
        mu = a_ @ b[0] + b_ @ c[k]
        v = (a_ * a_) @ b[1] + w_
        b = (mu, v)
        cost += np.sum(mu**2) + 0.1 * np.sum(v) + 0.01 * np.sum(c[k] ** 2)
    np.testing.assert_allclose(float(info.cost), cost, rtol=1e-3, atol=1e-3)
