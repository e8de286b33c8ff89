"""A learning task: the three task-relevant pieces of thesis §5.2, per phase (Eq. 4.13).

A :class:`Task` is what :func:`trmbrl.learning.learn` and the real-time runner consume:

- the env (or a factory for it) and the state reformulation x = state(observation, info)
  (§5.2 steps 1-3);
- a mapping from phase label to :class:`Phase`, plus ``phase_of(x, info)`` that says which
  phase a step is in; one-phase tasks (:meth:`Task.single`) need neither label nor
  ``phase_of``;
- its loop settings (a :class:`~trmbrl.learning.config.LoopConfig`) and what it logs.

A :class:`Phase` holds its stage loss (§5.2 step 4) and control space (step 5), the ahead
pMPC that plans in that space, and ``act(u, obs, info) -> action``: how a pMPC control
becomes the env's action (e.g. the biped's PD holds on the joints that pMPC does not
drive). Each phase has its own model (Eq. 4.13): the loop fits it on that phase's samples.
A loss may read the observation (``loss_of``, e.g. a target drawn per episode that is not a
model state): it is a traced planner argument, so a new value never recompiles the planner.

At a phase switch the biped's leg roles swap, so the state of t+1 is ordered by the new
roles. ``target_info(info_next, info_t)`` re-expresses t+1's readings in the phase and
roles of time t, so that a sample's input and target use the same ones (Eq. 4.13).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable, Mapping
from typing import Any

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.learning.config import LoopConfig
from trmbrl.planning.ahead import AheadPMPC
from trmbrl.planning.budget import Budget
from trmbrl.planning.control_spaces import ControlSpace
from trmbrl.planning.gradient import GradientOptimizer
from trmbrl.planning.pmpc import PMPC, StageLoss

# act(u (U,), observation, info) -> env action
ActFn = Callable[[np.ndarray, Any, dict], np.ndarray]


@dataclasses.dataclass(frozen=True, eq=False)
class Phase:
    """One phase of a task: its loss, control space, planner and action map.

    Attributes:
        loss: stage loss ℓ(s_next, u, t_next) of this phase (the planner's loss).
        space: the phase's control space; its ``control_dim`` is this phase's U.
        planner: the ahead pMPC planning in ``space`` with ``loss``.
        act: ``act(u, obs, info) -> action``; None applies u itself.
        safe_control: the pMPC control applied when a plan is unusable (non-finite,
            ``PlanInfo.finite``) or late (real time): an array (U,) or
            ``(obs, info) -> u``; None is the zero vector, which for this package's
            acceleration-command arms (u = Δq̇ per step) keeps the commanded velocity.
        loss_of: ``(obs, info) -> loss`` giving the stage loss for this reading, a pytree
            with ``loss``'s structure and new array leaves (e.g. the episode's target);
            None plans with ``loss`` itself.
        space_of: ``(obs, info, space) -> space`` giving the control space for this
            reading from the trial's (``space.for_trial(N)``), e.g. a target speed that
            changes within a trial (Fig. 4.13); None plans in the trial's space. A space
            whose static parts differ compiles the planner once per distinct variant.
    """

    loss: StageLoss
    space: ControlSpace
    planner: AheadPMPC
    act: ActFn | None = None
    safe_control: Any = None
    loss_of: Callable[[Any, dict], StageLoss] | None = None
    space_of: Callable[[Any, dict, ControlSpace], ControlSpace] | None = None

    def __post_init__(self):
        if not isinstance(self.space, ControlSpace):
            raise ConfigError(
                f"space must implement ControlSpace (control_dim, box, bounds, "
                f"for_trial), got {type(self.space).__name__}"
            )
        if self.planner.pmpc.loss is not self.loss:
            raise ConfigError("the phase's planner must plan with the phase's loss")
        if self.planner.pmpc.control_dim != self.space.control_dim:
            raise ConfigError(
                f"planner control_dim {self.planner.pmpc.control_dim} differs from "
                f"the space's {self.space.control_dim}"
            )
        sc = self.safe_control
        if sc is not None and not callable(sc):
            arr = np.asarray(sc, dtype=np.float64)
            if arr.shape != (self.control_dim,) or not np.all(np.isfinite(arr)):
                raise ConfigError(
                    f"safe_control must be {self.control_dim} finite numbers or a function, got {sc!r}"
                )
            object.__setattr__(self, "safe_control", arr)

    @classmethod
    def create(
        cls,
        loss: StageLoss,
        space: ControlSpace,
        *,
        horizon: int = 3,
        optimizer: Any = None,
        steps_ahead: int = 1,
        act: ActFn | None = None,
        safe_control: Any = None,
        loss_of: Callable[[Any, dict], StageLoss] | None = None,
        space_of: Callable[[Any, dict, ControlSpace], ControlSpace] | None = None,
    ) -> Phase:
        """A phase with an ahead pMPC (default: gradient optimiser, 20 iterations, lr 0.1)."""
        opt = GradientOptimizer(Budget(iterations=20), learning_rate=0.1) if optimizer is None else optimizer
        pmpc = PMPC(loss, horizon=horizon, control_dim=space.control_dim, optimizer=opt)
        return cls(loss, space, AheadPMPC(pmpc, steps_ahead), act, safe_control, loss_of, space_of)

    @property
    def control_dim(self) -> int:
        """U of this phase."""
        return self.space.control_dim

    def safe(self, observation: Any, info: dict) -> np.ndarray:
        """The safe pMPC control (U,) for this reading (NumPy only: it runs on the tick)."""
        sc = self.safe_control
        if sc is None:
            return np.zeros(self.control_dim)
        if not callable(sc):
            return sc
        u = np.asarray(sc(observation, info), dtype=np.float64)
        if u.shape != (self.control_dim,) or not np.all(np.isfinite(u)):
            raise ConfigError(f"safe_control returned {u!r}; need {self.control_dim} finite numbers")
        return u

    def loss_for(self, observation: Any, info: dict) -> StageLoss | None:
        """The planner's loss for this reading (``loss_of``); None: the phase's own ``loss``."""
        return None if self.loss_of is None else self.loss_of(observation, info)

    def space_for(self, observation: Any, info: dict, space: ControlSpace) -> ControlSpace:
        """The control space for this reading (``space_of``); the trial's ``space`` without one."""
        if self.space_of is None:
            return space
        got = self.space_of(observation, info, space)
        if not isinstance(got, ControlSpace) or got.control_dim != self.control_dim:
            raise ConfigError(
                f"space_of returned {type(got).__name__}; need a ControlSpace with "
                f"control_dim {self.control_dim}"
            )
        return got

    def action(self, u: np.ndarray, observation: Any, info: dict) -> np.ndarray:
        """The env action for pMPC control u."""
        return u if self.act is None else np.asarray(self.act(u, observation, info))


@dataclasses.dataclass(frozen=True, eq=False)
class Task:
    """Everything the MBRL loop needs to learn one robot task.

    Attributes:
        env: a Gymnasium env (``step`` advances one control period), or a zero-argument
            factory of one (called once, by :attr:`environment`).
        state: the state reformulation ``(observation, info) -> x (D,)``.
        phases: phase label -> :class:`Phase`, in a fixed order (labels index logs by it).
        phase_of: ``(x, info) -> label`` of the current step; needed with several phases.
        loop: the task's default loop settings.
        log_keys: env ``info`` entries (after ``step_metrics``) logged per step.
        step_metrics: ``info -> dict`` of per-step task metrics added to ``info`` before
            logging (e.g. the tracking error, which the env does not know).
        terminate: extra end condition ``(x, info) -> bool`` (the set X_end).
        target_info: ``(info_next, info_t) -> info`` re-expressing t+1's readings in the
            phase and roles of time t for the training target; None uses info_next.
    """

    env: Any
    state: Callable[[Any, dict], np.ndarray]
    phases: Mapping[Hashable, Phase]
    phase_of: Callable[[np.ndarray, dict], Hashable] | None = None
    loop: LoopConfig = LoopConfig()
    log_keys: tuple[str, ...] = ()
    step_metrics: Callable[[dict], dict] | None = None
    terminate: Callable[[np.ndarray, dict], bool] | None = None
    target_info: Callable[[dict, dict], dict] | None = None

    def __post_init__(self):
        if not self.phases:
            raise ConfigError("a task needs at least one phase")
        for label, phase in self.phases.items():
            if not isinstance(phase, Phase):
                raise ConfigError(f"phase {label!r} must be a Phase, got {type(phase).__name__}")
        if len(self.phases) > 1 and self.phase_of is None:
            raise ConfigError(f"a task with phases {list(self.phases)} needs phase_of(x, info)")
        object.__setattr__(self, "phases", dict(self.phases))
        object.__setattr__(self, "log_keys", tuple(self.log_keys))

    @classmethod
    def single(cls, env: Any, state: Callable, phase: Phase, **options) -> Task:
        """A one-phase task (toy, mixing): the phase is labelled ``"main"``."""
        return cls(env, state, {"main": phase}, **options)

    @property
    def labels(self) -> tuple[Hashable, ...]:
        """Phase labels in order."""
        return tuple(self.phases)

    @property
    def environment(self) -> Any:
        """The env, built by the factory on first use."""
        env = self.__dict__.get("_env")
        if env is None:
            env = self.env() if callable(self.env) and not hasattr(self.env, "step") else self.env
            object.__setattr__(self, "_env", env)
        return env

    def phase(self, x: np.ndarray, info: dict) -> Hashable:
        """The label of the phase that step (x, info) is in."""
        if self.phase_of is None:
            return self.labels[0]
        label = self.phase_of(x, info)
        if label not in self.phases:
            raise ConfigError(f"phase_of returned {label!r}; phases: {list(self.phases)}")
        return label

    def observe(self, observation: Any, info: dict) -> tuple[np.ndarray, dict]:
        """(x, info with the task's step metrics) for one reading."""
        if self.step_metrics is not None:
            info = {**info, **self.step_metrics(info)}
        return np.asarray(self.state(observation, info), dtype=np.float64), info
