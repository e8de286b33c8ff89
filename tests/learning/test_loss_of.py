"""An observation-dependent loss (``Phase.loss_of``): a traced planner argument that plans
exactly as a planner built with that loss, and never recompiles when its arrays change."""

import jax
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import ConfigError
from trmbrl.learning import Phase, Task
from trmbrl.learning.step import ControlStep
from trmbrl.planning import PMPC, Belief, Box, Budget, GradientOptimizer, QuadraticLoss

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")

DT = 0.1
Q, R = np.diag([1.0, 0.01]), 1e-3 * np.eye(1)


def _model():
    return _lg.LinearGaussian.create([[1.0, DT], [0.0, 1.0]], [[0.0], [1.0]], w=[1e-4, 1e-4])


def _loss(target_position):
    return QuadraticLoss.create(Q, R, target=[target_position, 0.0])


def test_traced_loss_plans_like_a_planner_built_with_it_and_does_not_recompile():
    model, space = _model(), Box.create(-1.0, 1.0)
    opt = GradientOptimizer(Budget(iterations=15))
    traced = PMPC(_loss(0.0), 4, 1, opt)
    belief = Belief.observed(np.array([0.1, 0.0]))
    for target in (0.5, -0.4, 0.2):
        own = PMPC(_loss(target), 4, 1, opt)
        u_own, _, info_own = own.plan(own.init(jax.random.key(0)), belief, model, space, 0)
        ps = traced.init(jax.random.key(0))
        u, _, info = traced.plan(ps, belief, model, space, 0, loss=_loss(target))
        np.testing.assert_allclose(u, u_own, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(info.cost, info_own.cost, rtol=1e-5)
    assert traced.jitted_plan._cache_size() == 1  # three targets, one compilation


def test_control_step_reads_the_loss_from_each_observation():
    model, space = _model(), Box.create(-1.0, 1.0)
    phase = Phase.create(
        _loss(0.0),
        space,
        horizon=4,
        steps_ahead=1,
        optimizer=GradientOptimizer(Budget(iterations=15)),
        loss_of=lambda obs, info: _loss(info["target"]),
    )
    task = Task.single(lambda: None, lambda obs, info: np.asarray(obs, float), phase)
    signs = []
    for target in (0.8, -0.8):
        ctl = ControlStep(task, {"main": model}, {"main": space}, jax.random.key(0), np.random.default_rng(0))
        ob = ctl.observe(np.zeros(2), {"target": target})
        ctl.plan(ob, 0)  # u_0 of the initial loop; u_1 is planned towards the target
        signs.append(np.sign(np.asarray(ctl._ahead.pending)[-1, 0]))
    assert signs == [1.0, -1.0]  # each push heads to its own observation's target
    assert phase.planner.jitted_step._cache_size() == 1
    assert Phase.create(_loss(0.0), space).loss_for(None, {}) is None  # default: the phase's loss


def test_control_step_reads_the_space_from_each_observation():
    """``Phase.space_of``: the bounds a step plans and explores in follow the reading."""
    model = _model()
    narrow, wide = Box.create(-0.1, 0.1), Box.create(-1.0, 1.0)
    phase = Phase.create(
        _loss(0.0),
        wide,
        horizon=4,
        steps_ahead=1,
        optimizer=GradientOptimizer(Budget(iterations=15)),
        loss_of=lambda obs, info: _loss(info["target"]),
        space_of=lambda obs, info, space: narrow if info["narrow"] else space,
    )
    task = Task.single(lambda: None, lambda obs, info: np.asarray(obs, float), phase)
    pushes = {}
    for is_narrow in (False, True):
        ctl = ControlStep(task, {"main": model}, {"main": wide}, jax.random.key(0), np.random.default_rng(0))
        ob = ctl.observe(np.zeros(2), {"target": 5.0, "narrow": is_narrow})
        plan = ctl.plan(ob, 0)
        assert (plan.lo[0], plan.hi[0]) == ((-0.1, 0.1) if is_narrow else (-1.0, 1.0))
        pushes[is_narrow] = float(np.asarray(ctl._ahead.pending)[-1, 0])
        rng = np.random.default_rng(1)
        explorer = ControlStep(task, {}, {"main": wide}, jax.random.key(0), rng, "control_space")
        assert abs(explorer.plan(ob, 0).u[0]) <= (0.1 if is_narrow else 1.0)
    # a far target saturates each space's bound
    assert abs(pushes[True] - 0.1) < 1e-6
    assert pushes[False] > 0.5
    bad = Phase.create(_loss(0.0), wide, space_of=lambda obs, info, space: Box.create([-1, -1], [1, 1]))
    with pytest.raises(ConfigError, match="control_dim 1"):
        bad.space_for(None, {}, wide)
