"""A fixed-rate real-time runner with the planner on a worker thread (thesis §2.3.2, §4.3.3).

The main thread ticks at ``rate_hz`` against the wall clock. At tick t it reads x_t, applies
u_t at once, and hands the worker the job "plan u_{t+n} from x_t and the pending controls"
(ahead planning: the worker predicts x̂_{t+n} and plans from it). The worker has until tick
t+n to deliver.

**A late plan never blocks the tick.** If u_t is not ready when tick t comes, the runner
applies the fallback and counts a deadline miss; the late result is discarded when it
arrives. The fallback is ``safe_control``: by default the zero vector, which for the
acceleration-command arms of this package (u = Δθ̇ per step) means "keep the current
commanded velocity, do not accelerate". Pass a callable ``safe_control(x_t) -> u`` for a
task-specific one (e.g. braking). While the worker is still busy at a tick, no new job is
queued for that tick (its control will be a fallback too), so work never piles up.

The tick thread must not run JAX computations (``env.step``, ``state_fn`` and the fallback
should be NumPy): XLA executes a device's computations in order, so a tick-side JAX op
would wait behind the plan running on the worker and stall the tick.

Reported per tick: the scheduled and actual tick times (jitter = actual - scheduled), the
control, whether it was a fallback, and the plan latency of each finished job.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import threading
import time
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.planning.ahead import AheadPMPC, AheadState

# Sleep until this close to a tick, then spin: time.sleep overshoots by ~0.1-1 ms.
_SPIN_S = 0.0005
_SWITCH_S = 0.0002

# job(x_t (D,), pending (n, U), t) -> u_{t+n} (U,); runs on the worker thread only.
PlanJob = Callable[[np.ndarray, np.ndarray, int], np.ndarray]


@dataclasses.dataclass
class RealTimeLog:
    """Per-tick record of a real-time run; T ticks, U controls.

    Attributes:
        scheduled: scheduled tick times, s since the start, (T,).
        actual: when each tick actually ran, s since the start, (T,).
        controls: applied controls, (T, U).
        fallback: whether tick t applied the safe control (a deadline miss), (T,).
        states: x_t at each tick, (T, D).
        plan_latency: seconds of each finished plan job, (J,).
        skipped_jobs: ticks whose job was not queued because the worker was still busy.
    """

    scheduled: np.ndarray
    actual: np.ndarray
    controls: np.ndarray
    fallback: np.ndarray
    states: np.ndarray
    plan_latency: np.ndarray
    skipped_jobs: int

    @property
    def jitter(self) -> np.ndarray:
        """actual - scheduled tick time, s, (T,)."""
        return self.actual - self.scheduled

    @property
    def deadline_misses(self) -> int:
        """Ticks whose planned control was not ready (the initial n ticks excluded)."""
        return int(self.fallback.sum())

    def summary(self) -> dict[str, float]:
        """Misses, jitter (mean/p99/max, ms) and plan latency (p50/p99/max, ms)."""
        j = np.abs(self.jitter) * 1e3
        lat = self.plan_latency * 1e3 if self.plan_latency.size else np.zeros(1)
        return {"ticks": int(self.scheduled.size), "deadline_misses": self.deadline_misses,
                "skipped_jobs": int(self.skipped_jobs), "jitter_mean_ms": float(j.mean()),
                "jitter_p99_ms": float(np.percentile(j, 99)), "jitter_max_ms": float(j.max()),
                "plan_p50_ms": float(np.percentile(lat, 50)),
                "plan_p99_ms": float(np.percentile(lat, 99)), "plan_max_ms": float(lat.max())}


def ahead_job(planner: AheadPMPC, model, space, key: jax.Array) -> PlanJob:
    """A :data:`PlanJob` running ``planner`` (its planner state lives in the closure)."""
    holder: dict[str, Any] = {}

    def job(x_t, pending, t):
        ps = holder.get("ps")
        if ps is None:
            ps = planner.pmpc.init(key)
        state = AheadState(ps, jnp.asarray(pending))
        _, state, _, _ = planner.step(state, x_t, model, space, t)
        holder["ps"] = state.planner
        return np.asarray(jax.block_until_ready(state.pending[-1]))

    return job


class _Worker(threading.Thread):
    """Runs one plan job at a time; results are keyed by the tick they are for."""

    def __init__(self, job: PlanJob):
        super().__init__(daemon=True)
        self.job = job
        self.cv = threading.Condition()
        self.request = None
        self.results: dict[int, np.ndarray] = {}
        self.latency: list[float] = []
        self.busy = False
        self.stop = False
        self.error: BaseException | None = None

    def submit(self, x, pending, t, target) -> bool:
        with self.cv:
            if self.busy or self.request is not None:
                return False
            self.request = (x, pending, t, target)
            self.cv.notify()
            return True

    def run(self):
        while True:
            with self.cv:
                while self.request is None and not self.stop:
                    self.cv.wait()
                if self.stop:
                    return
                x, pending, t, target = self.request
                self.request, self.busy = None, True
            tic = time.perf_counter()
            try:
                u = self.job(x, pending, t)
            except BaseException as e:  # surfaced by the runner, never swallowed
                self.error = e
                u = None
            with self.cv:
                self.latency.append(time.perf_counter() - tic)
                if u is not None:
                    self.results[target] = u
                self.busy = False


@dataclasses.dataclass
class RealTimeRunner:
    """Drive ``env`` at a fixed wall-clock rate with n-step-ahead planning on a worker.

    Attributes:
        env: Gymnasium-style env whose ``step(u)`` applies u and returns promptly.
        state_fn: ``(observation, info) -> x (D,)``.
        job: the plan job (see :func:`ahead_job`).
        control_dim: U.
        rate_hz: tick rate (40 Hz in the thesis' biped).
        steps_ahead: n >= 1 (the tick cannot wait for a plan, so n = 0 is not allowed).
        safe_control: fallback for a late plan: an array (U,) or ``x -> u`` (default zeros).
        priority: if set, run the tick thread under SCHED_FIFO at this priority (1-99,
            Linux, needs CAP_SYS_NICE) so that other processes cannot delay ticks; the
            thread's previous policy is restored afterwards. None keeps the OS default.
    """

    env: Any
    state_fn: Callable
    job: PlanJob
    control_dim: int
    rate_hz: float = 40.0
    steps_ahead: int = 1
    safe_control: Any = None
    priority: int | None = None

    def __post_init__(self):
        if not self.rate_hz > 0:
            raise ConfigError(f"rate_hz must be > 0, got {self.rate_hz!r}")
        if not (isinstance(self.steps_ahead, int) and self.steps_ahead >= 1):
            raise ConfigError(f"steps_ahead must be an int >= 1 for real-time use, "
                              f"got {self.steps_ahead!r}")
        if self.priority is not None and not 1 <= int(self.priority) <= 99:
            raise ConfigError(f"priority must be in [1, 99], got {self.priority!r}")
        # Resolve the fallback once, not in the tick loop.
        sc = self.safe_control
        if sc is None:
            zero = np.zeros(self.control_dim)
            self._safe = lambda x: zero
        elif callable(sc):
            self._safe = sc
        else:
            arr = np.asarray(sc, dtype=np.float64)
            if arr.shape != (self.control_dim,):
                raise ConfigError(f"safe_control must have shape ({self.control_dim},), "
                                  f"got {arr.shape}")
            self._safe = lambda x: arr

    def _raise_priority(self):
        """Switch this thread to SCHED_FIFO; returns (policy, param) to restore, or None."""
        if self.priority is None:
            return None
        old = (os.sched_getscheduler(0), os.sched_getparam(0))
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(self.priority)))
        except (PermissionError, AttributeError, OSError) as e:
            raise ConfigError(f"cannot set SCHED_FIFO priority {self.priority}: {e}") from e
        return old

    def run(self, ticks: int, *, initial_controls: np.ndarray | None = None,
            seed: int | None = None) -> RealTimeLog:
        """Run ``ticks`` ticks from ``env.reset`` and return the log.

        Args:
            ticks: number of control ticks.
            initial_controls: u_0..u_{n-1}, (n, U), applied before any plan can arrive
                (default: the safe control; these ticks are not counted as misses).
            seed: passed to ``env.reset``.
        """
        n, period = self.steps_ahead, 1.0 / self.rate_hz
        obs, info = self.env.reset(seed=seed)
        x = np.asarray(self.state_fn(obs, info))
        planned: dict[int, np.ndarray] = {}
        init = (np.stack([self._safe(x)] * n) if initial_controls is None
                else np.asarray(initial_controls, dtype=np.float64))
        if init.shape != (n, self.control_dim):
            raise ConfigError(f"initial_controls must have shape {(n, self.control_dim)}, "
                              f"got {init.shape}")
        for i in range(n):
            planned[i] = init[i]
        worker = _Worker(self.job)
        worker.start()
        sched, actual = np.zeros(ticks), np.zeros(ticks)
        controls, fallback = np.zeros((ticks, self.control_dim)), np.zeros(ticks, bool)
        states = np.zeros((ticks, x.shape[0]))
        skipped = 0
        restore = self._raise_priority()
        # A waking tick waits for the GIL up to one switch interval (5 ms by default).
        switch = sys.getswitchinterval()
        sys.setswitchinterval(_SWITCH_S)
        start = time.perf_counter()
        try:
            for t in range(ticks):
                due = start + t * period
                while (now := time.perf_counter()) < due - _SPIN_S:
                    time.sleep(max(0.0, due - now - _SPIN_S))
                while time.perf_counter() < due:
                    pass
                actual[t], sched[t] = time.perf_counter() - start, t * period
                if worker.error is not None:
                    raise worker.error
                with worker.cv:
                    planned.update(worker.results)
                    worker.results.clear()
                u = planned.pop(t, None)
                if u is None:
                    u, fallback[t] = np.asarray(self._safe(x), dtype=np.float64), True
                obs, _, terminated, truncated, info = self.env.step(u)
                controls[t], states[t] = u, x
                pending = np.stack([planned.get(t + i, u if i == 0 else self._safe(x))
                                    for i in range(n)])
                pending[0] = u
                skipped += not worker.submit(x, pending, t, t + n)
                for k in [k for k in planned if k <= t]:
                    del planned[k]
                x = np.asarray(self.state_fn(obs, info))
                if terminated or truncated:
                    sched, actual = sched[: t + 1], actual[: t + 1]
                    controls, fallback, states = controls[: t + 1], fallback[: t + 1], states[: t + 1]
                    break
        finally:
            sys.setswitchinterval(switch)
            if restore is not None:
                os.sched_setscheduler(0, *restore)
            with worker.cv:
                worker.stop = True
                worker.cv.notify()
            worker.join(timeout=5.0)
        return RealTimeLog(sched, actual, controls, fallback, states,
                           np.asarray(worker.latency), skipped_jobs=skipped)
