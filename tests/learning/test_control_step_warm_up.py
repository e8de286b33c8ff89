"""``ControlStep.warm_up`` runs one ahead job and forgets it: the controller afterwards
plans exactly as one that never ran it, and is restored even when the job fails."""

import jax
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.learning import Phase, Task
from trmbrl.learning.step import ControlStep
from trmbrl.planning import Box, Budget, GradientOptimizer, QuadraticLoss

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")


def _controller():
    model = _lg.LinearGaussian.create([[1.0, 0.1], [0.0, 1.0]], [[0.0], [1.0]], w=[1e-4, 1e-4])
    space = Box.create(-1.0, 1.0)
    loss = QuadraticLoss.create(np.diag([1.0, 0.01]), 1e-3 * np.eye(1), target=[0.5, 0.0])
    phase = Phase.create(
        loss, space, horizon=4, steps_ahead=1, optimizer=GradientOptimizer(Budget(iterations=10))
    )
    task = Task.single(lambda: None, lambda obs, info: np.asarray(obs, float), phase)
    return ControlStep(task, {"main": model}, {"main": space}, jax.random.key(3), np.random.default_rng(0))


def test_after_warm_up_the_controller_plans_as_one_that_never_ran_it():
    warmed, fresh = _controller(), _controller()
    ob = warmed.observe(np.array([0.1, 0.0]), {})
    warmed.warm_up(ob, np.array([[0.3]]))
    assert warmed._active is None and warmed._ahead is None and warmed._starts == 0
    u_w, plan_w = warmed.plan_ahead(ob, 0, np.array([[0.0]]))
    u_f, plan_f = fresh.plan_ahead(fresh.observe(np.array([0.1, 0.0]), {}), 0, np.array([[0.0]]))
    np.testing.assert_array_equal(u_w, u_f)
    assert plan_w.cost == plan_f.cost and warmed._starts == fresh._starts == 1


def test_warm_up_restores_the_controller_when_the_job_fails(monkeypatch):
    ctl = _controller()
    ob = ctl.observe(np.array([0.1, 0.0]), {})
    ctl.plan_ahead(ob, 0, np.array([[0.0]]))
    before = dict(ctl.__dict__)

    def failing(ob, t, pending):
        ctl._active, ctl._starts = "broken", 99
        raise RuntimeError("job failed")

    monkeypatch.setattr(ctl, "plan_ahead", failing)
    with pytest.raises(RuntimeError, match="job failed"):
        ctl.warm_up(ob, np.array([[0.0]]))
    monkeypatch.undo()
    assert ctl.__dict__ == before
