"""The control step of Algorithm 1: observe → phase → ahead plan → act → log.

One :class:`ControlStep` drives one trial. The simulated loop (:mod:`trmbrl.learning.loop`)
calls its parts in sequence; the real-time runner (:mod:`trmbrl.learning.realtime`) calls
``observe``, ``act`` and ``record`` on the tick thread (NumPy only) and ``plan`` on its
planning worker, so both run the same step.

Ahead planning (§2.3.2): at step t the control u_t was planned at t-n and is applied now,
while the plan for u_{t+n} starts from the prediction x̂_{t+n}. Each phase keeps its own
ahead state; when the phase changes, the new phase's planner restarts from x_t with
Algorithm 1's initial loop (its pending controls live in the new phase's space). A phase
without a model yet (exploration) draws u uniformly in its standard space U, or in its
state-dependent space with ``explore_in="control_space"``.
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import time
from collections.abc import Hashable, Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.learning.task import Task

_log = logging.getLogger(__name__)


@dataclasses.dataclass
class Observation:
    """One reading: the env's observation and info (with task metrics), x_t and its phase."""

    observation: Any
    info: dict
    x: np.ndarray
    phase: Hashable


@dataclasses.dataclass
class Plan:
    """What the plan for step t reports: u_t, its bounds, K_s/K_t, cost, timing, prediction."""

    u: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    k_s: float
    k_t: np.ndarray
    cost: float
    iterations: int
    plan_time: float
    predicted_mean: np.ndarray
    predicted_var: np.ndarray
    exploration: bool
    fallback: bool = False
    """u is the phase's safe control: the plan was non-finite, or late (real time)."""


@jax.jit
def _one_step(model, x, u):
    return model.propagate(x, jnp.zeros_like(x), u)


@jax.jit
def _bounds(space, s):
    return space.bounds(s)


class ControlStep:
    """The per-step logic of one trial, for every phase of ``task``.

    Args:
        task: the task.
        models: phase label -> model, None (or a missing label) for "no model yet".
        spaces: phase label -> control space for this trial (after ``for_trial``).
        key: PRNG key of the planners.
        rng: NumPy generator of exploration controls.
        explore_in: "standard" or "control_space" (see the module docstring).
    """

    def __init__(
        self,
        task: Task,
        models: Mapping[Hashable, Any] | None,
        spaces: Mapping[Hashable, Any],
        key: jax.Array,
        rng: np.random.Generator,
        explore_in: str = "standard",
    ):
        self.task, self.rng, self.explore_in = task, rng, explore_in
        self.models = dict(models or {})
        self.spaces = dict(spaces)
        self._key = key
        # NumPy copies of each standard space: exploration draws on the tick, without JAX
        self._box = {k: (np.asarray(sp.box.u_min), np.asarray(sp.box.u_max)) for k, sp in self.spaces.items()}
        self._starts = 0
        self._active: Hashable | None = None
        self._ahead = None
        self._infos: collections.deque = collections.deque()
        self.fallbacks = 0  # steps that applied the safe control for a non-finite plan

    def observe(self, observation: Any, info: dict) -> Observation:
        """x_t and its phase from one reading (NumPy only)."""
        x, info = self.task.observe(observation, info)
        return Observation(observation, info, x, self.task.phase(x, info))

    def space(self, ob: Observation):
        """The control space of ``ob``'s phase for this reading (``Phase.space_of``)."""
        return self.task.phases[ob.phase].space_for(ob.observation, ob.info, self.spaces[ob.phase])

    def explores(self, phase: Hashable) -> bool:
        """Whether ``phase`` has no model yet (its controls are random)."""
        return self.models.get(phase) is None

    def _planner_key(self) -> jax.Array:
        # one key per planner start; a one-phase task starts once, with the trial's key
        key = self._key if self._starts == 0 else jax.random.fold_in(self._key, self._starts)
        self._starts += 1
        return key

    def explore(self, ob: Observation) -> Plan:
        """A uniformly random u_t in the phase's space (no model yet)."""
        tic = time.perf_counter()
        d, u_dim = ob.x.shape[0], self.task.phases[ob.phase].control_dim
        if self.explore_in == "standard":
            lo, hi = self._box[ob.phase]
        else:
            s0 = jnp.asarray(np.concatenate([ob.x, np.zeros(d)]))
            b = _bounds(self.space(ob), s0)
            lo, hi = np.asarray(b.lo), np.asarray(b.hi)
        u = self.rng.uniform(lo, hi)
        nan_d = np.full(d, np.nan)
        return Plan(
            u,
            lo,
            hi,
            np.nan,
            np.full(u_dim, np.nan),
            np.nan,
            0,
            time.perf_counter() - tic,
            nan_d,
            nan_d.copy(),
            True,
        )

    def starts(self, ob: Observation) -> bool:
        """Whether planning for ``ob`` first runs Alg. 1's initial loop (a new phase)."""
        return self._active != ob.phase

    def _start(self, ob: Observation, t: int, iterations: int | None = None) -> None:
        """Alg. 1's initial loop for the phase of ``ob`` (trial start or phase switch)."""
        phase, model = self.task.phases[ob.phase], self.models[ob.phase]
        loss = phase.loss_for(ob.observation, ob.info)
        space = self.space(ob)
        self._ahead, infos = phase.planner.start(self._planner_key(), ob.x, model, space, t, loss, iterations)
        self._infos = collections.deque(infos)
        self._active = ob.phase

    def warm_up(
        self,
        ob: Observation,
        pending: np.ndarray,
        timed: tuple[int, ...] = (),
        starting: bool = False,
        switch_from: tuple[Observation, np.ndarray] | None = None,
    ) -> list[float]:
        """Run one :meth:`plan_ahead` job for ``ob.phase`` and forget it, so that the job's
        own small ops (slicing the plan and its bounds) compile before a clock starts.

        ``timed``: iteration counts to time afterwards, one job each (the counted-iteration
        variant is compiled first); returns their durations in s, for
        :class:`~trmbrl.planning.pacing.IterationPacer`. ``starting``: each timed job
        starts the phase (Alg. 1's initial loop, as after a phase switch) instead of
        stepping an already active planner. ``switch_from``: (observation, pending) of
        another phase, whose job runs untimed before each timed start job, so that the
        start job follows another phase's work, as on the clock.

        Afterwards the controller is as before: every attribute the job reassigns (the
        active planner, its pending plans, the planner-start count, the fallback count)
        is restored."""
        saved = dict(self.__dict__)
        self._active = None
        try:
            self.plan_ahead(ob, 0, pending)
            if timed:  # compile the counted variant, its initial loop included
                self._active = None
                self.plan_ahead(ob, 0, pending, iterations=1)
            times = []
            for k in timed:
                if starting and switch_from is not None:
                    self.plan_ahead(switch_from[0], 0, switch_from[1])
                if starting:
                    self._active = None
                tic = time.perf_counter()
                self.plan_ahead(ob, 0, pending, iterations=k)
                times.append(time.perf_counter() - tic)
            return times
        finally:
            self.__dict__.clear()
            self.__dict__.update(saved)

    def plan_ahead(
        self, ob: Observation, t: int, pending: np.ndarray, iterations: int | None = None
    ) -> tuple[np.ndarray, Plan]:
        """Plan u_{t+n} from x_t and the pending u_t..u_{t+n-1} (n, U): the real-time job.

        ``iterations``: None keeps the planner's budget; a count runs exactly that many
        (capped at the budget's), without recompiling (the real-time pacer sets it).

        Returns u_{t+n} and the :class:`Plan` describing it (its bounds and K_s/K_t at the
        predicted x̂_{t+n}); the one-step prediction is left NaN (filled in after a trial).
        """
        from trmbrl.planning.ahead import AheadState

        tic = time.perf_counter()
        phase, model, space = (self.task.phases[ob.phase], self.models[ob.phase], self.space(ob))
        if self._active != ob.phase:
            self._start(ob, t, iterations)
        state = AheadState(self._ahead.planner, jnp.asarray(pending))
        loss = phase.loss_for(ob.observation, ob.info)
        _, self._ahead, info, _ = phase.planner.step(state, ob.x, model, space, t, loss, iterations)
        # one transfer, then NumPy: eager slices of device arrays cost ~0.3 ms each
        pend, lo, hi, k_s, k_t, cost, its, finite = jax.device_get(
            (
                self._ahead.pending,
                info.lo,
                info.hi,
                info.k_s,
                info.k_t,
                info.cost,
                info.iterations,
                info.finite,
            )
        )
        u = np.asarray(pend[-1])
        info = info._replace(finite=finite)
        u, fallback = self._checked(ob, u, info, info, t + phase.planner.steps_ahead)
        nan_d = np.full(ob.x.shape[0], np.nan)
        return u, Plan(
            u,
            np.asarray(lo[0]),
            np.asarray(hi[0]),
            float(k_s[0]),
            np.asarray(k_t[0]),
            float(cost),
            int(its),
            time.perf_counter() - tic,
            nan_d,
            nan_d.copy(),
            False,
            fallback,
        )

    def predict(self, phase: Hashable, x: np.ndarray, u: np.ndarray):
        """The phase model's one-step prediction (mean, var) of x_{t+1} from (x_t, u_t)."""
        m, v = _one_step(self.models[phase], jnp.asarray(x), jnp.asarray(u))
        return np.asarray(m), np.asarray(v)

    def plan(self, ob: Observation, t: int) -> Plan:
        """u_t for step t: the ahead-planned control, or a random one without a model."""
        if self.explores(ob.phase):
            return self.explore(ob)
        phase = self.task.phases[ob.phase]
        space = self.space(ob)
        tic = time.perf_counter()
        model, planner = self.models[ob.phase], phase.planner
        if self._active != ob.phase:  # trial start or phase switch: Alg. 1's initial loop
            self._start(ob, t)
        loss = phase.loss_for(ob.observation, ob.info)
        u, self._ahead, plan_info, _ = planner.step(self._ahead, ob.x, model, space, t, loss)
        u = np.asarray(jax.block_until_ready(u))
        self._infos.append(plan_info)
        applied = self._infos.popleft()  # the plan that produced u_t (n steps ago)
        u, fallback = self._checked(ob, u, applied, plan_info, t)
        pred_m, pred_v = self.predict(ob.phase, ob.x, u)
        # one transfer, then NumPy, as in plan_ahead: eager slices of device arrays dispatch an op each
        lo, hi, k_s, k_t = jax.device_get((applied.lo, applied.hi, applied.k_s, applied.k_t))
        return Plan(
            u,
            lo[0],
            hi[0],
            float(k_s[0]),
            k_t[0],
            float(plan_info.cost),
            int(plan_info.iterations),
            time.perf_counter() - tic,
            pred_m,
            pred_v,
            False,
            fallback,
        )

    def _checked(self, ob: Observation, u: np.ndarray, applied, latest, t: int):
        """(u, False) for a usable plan, else (the phase's safe control, True), logged.

        A non-finite latest plan also poisons the pending controls, so the phase's
        planner restarts from the next observation (Alg. 1's initial loop).
        """
        if not bool(latest.finite):
            self._active = None
        if bool(applied.finite) and np.all(np.isfinite(u)):
            return u, False
        self.fallbacks += 1
        _log.warning(
            "step %d (phase %r): the plan is non-finite (u = %s); applying the safe control",
            t,
            ob.phase,
            np.array2string(u, precision=3),
        )
        return self.task.phases[ob.phase].safe(ob.observation, ob.info), True

    def act(self, ob: Observation, u: np.ndarray) -> np.ndarray:
        """The env action for pMPC control u in the current phase (NumPy only)."""
        return self.task.phases[ob.phase].action(u, ob.observation, ob.info)

    def target(self, ob: Observation, nxt: Observation) -> np.ndarray:
        """Training target for the sample taken at ``ob``: x_{t+1} in the phase/roles of t."""
        if self.task.target_info is None:
            return nxt.x
        info = self.task.target_info(nxt.info, ob.info)
        return np.asarray(self.task.state(nxt.observation, info), dtype=np.float64)


class StepLog:
    """Accumulates per-step records into a :class:`~trmbrl.learning.loop.TrialLog`."""

    def __init__(self, task: Task):
        self.task = task
        self.rows: dict[str, list] = collections.defaultdict(list)
        self.u_max = max(p.control_dim for p in task.phases.values())

    def _pad(self, v) -> np.ndarray:
        v = np.asarray(v, dtype=np.float64)
        if v.shape[-1] == self.u_max:
            return v
        return np.concatenate([v, np.full(self.u_max - v.shape[-1], np.nan)])

    def record(self, ob: Observation, plan: Plan, action, x_next, reward, info_next) -> None:
        """One step: x_t, u_t (NaN-padded to the widest phase), the plan and the outcome."""
        r = self.rows
        for name, val in (
            ("states", ob.x),
            ("next_states", x_next),
            ("predicted_mean", plan.predicted_mean),
            ("predicted_var", plan.predicted_var),
            ("k_s", plan.k_s),
            ("plan_time", plan.plan_time),
            ("plan_cost", plan.cost),
            ("plan_iterations", plan.iterations),
            ("plan_fallback", plan.fallback),
            ("rewards", reward),
            ("actions", action),
        ):
            r[name].append(np.asarray(val, dtype=np.float64))
        for name, val in (("controls", plan.u), ("lo", plan.lo), ("hi", plan.hi), ("k_t", plan.k_t)):
            r[name].append(self._pad(val))
        r["phases"].append(self.task.labels.index(ob.phase))
        r["exploration"].append(plan.exploration)
        for k in self.task.log_keys:
            if k not in info_next:
                raise ConfigError(f"info key {k!r} not in the env's info {sorted(info_next)}")
            r[f"info.{k}"].append(np.asarray(info_next[k]))

    def finish(self):
        """The trial's :class:`~trmbrl.learning.loop.TrialLog`."""
        from trmbrl.learning.loop import TrialLog

        arrays = {k: np.stack(v) for k, v in self.rows.items()}
        extras = {k[5:]: arrays.pop(k) for k in list(arrays) if k.startswith("info.")}
        arrays["plan_iterations"] = arrays["plan_iterations"].astype(np.int64)
        arrays["phases"] = arrays["phases"].astype(np.int64)
        arrays["plan_fallback"] = arrays["plan_fallback"].astype(bool)
        exploration = bool(arrays.pop("exploration").all())
        return TrialLog(**arrays, extras=extras, exploration=exploration)
