"""The real-time runner against an env that advances in wall-clock time."""

import time

import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.learning.realtime import RealTimeRunner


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


def slow_every(k, sleep_s, value=0.1):
    """A plan job that is late every k-th call (sleeps ``sleep_s``) and returns ``value``."""
    calls = []

    def job(x, pending, t):
        calls.append((t, pending.copy(), x.copy()))
        if len(calls) % k == 0:
            time.sleep(sleep_s)
        return np.array([value])

    return job, calls


def test_late_plans_fall_back_and_never_block_the_tick():
    # 20 Hz so that the VM's thread wake-up latency under load (10-50 ms) is not a miss
    rate, ticks = 20.0, 40
    job, calls = slow_every(10, sleep_s=0.2)  # a late plan spans 4 periods
    env = WallClockEnv()
    runner = RealTimeRunner(env, lambda o, i: o, job, control_dim=1, rate_hz=rate,
                            safe_control=[-0.05])
    tic = time.perf_counter()
    log = runner.run(ticks)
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
    runner = RealTimeRunner(WallClockEnv(), lambda o, i: o, job, control_dim=1, rate_hz=10.0)
    log = runner.run(20, initial_controls=np.array([[0.02]]))
    assert log.deadline_misses <= 2
    t, pending, x = calls[5]
    # the job for u_{t+1} received u_t (what was applied at tick t) as its pending control
    np.testing.assert_allclose(pending[0, 0], log.controls[t, 0])
    np.testing.assert_allclose(x, log.states[t])
    assert np.all(np.diff(log.actual) > 0)
    s = log.summary()
    assert s["ticks"] == 20 and s["jitter_max_ms"] >= 0


def test_job_errors_are_raised_not_swallowed():
    def bad(x, pending, t):
        raise RuntimeError("planner exploded")

    runner = RealTimeRunner(WallClockEnv(), lambda o, i: o, bad, control_dim=1, rate_hz=200.0)
    with pytest.raises(RuntimeError, match="exploded"):
        runner.run(20)


def test_config_errors():
    with pytest.raises(ConfigError, match="steps_ahead"):
        RealTimeRunner(WallClockEnv(), lambda o, i: o, None, 1, steps_ahead=0)
    with pytest.raises(ConfigError, match="safe_control"):
        RealTimeRunner(WallClockEnv(), lambda o, i: o, None, 1, safe_control=[0.0, 0.0])


def test_priority_must_be_a_valid_fifo_level():
    with pytest.raises(ConfigError, match="priority"):
        RealTimeRunner(WallClockEnv(), lambda o, i: o, lambda x, p, t: np.zeros(1), 1,
                       rate_hz=100.0, priority=0)
