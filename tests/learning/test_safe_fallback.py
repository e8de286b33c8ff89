"""A non-finite plan makes the loop apply the phase's safe control and log it (issue 16)."""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, Phase, learn
from trmbrl.tasks.toy.task import make_toy

_loop_tests = load_module(TESTS / "learning" / "test_loop.py")
lstsq_fit = _loop_tests.lstsq_fit

NAN_FROM, NAN_TO = 10.0, 14.0  # the loss is NaN at time indices in [10, 14)
SAFE = np.array([0.01, -0.02])


def poisoned_toy():
    """The toy task with a loss that is NaN for a window of time indices."""
    toy = make_toy(iterations=4)
    base = toy.phases["main"]

    def loss(s, u, t):
        return jnp.where((t >= NAN_FROM) & (t < NAN_TO), jnp.nan, base.loss(s, u, t))

    pmpc = base.planner.pmpc
    phase = Phase.create(
        loss,
        base.space,
        horizon=pmpc.horizon,
        optimizer=pmpc.optimizer,
        steps_ahead=base.planner.steps_ahead,
        safe_control=SAFE,
    )
    return dataclasses.replace(toy, phases={"main": phase}), pmpc.horizon


def test_non_finite_plans_apply_the_safe_control_and_are_logged(caplog):
    task, h = poisoned_toy()
    res = learn(task, LoopConfig(trials=2, max_steps=25, seed=0), fit=lstsq_fit)
    log = res.trials[1]
    t = np.arange(log.steps)
    # u_t comes from the plan made at t-1 for time t; its loss sees t+1 .. t+H
    expected = (t + h >= NAN_FROM) & (t + 1 < NAN_TO)
    np.testing.assert_array_equal(log.plan_fallback, expected)
    np.testing.assert_array_equal(log.controls[expected], np.broadcast_to(SAFE, (expected.sum(), 2)))
    # planning recovers after the window: controls are finite plans again, not the safe one
    after = t >= NAN_TO
    assert np.all(np.isfinite(log.controls)) and not np.any(log.plan_fallback[after])
    assert np.all(np.abs(log.controls[after] - SAFE).max(axis=1) > 0)
    assert not res.trials[0].plan_fallback.any()  # exploration never falls back
    assert "non-finite" in caplog.text


def test_safe_control_is_validated():
    toy = make_toy(iterations=4)
    base = toy.phases["main"]
    with pytest.raises(ConfigError, match="safe_control"):
        Phase.create(base.loss, base.space, safe_control=[np.nan, 0.0])
    with pytest.raises(ConfigError, match="safe_control"):
        Phase.create(base.loss, base.space, safe_control=[0.0])
    phase = Phase.create(base.loss, base.space, safe_control=lambda obs, info: [1.0])
    with pytest.raises(ConfigError, match="safe_control returned"):
        phase.safe(None, {})


def test_the_real_time_runner_falls_back_on_non_finite_plans():
    from trmbrl.learning import RealTimeRunner

    task, h = poisoned_toy()
    res = learn(task, LoopConfig(trials=1, max_steps=25, seed=0), fit=lstsq_fit)
    model = lstsq_fit(res.dataset.inputs, res.dataset.targets, None)
    runner = RealTimeRunner(task, rate_hz=10.0)  # default: the phase's safe control
    log, _ = runner.run_trial({"main": model}, ticks=25)
    t = np.arange(log.steps)
    # the job at tick t plans u_{t+1} from x̂_{t+1}; its loss sees t+2 .. t+1+H
    expected = (t + h >= NAN_FROM) & (t + 1 < NAN_TO)
    assert log.plan_fallback[expected].all()  # late plans (load) may add more fallbacks
    np.testing.assert_array_equal(
        log.controls[log.plan_fallback], np.broadcast_to(SAFE, (log.plan_fallback.sum(), 2))
    )
    assert np.all(np.isfinite(log.controls))
