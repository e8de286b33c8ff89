"""The real-time runner against an env that advances in wall-clock time."""

import time

import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, Phase, Plan, RealTimeRunner, Task, learn
from trmbrl.planning import Box
from trmbrl.tasks.toy.task import make_toy

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")


class WallClockEnv:
    """A point mass whose velocity command integrates u; it moves with real elapsed time."""

    def __init__(self):
        self.t_last = None

    def _advance(self):
        now = time.perf_counter()
        self.pos += self.vel * (now - self.t_last)
        self.t_last = now

    def reset(self, seed=None):
        self.pos, self.vel, self.t_last = 0.0, 0.0, time.perf_counter()
        self.applied = []
        return np.array([self.pos, self.vel]), {}

    def step(self, u):
        self._advance()
        self.vel += float(u[0])
        self.applied.append((time.perf_counter(), float(u[0])))
        return np.array([self.pos, self.vel]), 0.0, False, False, {}


def point_task(env, steps_ahead=1):
    """A one-phase task on ``env`` whose planner the fake jobs below stand in for."""
    phase = Phase.create(lambda s, u, t: jnp.sum(s**2), Box.create(-1.0, 1.0, 1), steps_ahead=steps_ahead)
    return Task.single(env, lambda o, i: np.asarray(o, float), phase)


def _plan(u):
    nan = np.full(1, np.nan)
    return Plan(u, nan, nan, np.nan, nan, np.nan, 0, np.nan, np.full(2, np.nan), np.full(2, np.nan), False)


MODELS = {"main": "a model"}  # the phase has a model, so the (fake) job plans


def slow_every(k, sleep_s, value=0.1):
    """A plan job that is late every k-th call (sleeps ``sleep_s``) and returns ``value``."""
    calls = []

    def job(ob, pending, t):
        calls.append((t, pending.copy(), ob.x.copy()))
        if len(calls) % k == 0:
            time.sleep(sleep_s)
        return np.array([value]), _plan(np.array([value]))

    return job, calls


def test_late_plans_fall_back_and_never_block_the_tick():
    # 20 Hz so that the VM's thread wake-up latency under load (10-50 ms) is not a miss
    rate, ticks = 20.0, 40
    job, calls = slow_every(10, sleep_s=0.2)  # a late plan spans 4 periods
    env = WallClockEnv()
    runner = RealTimeRunner(point_task(env), rate_hz=rate, safe_control=[-0.05])
    tic = time.perf_counter()
    _, log = runner.run_trial(MODELS, ticks=ticks, job=job)
    wall = time.perf_counter() - tic
    assert log.scheduled.size == ticks and len(env.applied) == ticks
    # every tick applied something: the plan (0.1) or the documented fallback (-0.05)
    used_fallback = np.isclose(log.controls[:, 0], -0.05)
    assert used_fallback[0] and not log.fallback[0]  # u_0 is the initial control, no miss
    np.testing.assert_array_equal(used_fallback[1:], log.fallback[1:])
    np.testing.assert_allclose(log.controls[1:][~log.fallback[1:], 0], 0.1)
    assert 3 <= log.deadline_misses <= 36
    assert log.skipped_jobs >= 1  # while a slow job ran, no new job piled up
    # the schedule kept going: a blocking runner would need >= 3 x 150 ms more
    assert wall < ticks / rate + 0.3
    assert log.plan_latency.max() >= 0.2


def test_fast_plans_have_no_misses_and_use_the_ahead_pending_control():
    job, calls = slow_every(10**9, 0.0, value=0.02)
    # a 100 ms period: this checks semantics, not the VM's thread wake-up latency
    runner = RealTimeRunner(point_task(WallClockEnv()), rate_hz=10.0)
    _, log = runner.run_trial(MODELS, ticks=20, job=job)
    assert log.deadline_misses <= 2
    t, pending, x = calls[5]
    # the job for u_{t+1} received u_t (what was applied at tick t) as its pending control
    np.testing.assert_allclose(pending[0, 0], log.controls[t, 0])
    np.testing.assert_allclose(x, log.states[t])
    assert np.all(np.diff(log.actual) > 0)
    s = log.summary()
    assert s["ticks"] == 20 and s["jitter_max_ms"] >= 0


def test_job_errors_are_raised_not_swallowed():
    def bad(ob, pending, t):
        raise RuntimeError("planner exploded")

    runner = RealTimeRunner(point_task(WallClockEnv()), rate_hz=200.0)
    with pytest.raises(RuntimeError, match="exploded"):
        runner.run_trial(MODELS, ticks=20, job=bad)


def test_config_errors():
    with pytest.raises(ConfigError, match="steps_ahead"):
        RealTimeRunner(point_task(WallClockEnv(), steps_ahead=0))
    with pytest.raises(ConfigError, match="safe_control"):
        RealTimeRunner(point_task(WallClockEnv()), safe_control=[0.0, 0.0])


def test_priority_must_be_a_valid_fifo_level():
    with pytest.raises(ConfigError, match="priority"):
        RealTimeRunner(point_task(WallClockEnv()), rate_hz=100.0, priority=0)


def lstsq_fit(X, Y, key):
    d = Y.shape[1]
    Z = np.hstack([X, np.ones((len(X), 1))])
    W, *_ = np.linalg.lstsq(Z, Y, rcond=None)
    res = Y - Z @ W
    return _lg.LinearGaussian.create(W[:d].T, W[d:-1].T, W[-1], res.var(axis=0))


def test_learns_against_the_wall_clock_with_the_simulated_loops_step():
    # 20 Hz ticks on the toy arm: trial 0 explores on the tick, trial 1 plans on the worker
    toy = make_toy(iterations=5, dt=0.05)
    cfg = LoopConfig(trials=2, max_steps=30, seed=3)
    runner = RealTimeRunner(toy, rate_hz=20.0)
    seen = []
    res = runner.learn(cfg, fit=lstsq_fit, on_trial_end=lambda i, log, m: seen.append(m))
    sim = learn(toy, cfg, fit=lstsq_fit)
    # the same step: the exploration trial is the simulated loop's, sample for sample
    np.testing.assert_array_equal(res.trials[0].states, sim.trials[0].states)
    np.testing.assert_array_equal(res.trials[0].controls, sim.trials[0].controls)
    assert seen[0] == {} and "main" in seen[1] and len(res.dataset) == 60
    log, timing = res.trials[1], runner.timing[1]
    assert not log.exploration and timing.scheduled.size == 30
    planned = ~timing.fallback
    assert planned.sum() >= 15, timing.summary()  # most ticks got their plan in time
    u, lo, hi = log.controls[planned], log.lo[planned], log.hi[planned]
    assert np.all((u >= lo - 1e-9) & (u <= hi + 1e-9))
    # the one-step predictions were filled in after the trial, off the clock
    assert np.all(np.isfinite(log.predicted_mean[planned]))
    np.testing.assert_array_equal(res.dataset.inputs[30:, 6:], log.controls)


def two_phase_toy():
    """The toy arm as two identical phases that switch every 5 observations, and a model."""
    import dataclasses
    import itertools

    toy = make_toy(iterations=5, dt=0.05)
    explored = learn(toy, LoopConfig(trials=1, max_steps=30, seed=3), fit=lstsq_fit)
    model = lstsq_fit(explored.dataset.inputs, explored.dataset.targets, None)
    calls = itertools.count()
    task = dataclasses.replace(
        toy,
        phases={"a": toy.phases["main"], "b": toy.phases["main"]},
        phase_of=lambda x, info: "ab"[(next(calls) // 5) % 2],
    )
    return task, model


def test_nothing_compiles_while_the_clock_runs(monkeypatch):
    """Every XLA compile of a trial happens before its first tick (the job's small ops too)."""
    import jax

    toy = make_toy(iterations=5, dt=0.05)
    explored = learn(toy, LoopConfig(trials=1, max_steps=30, seed=3), fit=lstsq_fit)
    model = lstsq_fit(explored.dataset.inputs, explored.dataset.targets, None)
    jax.clear_caches()  # as in a fresh process: nothing compiled yet
    compiles, steps = [], []

    def on_event(name, secs, **kw):
        if "compil" in name:
            compiles.append((time.perf_counter(), name))

    env = toy.environment
    step = env.step
    monkeypatch.setattr(env, "step", lambda a: (steps.append(time.perf_counter()), step(a))[1])
    jax.monitoring.register_event_duration_secs_listener(on_event)
    try:
        RealTimeRunner(toy, rate_hz=20.0).run_trial({"main": model}, ticks=20, seed=0)
    finally:
        jax.monitoring.unregister_event_duration_listener(on_event)
    assert len(steps) >= 10 and compiles, "the trial ran and compiled before its clock"
    on_clock = [name for t, name in compiles if steps[0] <= t <= steps[-1]]
    assert on_clock == []


def test_nothing_compiles_on_the_clock_at_a_phase_switch(monkeypatch):
    """Two phases switching every 5 ticks: a switch starts a planner on the clock too."""
    import jax

    task, model = two_phase_toy()
    jax.clear_caches()
    compiles, steps = [], []

    def on_event(name, secs, **kw):
        if "compil" in name:
            compiles.append((time.perf_counter(), name))

    step = task.environment.step
    monkeypatch.setattr(task.environment, "step", lambda a: (steps.append(time.perf_counter()), step(a))[1])
    jax.monitoring.register_event_duration_secs_listener(on_event)
    try:
        log, _ = RealTimeRunner(task, rate_hz=20.0).run_trial({"a": model, "b": model}, ticks=20, seed=0)
    finally:
        jax.monitoring.unregister_event_duration_listener(on_event)
    assert len(set(log.phases.tolist())) == 2 and len(steps) >= 10, "both phases ran"
    on_clock = [name for t, name in compiles if steps[0] <= t <= steps[-1]]
    assert on_clock == []


def test_paced_plans_run_the_count_their_pacer_chose(monkeypatch):
    """The pacer's count reaches the compiled plan; without pacing the budget's count runs."""
    from trmbrl.planning.pacing import IterationPacer

    toy = make_toy(iterations=5, dt=0.05)
    explored = learn(toy, LoopConfig(trials=1, max_steps=30, seed=3), fit=lstsq_fit)
    model = lstsq_fit(explored.dataset.inputs, explored.dataset.targets, None)
    chosen = []

    def choose(self, seconds):
        chosen.append(2 + len(chosen) % 3)
        return chosen[-1]

    monkeypatch.setattr(IterationPacer, "iterations_for", choose)
    runner = RealTimeRunner(toy, rate_hz=20.0)
    log, timing = runner.run_trial({"main": model}, ticks=20, seed=0)
    pacer = runner.pacers["main"]
    assert pacer.calibrated and pacer.per_iteration_s > 0
    its = log.plan_iterations[~timing.fallback]
    assert chosen and set(its[1:].tolist()) <= {2, 3, 4}  # tick 0 holds Alg. 1's initial plan
    log, timing = RealTimeRunner(toy, rate_hz=20.0, pace=False).run_trial({"main": model}, ticks=20, seed=0)
    assert set(log.plan_iterations[~timing.fallback].tolist()) == {5}


def test_reserve_must_fit_in_a_tick():
    with pytest.raises(ConfigError, match="0.05"):
        RealTimeRunner(point_task(WallClockEnv()), rate_hz=40.0, reserve_s=0.05)


def test_a_phase_switch_job_is_paced_by_its_own_start_pacer(monkeypatch):
    """A job after a phase switch also runs Alg. 1's initial loop. It measured 2.1-2.3x a step
    job on the biped, so halving its time made it late: it gets the whole time to its tick,
    with a pacer calibrated on start jobs."""
    from trmbrl.planning.pacing import IterationPacer

    task, model = two_phase_toy()
    asked = []
    choose = IterationPacer.iterations_for
    monkeypatch.setattr(
        IterationPacer, "iterations_for", lambda self, s: (asked.append((id(self), s)), choose(self, s))[1]
    )
    runner = RealTimeRunner(task, rate_hz=20.0)
    log, _ = runner.run_trial({"a": model, "b": model}, ticks=30, seed=0)
    assert len(set(log.phases.tolist())) == 2
    assert set(runner.start_pacers) == set(runner.pacers) == {"a", "b"}
    assert all(p.calibrated for p in runner.start_pacers.values())
    starts = {id(p) for p in runner.start_pacers.values()}
    steps = {id(p) for p in runner.pacers.values()}
    start_asks = [s for i, s in asked if i in starts]
    step_asks = [s for i, s in asked if i in steps]
    assert start_asks and step_asks and len(start_asks) + len(step_asks) == len(asked)
    period = 1 / 20.0
    # the whole time to the tick (50 ms less the 2 ms reserve and the tick's own work)
    assert min(start_asks) > 0.6 * period


def test_the_tail_must_be_a_quantile():
    with pytest.raises(ConfigError, match="1.5"):
        RealTimeRunner(point_task(WallClockEnv()), tail=1.5)
