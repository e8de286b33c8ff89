"""Algorithm 1 against the wall clock: a fixed-rate tick with ahead pMPC on a worker thread.

The runner drives a :class:`~trmbrl.learning.Task` with the same
:class:`~trmbrl.learning.step.ControlStep` as the simulated loop. At tick t the main
thread observes x_t and its phase, applies the already-planned u_t through the phase's
``act`` and hands the worker the job "plan u_{t+n} from x_t and the pending controls"
(``ControlStep.plan_ahead``). The worker has until tick t+n to deliver. Before the clock
starts, Algorithm 1's initial loop plans u_0..u_{n-1} (and compiles every phase's planner).

**A late plan never blocks the tick.** If u_t is not ready when tick t comes, the runner
applies the phase's safe control and counts a deadline miss; the late result is
discarded when it arrives. The default safe control is the zero vector, which for the
acceleration-command arms of this package (u = Δθ̇ per step) means "keep the commanded
velocity" and for the biped "only the PD holds". While the worker is still busy at a tick,
no new job is queued for that tick, so work never piles up. After a phase switch the
pending controls belong to the old phase's space, so the new phase starts from safe
controls until its first plan arrives. A phase without a model explores on the tick.

:meth:`RealTimeRunner.learn` runs whole trials this way and refits every phase's model
between trials (off the clock, while the robot rests): what a user on hardware needs.

The tick thread must not run JAX computations (``env.step``, the state, ``act`` and the
safe control should be NumPy): XLA executes a device's computations in order, so a
tick-side JAX op would wait behind the plan running on the worker and stall the tick.

Reported per tick (:class:`RealTimeLog`): the scheduled and actual tick times (jitter =
actual - scheduled), the control, whether it was a fallback, and the latency of each plan.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Callable, Hashable, Mapping
from typing import Any

import jax
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.learning.config import LoopConfig
from trmbrl.learning.dataset import Dataset
from trmbrl.learning.loop import LearningResult, TrialLog, learn
from trmbrl.learning.plan_worker import PlanJob, PlanWorker
from trmbrl.learning.realtime_log import JOB_FIELDS, RealTimeLog
from trmbrl.learning.step import ControlStep, Observation, Plan, StepLog
from trmbrl.learning.task import Task
from trmbrl.planning.pacing import IterationPacer

# Sleep until this close to a tick, then spin: time.sleep overshoots by ~0.1-1 ms.
_SPIN_S = 0.0005
_SWITCH_S = 0.0002


def _fallback_plan(u: np.ndarray, d: int) -> Plan:
    nan_u, nan_d = np.full(u.shape, np.nan), np.full(d, np.nan)
    return Plan(
        u, nan_u, nan_u.copy(), np.nan, nan_u.copy(), np.nan, 0, np.nan, nan_d, nan_d.copy(), False, True
    )


@dataclasses.dataclass
class RealTimeRunner:
    """Drive a task's env at a fixed wall-clock rate with n-step-ahead planning on a worker.

    Attributes:
        task: the task; its env's ``step(action)`` applies the action and returns promptly;
            every phase's planner needs ``steps_ahead`` >= 1 (the tick cannot wait).
        rate_hz: tick rate (40 Hz in the thesis' biped).
        safe_control: fallback pMPC control for a late plan: one array (U,) or
            ``observation -> u`` for every phase, or a mapping phase -> either
            (default: each phase's ``Phase.safe_control``, zeros unless set). A
            non-finite plan (``PlanInfo.finite``) is replaced by ``Phase.safe_control``
            on the worker; both show as ``TrialLog.plan_fallback``.
        priority: if set, run the tick thread under SCHED_FIFO at this priority (1-99,
            Linux, needs CAP_SYS_NICE) so that other processes cannot delay ticks; the
            thread's previous policy is restored afterwards. None keeps the OS default.
        pace: choose each plan's iteration count so that it is ready ``reserve_s`` before
            its tick (:class:`~trmbrl.planning.pacing.IterationPacer`, calibrated per phase
            before the clock starts, in ``pacers``; a job that starts a phase after a switch
            has its own, in ``start_pacers``; both carry over to later trials, as the
            job's shapes do not change; the planner's iteration budget is the cap). False
            runs the planner's own budget (its iterations, or its in-plan clock).
        reserve_s: time kept free before each plan's tick for the tick thread's own work.
        tail: the pacers' tail quantile (:class:`~trmbrl.planning.pacing.IterationPacer`):
            budget each job for the q-quantile of its recent actual / predicted times
            instead of the mean. None budgets for the mean. On the biped at 40 Hz the
            default 0.98 cut deadline misses from 2.9 % to 0.4 % of ticks.
    """

    task: Task
    rate_hz: float = 40.0
    safe_control: Any = None
    priority: int | None = None
    pace: bool = True
    reserve_s: float = 0.002
    tail: float | None = 0.98

    def __post_init__(self):
        if not self.rate_hz > 0:
            raise ConfigError(f"rate_hz must be > 0, got {self.rate_hz!r}")
        for label, phase in self.task.phases.items():
            n = phase.planner.steps_ahead
            if n < 1:
                raise ConfigError(f"phase {label!r}: steps_ahead must be >= 1 for real-time use, got {n}")
        if self.priority is not None and not 1 <= int(self.priority) <= 99:
            raise ConfigError(f"priority must be in [1, 99], got {self.priority!r}")
        if not 0 <= self.reserve_s < 1.0 / self.rate_hz:
            raise ConfigError(
                f"reserve_s must be in [0, one tick = {1.0 / self.rate_hz} s), got {self.reserve_s!r}"
            )
        if self.tail is not None and not 0 < self.tail < 1:
            raise ConfigError(f"tail must be None or in (0, 1), got {self.tail!r}")
        sc = self.safe_control
        per_phase = sc if isinstance(sc, Mapping) else {k: sc for k in self.task.labels}
        self._safe = {k: self._resolve(k, per_phase.get(k)) for k in self.task.labels}
        self.timing: list[RealTimeLog] = []
        self.pacers: dict[Hashable, IterationPacer] = {}
        self.start_pacers: dict[Hashable, IterationPacer] = {}

    def _resolve(self, label, sc) -> Callable[[Observation], np.ndarray]:
        u_dim = self.task.phases[label].control_dim
        if sc is None:  # the phase's own safe control (zeros unless the phase sets one)
            phase = self.task.phases[label]
            return lambda ob: phase.safe(ob.observation, ob.info)
        if callable(sc):
            return lambda ob: np.asarray(sc(ob), dtype=np.float64)
        arr = np.asarray(sc, dtype=np.float64)
        if arr.shape != (u_dim,):
            raise ConfigError(f"safe_control of phase {label!r} must have shape ({u_dim},), got {arr.shape}")
        return lambda ob: arr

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

    def run_trial(
        self,
        models: Mapping[Hashable, Any] | None = None,
        *,
        ticks: int,
        spaces: Mapping[Hashable, Any] | None = None,
        key: jax.Array | None = None,
        rng: np.random.Generator | None = None,
        seed: int | None = None,
        datasets: dict[Hashable, Dataset] | None = None,
        trial: int = 0,
        explore_in: str = "standard",
        job: PlanJob | None = None,
    ) -> tuple[TrialLog, RealTimeLog]:
        """One trial of at most ``ticks`` ticks from ``env.reset(seed=seed)``.

        Args:
            models: phase -> model (a missing phase explores on the tick).
            ticks: tick limit (the env may end the trial earlier).
            spaces: phase -> control space (default: each phase's own).
            key: PRNG key of the planners. rng: generator of exploration controls.
            seed: passed to ``env.reset``.
            datasets: phase -> sample set to extend with this trial's samples.
            trial: trial index stored with the samples.
            explore_in: "standard" or "control_space" (see ``LoopConfig``).
            job: replaces ``ControlStep.plan_ahead`` as the worker's job (tests, tools).
        """
        task, env = self.task, self.task.environment
        spaces = dict(spaces or {k: p.space for k, p in task.phases.items()})
        key = jax.random.key(0) if key is None else key
        rng = np.random.default_rng(0) if rng is None else rng
        ctl = ControlStep(task, models, spaces, key, rng, explore_in)
        planned_by_us = job is None
        period = 1.0 / self.rate_hz
        clock = {"start": np.inf, "jobs": []}
        job = job or self._job(ctl, clock, period)
        log = StepLog(task)
        ob = ctl.observe(*env.reset(seed=seed))
        planned = self._initial_plans(ctl, ob) if planned_by_us else {}
        phase_start, phase_now = 0, ob.phase
        worker = PlanWorker(job)
        worker.start()
        sched, actual, fallback = [], [], []
        expected = set(planned)
        skipped = 0
        restore = self._raise_priority()
        # A waking tick waits for the GIL up to one switch interval (5 ms by default).
        switch = sys.getswitchinterval()
        sys.setswitchinterval(_SWITCH_S)
        start = clock["start"] = time.perf_counter()
        try:
            for t in range(ticks):
                due = start + t * period
                while (now := time.perf_counter()) < due - _SPIN_S:
                    time.sleep(max(0.0, due - now - _SPIN_S))
                while time.perf_counter() < due:
                    pass
                actual.append(time.perf_counter() - start)
                sched.append(t * period)
                if worker.error is not None:
                    raise worker.error
                with worker.cv:
                    planned.update(worker.results)
                    worker.results.clear()
                if ob.phase != phase_now:
                    phase_start, phase_now = t, ob.phase
                plan, missed = self._control(ctl, ob, planned.pop(t, None))
                # the first n ticks of a phase have no plan yet: a fallback, not a miss
                n = task.phases[ob.phase].planner.steps_ahead
                fallback.append(missed and (t - phase_start >= n or t in expected))
                action = ctl.act(ob, plan.u)
                obs, reward, terminated, truncated, info = env.step(action)
                if not ctl.explores(ob.phase):
                    pending = np.stack(
                        [plan.u] + [self._pending(ctl, ob, planned.get(t + i)) for i in range(1, n)]
                    )
                    skipped += not worker.submit(ob, pending, t, t + n)
                for k in [k for k in planned if k <= t]:
                    del planned[k]
                nxt = ctl.observe(obs, info)
                target = ctl.target(ob, nxt)
                if datasets is not None:
                    if ob.phase not in datasets:
                        datasets[ob.phase] = Dataset(
                            ob.x.shape[0], task.phases[ob.phase].control_dim, phase=ob.phase
                        )
                    datasets[ob.phase].add(ob.x, plan.u, target, trial)
                log.record(ob, plan, action, target, reward, nxt.info)
                ob = nxt
                if terminated or truncated or (task.terminate is not None and task.terminate(ob.x, ob.info)):
                    break
        finally:
            sys.setswitchinterval(switch)
            if restore is not None:
                os.sched_setscheduler(0, *restore)
            with worker.cv:
                worker.stop = True
                worker.cv.notify()
            worker.join(timeout=5.0)
        if planned_by_us:  # a custom job's "models" need not be models
            self._fill_predictions(ctl, log)
        trial_log = log.finish()
        timing = RealTimeLog(
            np.asarray(sched),
            np.asarray(actual),
            trial_log.controls,
            np.asarray(fallback, bool),
            trial_log.states,
            np.asarray(worker.latency),
            skipped_jobs=skipped,
            jobs={k: np.asarray([row[k] for row in clock["jobs"]]) for k in JOB_FIELDS},
        )
        self.timing.append(timing)
        return trial_log, timing

    def _job(self, ctl: ControlStep, clock: dict, period: float) -> PlanJob:
        """The worker's job: ``plan_ahead``, paced to finish ``reserve_s`` before its tick."""

        def job(ob: Observation, pending: np.ndarray, t: int):
            # after a phase switch the job also runs Alg. 1's n initial plans: its own pacer
            starts = ctl.starts(ob)
            pacer = (self.start_pacers if starts else self.pacers).get(ob.phase)
            if pacer is None:
                return ctl.plan_ahead(ob, t, pending)
            n = self.task.phases[ob.phase].planner.steps_ahead
            tic = time.perf_counter()
            left = clock["start"] + (t + n) * period - self.reserve_s - tic
            k = pacer.iterations_for(left)
            predicted = pacer.predicted_s(k)
            out = ctl.plan_ahead(ob, t, pending, iterations=k)
            seconds = time.perf_counter() - tic
            pacer.observe(k, seconds)
            row = (t, starts, left, predicted, k, seconds)
            clock["jobs"].append(dict(zip(JOB_FIELDS, row, strict=True)))
            return out

        return job

    def _calibrate(self, ctl: ControlStep, probe: Observation, pending: np.ndarray, other) -> None:
        """Time the phase's step and start jobs at two iteration counts each (before the
        clock) for its two pacers. A start job measured 2.1-2.3x a step job (biped, n = 1),
        so budgeting it as (1 + n) step jobs made it late; on the clock it also ran
        1.15-1.25x (median) its calibration when timed back to back, so each timed start
        job follows a job of ``other`` (another phase's (probe, pending), or None)."""
        budget = getattr(
            getattr(self.task.phases[probe.phase].planner.pmpc, "optimizer", None), "budget", None
        )
        cap = getattr(budget, "iterations", None)
        if not self.pace or cap is None or cap < 2 or probe.phase in self.start_pacers:
            return  # pacers carry over between trials: the tail quantile needs samples
        small, large = 1, min(cap, 16)
        # the first jobs after a compile run slow (measured: up to 2x), so time 8 pairs
        for pacers, starting in ((self.pacers, False), (self.start_pacers, True)):
            switch_from = other if starting else None
            times = ctl.warm_up(probe, pending, (small, large) * 8, starting, switch_from)
            pacer = IterationPacer(cap=cap, tail=self.tail)
            pacer.calibrate(small, float(np.median(times[8::2])), large, float(np.median(times[9::2])))
            pacers[probe.phase] = pacer

    def _initial_plans(self, ctl: ControlStep, ob: Observation) -> dict:
        """Alg. 1's initial loop before the clock: u_0..u_{n-1}; compiles every planner."""
        planned: dict[int, tuple] = {}
        probes = []
        for label, phase in self.task.phases.items():
            if ctl.explores(label):
                continue
            probe = Observation(ob.observation, ob.info, ob.x, label)
            planner, model, space = phase.planner, ctl.models[label], ctl.space(probe)
            loss = phase.loss_for(ob.observation, ob.info)
            state, _ = planner.start(jax.random.key(0), ob.x, model, space, 0, loss)
            jax.block_until_ready(planner.step(state, ob.x, model, space, 0, loss))  # compile
            # the job's own small ops compile on first use, which made the first trial miss
            # deadlines: run one job per phase now
            probes.append((probe, np.stack([self._safe[label](probe)] * planner.steps_ahead)))
            ctl.warm_up(*probes[-1])
        for i, (probe, pending) in enumerate(probes):
            self._calibrate(ctl, probe, pending, probes[(i + 1) % len(probes)] if len(probes) > 1 else None)
        # a phase switch on the clock derives the new planner's key with fold_in
        jax.block_until_ready(jax.random.fold_in(ctl._key, 1))
        if not ctl.explores(ob.phase):
            ctl._start(ob, 0)
            pending = np.asarray(ctl._ahead.pending)
            for i, info in enumerate(ctl._infos):
                u = pending[i]
                planned[i] = (
                    ob.phase,
                    u,
                    Plan(
                        u,
                        np.asarray(info.lo[0]),
                        np.asarray(info.hi[0]),
                        float(info.k_s[0]),
                        np.asarray(info.k_t[0]),
                        float(info.cost),
                        int(info.iterations),
                        np.nan,
                        np.full(ob.x.shape[0], np.nan),
                        np.full(ob.x.shape[0], np.nan),
                        False,
                    ),
                )
        return planned

    def _control(self, ctl: ControlStep, ob: Observation, entry) -> tuple[Plan, bool]:
        """The plan for this tick: exploration, the delivered plan, or the safe control."""
        if ctl.explores(ob.phase):
            return ctl.explore(ob), False
        if entry is not None and entry[0] == ob.phase:
            return entry[2], False
        return _fallback_plan(self._safe[ob.phase](ob), ob.x.shape[0]), True

    def _pending(self, ctl, ob, entry) -> np.ndarray:
        if entry is not None and entry[0] == ob.phase:
            return entry[1]
        return self._safe[ob.phase](ob)

    @staticmethod
    def _fill_predictions(ctl: ControlStep, log: StepLog) -> None:
        """One-step predictions of the planned steps, computed after the trial (off the clock)."""
        rows = log.rows
        for i, phase_idx in enumerate(rows["phases"]):
            label = ctl.task.labels[phase_idx]
            if rows["exploration"][i] or ctl.explores(label):
                continue
            width = ctl.task.phases[label].control_dim
            m, v = ctl.predict(label, rows["states"][i], rows["controls"][i][:width])
            rows["predicted_mean"][i], rows["predicted_var"][i] = m, v

    def learn(
        self,
        config: LoopConfig | None = None,
        *,
        on_trial_end: Callable[[int, TrialLog, dict], None] | None = None,
        fit: Callable | None = None,
        stop: Callable[[int, TrialLog], bool] | None = None,
    ) -> LearningResult:
        """Algorithm 1 against the wall clock: :func:`~trmbrl.learning.learn`'s trials,
        each run by :meth:`run_trial` (``config.max_steps`` ticks), refits in between.
        ``self.timing`` collects each trial's :class:`RealTimeLog`."""

        def trial_fn(task, models, spaces, datasets, *, trial, config, key, rng):
            log, _ = self.run_trial(
                models,
                ticks=config.max_steps,
                spaces=spaces,
                key=key,
                rng=rng,
                seed=int(rng.integers(2**31)),
                datasets=datasets,
                trial=trial,
                explore_in=config.explore_in,
            )
            return log

        return learn(self.task, config, on_trial_end=on_trial_end, fit=fit, stop=stop, run=trial_fn)
