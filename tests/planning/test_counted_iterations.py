"""A traced iteration count: the same plan as a static budget of that count, no recompiles."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import ConfigError
from trmbrl.planning import PMPC, AheadPMPC, Belief, Budget, CEMOptimizer, GradientOptimizer

_pm = load_module(TESTS / "planning" / "test_pmpc.py")

OPTIMIZERS = {
    "gradient": lambda n: GradientOptimizer(Budget(iterations=n), learning_rate=0.05),
    "cem": lambda n: CEMOptimizer(Budget(iterations=n), population=16, elites=4),
}
BELIEF = Belief(jnp.array([0.0, 0.0, 0.8, -0.3]), jnp.array([1e-3, 2e-3, 0.0, 0.0]))


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
@pytest.mark.parametrize("k", [1, 3, 7])
def test_a_count_plans_as_a_static_budget_of_that_count(name, k):
    model, space, loss = _pm._arm_like_problem()
    counted = PMPC(loss, 4, 2, OPTIMIZERS[name](40))
    static = PMPC(loss, 4, 2, OPTIMIZERS[name](k))
    key = jax.random.key(1)
    u_c, _, info_c = counted.plan(counted.init(key), BELIEF, model, space, 0, iterations=k)
    u_s, _, info_s = static.plan(static.init(key), BELIEF, model, space, 0)
    assert int(info_c.iterations) == int(info_s.iterations) == k
    np.testing.assert_allclose(
        np.asarray(info_c.controls), np.asarray(info_s.controls), rtol=1e-9, atol=1e-12
    )
    np.testing.assert_allclose(float(info_c.cost), float(info_s.cost), rtol=1e-9)


def test_the_count_is_capped_by_the_budget_and_never_recompiles():
    model, space, loss = _pm._arm_like_problem()
    pmpc = PMPC(loss, 4, 2, OPTIMIZERS["gradient"](10))
    state = pmpc.init(jax.random.key(0))
    done = []
    for k in (1, 4, 9, 10, 25):
        _, _, info = pmpc.plan(state, BELIEF, model, space, 0, iterations=k)
        done.append(int(info.iterations))
    assert done == [1, 4, 9, 10, 10]
    assert pmpc.jitted_plan._cache_size() == 1  # one compile serves every count


def test_ahead_planning_passes_the_count_through():
    model, space, loss = _pm._arm_like_problem()
    ahead = AheadPMPC(PMPC(loss, 4, 2, OPTIMIZERS["gradient"](30)), steps_ahead=1)
    x0 = jnp.array([0.0, 0.0, 0.1, 0.1])
    state, infos = ahead.start(jax.random.key(0), x0, model, space, 0, iterations=2)
    assert [int(i.iterations) for i in infos] == [2]
    _, _, info, _ = ahead.step(state, x0, model, space, 0, iterations=5)
    assert int(info.iterations) == 5
    _, _, info, _ = ahead.step(state, x0, model, space, 0)  # None: the budget's 30
    assert int(info.iterations) == 30


def test_a_count_below_one_is_refused_by_value():
    model, space, loss = _pm._arm_like_problem()
    pmpc = PMPC(loss, 4, 2, OPTIMIZERS["gradient"](10))
    with pytest.raises(ConfigError, match="got 0"):
        pmpc.plan(pmpc.init(jax.random.key(0)), BELIEF, model, space, 0, iterations=0)
