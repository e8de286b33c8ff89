"""The biped as a two-phase :class:`~trmbrl.learning.Task` (thesis §4.2-4.3, Eq. 4.13).

* **State**: ``energy`` 9-dim (Eq. 4.41, ours), ``tde2`` 13-dim (Eq. 4.40, the default
  reading of TDE2), ``tde2-elastic`` 13-dim (line 1014's "only the spring's elastic
  energy": Eq. 4.39 with Θ_S replaced by E_S) or ``standard`` 16-dim (Eq. 4.39), from
  :mod:`trmbrl.tasks.biped.states`.
* **Phases** "DS" and "SS", from the env's force detector (DS→SS at ≤ 5 N, SS→DS at
  ≥ 20 N), each with its own LGM-FF (M = 65), loss, space, ahead pMPC (H = 3, n = 1) and
  PD holds (:mod:`.objective`, :mod:`.control`). At a role swap the training target is
  the env's reading in time t's roles (``info["previous_roles"]``).
* **Spaces**: ``energy`` = EnergyStateAware u*(ŝ_k) ± δ (δ = 1.2 rad/s) clipped to ±6,
  evaluated at every predicted state (Eq. 4.32-4.38); ``box`` = standard pMPC, ±6 rad/s
  (line 1045).
* **Planning budget**: simulated runs are not bound to the clock, so each state gets the
  iterations that fit in 25 ms at the thesis' per-iteration times (Table 4.3: 0.58 /
  0.83 / 0.99 ms → 43 / 30 / 25); ``wall_clock_s`` adds a real-time budget instead.
* **Trials** (§4.3.4): end at 20 m, P_z ≤ 0.35 m or Ṗ_x ≤ -0.75 m/s (the env), or by our
  stall rule: no phase change for ``stall_s`` (10 s), so standing still cannot spend the
  sample budget. Trial 1 explores without a model, uniformly in the method's own space
  (``explore_in="control_space"``: u* ± δ for ours, the box for standard pMPC).
* **Refits** (:class:`Refitter`): full evidence refits when a phase's data has grown by
  ``refit_growth`` (50 %) since the last one, exact posterior updates
  (``LGMFF.update``, fixed hyperparameters) otherwise.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, Phase, Task
from trmbrl.planning import Budget, GradientOptimizer
from trmbrl.planning.control_spaces import Box, EnergyStateAware
from trmbrl.tasks.biped import objective as ob
from trmbrl.tasks.biped.control import Holds, phase_action
from trmbrl.tasks.biped.gait import GaitParams
from trmbrl.tasks.biped.phases import DS, SS
from trmbrl.tasks.biped.speeds import SpeedSchedule, SpeedScheduleWrapper
from trmbrl.tasks.biped.states import EnergyState, StandardState, TDE2ElasticState, TDE2State

#: Algorithm 1 settings: trials until the sample budget; 60 s per trial at most; M = 65.
BIPED_LOOP = LoopConfig(trials=10_000, max_steps=2400, num_frequencies=32, explore_in="control_space")
#: Iterations that fit in 25 ms at Table 4.3's per-iteration times.
ITERATIONS = {"energy": 43, "tde2": 30, "tde2-elastic": 30, "standard": 25}
#: Target sample duration (§4.3.5) [s].
SAMPLE_BUDGET_S = 480.0
STATES = {
    "energy": EnergyState,
    "tde2": TDE2State,
    "tde2-elastic": TDE2ElasticState,
    "standard": StandardState,
}
LOG_KEYS = (
    "distance",
    "energy",
    "com_vel",
    "torso_pitch",
    "foot_force",
    "foot_clearance",
    "phase",
    "time",
    "qpos",
    "terrain_seed",
)
#: Logged in the alternating-speed mode (Fig. 4.13's speed against distance).
SPEED_LOG_KEYS = ("v_peak", "speed_segment", "target_energy")
LABELS = {DS: "DS", SS: "SS"}


class StallRule:
    """Ends a trial when the phase has not changed for ``seconds`` of simulated time."""

    def __init__(self, seconds: float = 10.0):
        if seconds <= 0:
            raise ConfigError(f"stall_s must be > 0, got {seconds!r}")
        self.seconds = seconds
        self._last = (None, 0.0, -1.0)  # (phase, time of the last change, last time seen)

    def __call__(self, x, info) -> bool:
        phase, changed, seen = self._last
        t = float(info["time"])
        if t < seen or phase != info["phase"]:  # a new trial, or a phase change
            changed = t
        self._last = (info["phase"], changed, t)
        return t - changed >= self.seconds


class Refitter:
    """``fit(X, Y, key)`` for :func:`~trmbrl.learning.learn`: full refits or updates.

    One instance serves both phases (their inputs differ in width, D+1 vs D+2), keeping a
    model per phase. A full evidence refit, warm-started from the phase's previous
    hyperparameters, runs when the phase's data has grown by ``growth`` since the last
    full fit; otherwise the new samples enter by ``LGMFF.update`` (exact, no search).
    """

    def __init__(self, config: LoopConfig, growth: float = 0.5):
        if growth < 0:
            raise ConfigError(f"refit_growth must be >= 0, got {growth!r}")
        self.config, self.growth = config, growth
        self._state: dict[int, tuple[Any, int, int]] = {}  # width -> (model, n_full, n)
        self.full_fits = 0

    def __call__(self, X, Y, key):
        from trmbrl.models import LGMFF, FitOptions

        width, n = X.shape[1], len(X)
        model, n_full, n_seen = self._state.get(width, (None, 0, 0))
        if model is None or n >= (1.0 + self.growth) * n_full:
            model = LGMFF.fit(
                X,
                Y,
                num_frequencies=self.config.num_frequencies,
                key=key,
                options=FitOptions(restarts=self.config.fit_restarts),
                init=model,
            )
            n_full = n
            self.full_fits += 1
        elif n > n_seen:
            model = model.update(X[n_seen:], Y[n_seen:])
        self._state[width] = (model, n_full, n)
        return model

    def checkpoint(self) -> tuple[dict, dict[str, Any]]:
        """The per-phase models and their sample counts (:mod:`trmbrl.learning.checkpoint`)."""
        counts = {str(w): [n_full, n] for w, (_, n_full, n) in self._state.items()}
        models = {str(w): m for w, (m, _, _) in self._state.items()}
        return {"full_fits": self.full_fits, "counts": counts}, models

    def restore(self, state: dict, models: dict[str, Any]) -> None:
        self.full_fits = int(state["full_fits"])
        self._state = {int(w): (models[w], int(a), int(b)) for w, (a, b) in state["counts"].items()}


def target_info(info_next: dict, info_t: dict) -> dict:
    """t+1's reading in the roles of time t (the env adds it at a swap)."""
    if info_next.get("support", info_t["support"]) != info_t["support"]:
        return info_next["previous_roles"]
    return info_next


def make_space(
    phase: int,
    state: str = "energy",
    space: str = "energy",
    delta: float = 1.2,
    limit: float = 6.0,
    gait: GaitParams = GaitParams(),
):
    """The control space of ``phase`` for ``state`` (module docstring); ``gait`` sets E*."""
    ob.check_state(state)
    dim = 1 if phase == DS else 2
    if space == "box":
        return Box.create(-limit, limit, dim)
    if space != "energy":
        raise ConfigError(f"unknown biped space {space!r}; valid: 'energy', 'box'")
    theo = ob.DSTheoretical(ob.EnergyView(state, gait)) if phase == DS else ob.SSTheoretical(gait)
    return EnergyStateAware.create(-limit, limit, delta=np.full(dim, delta), theoretical=theo)


def make_loss(phase: int, state: str = "energy", gait: GaitParams = GaitParams()):
    """ℓ_DS (Eq. 4.30) or ℓ_SS (Eq. 4.31) for ``state``, expected over the belief."""
    dim = ob.check_state(state)
    return ob.DSLoss(ob.EnergyView(state, gait)) if phase == DS else ob.SSLoss(gait, dim=dim)


def _speed_hooks(state: str, space: str, speeds: SpeedSchedule) -> dict:
    """``loss_of`` / ``space_of`` of the DS phase when v_p alternates: E* per reading
    (``info["v_peak"]`` from :class:`SpeedScheduleWrapper`). The loss takes E* as a traced
    leaf; the energy-aware space compiles once per speed."""
    if not speeds.alternates:
        return {}
    view = ob.EnergyView(state, speeds.gait(speeds.speed(0)))

    def loss_of(observation, info):
        return ob.DSLoss(view, np.float64(info["target_energy"]))

    hooks = {"loss_of": loss_of}
    if space == "energy":
        spaces = {v: make_space(DS, state, space, gait=speeds.gait(v)) for v in set(speeds.speeds)}
        hooks["space_of"] = lambda observation, info, trial_space: spaces[info["v_peak"]]
    return hooks


def make_biped(
    *,
    state: str = "energy",
    space: str = "energy",
    iterations: int | None = None,
    wall_clock_s: float | None = None,
    holds: Holds = Holds(),
    reset_noise: float = 0.01,
    start: str = "rest",
    stall_s: float = 10.0,
    steps_ahead: int = 1,
    learning_rate: float = 0.1,
    loop: LoopConfig = BIPED_LOOP,
    speeds: SpeedSchedule = SpeedSchedule(),
    env_options: dict | None = None,
) -> Task:
    """Build the biped task.

    Args:
        state: "energy" (9), "tde2" (13), "tde2-elastic" (13) or "standard" (16).
        space: "energy" (ours) or "box" (standard pMPC).
        iterations: gradient iterations per plan; None uses :data:`ITERATIONS`.
        wall_clock_s: also stop each plan after this many seconds (real-time use).
        holds: PD holds of the joints pMPC does not drive.
        reset_noise: half-width of the uniform actuator-angle perturbation at reset [rad].
        start: "rest" or "moving" (``SpringBipedConfig.start``).
        stall_s: stall rule [s].
        steps_ahead: n of the ahead pMPC (thesis: 1).
        learning_rate: Adam step of the gradient optimiser (normalised units).
        loop: loop settings.
        speeds: the peak CoM speed v_p, fixed or alternating (Fig. 4.13, :mod:`.speeds`);
            it sets E* (Eq. 4.28) of the DS loss, of u* and of a moving start.
        env_options: further :class:`SpringBipedConfig` fields, e.g. ``terrain``,
            ``new_terrain_each_reset`` and ``goal_distance`` (Fig. 4.12).
    """
    from trmbrl.tasks.biped.env import SpringBipedEnv

    ob.check_state(state)
    n_iter = iterations or ITERATIONS[state]
    budget = Budget(iterations=n_iter, time_s=wall_clock_s)
    gait = speeds.gait(speeds.speed(0))
    phases = {}
    for phase in (DS, SS):

        def act(u, observation, info, _phase=phase):
            return phase_action(u, info, _phase, holds)

        phases[LABELS[phase]] = Phase.create(
            make_loss(phase, state, gait),
            make_space(phase, state, space, gait=gait),
            horizon=3,
            steps_ahead=steps_ahead,
            act=act,
            optimizer=GradientOptimizer(budget, learning_rate=learning_rate),
            **(_speed_hooks(state, space, speeds) if phase == DS else {}),
        )
    options = dict(env_options or {})
    if speeds != SpeedSchedule():
        options["gait"] = dataclasses.asdict(gait)

    def env():
        biped = SpringBipedEnv(
            reset_noise=reset_noise, start=start, max_episode_time=loop.max_steps * 0.025 + 1.0, **options
        )
        return SpeedScheduleWrapper(biped, speeds) if speeds.alternates else biped

    return Task(
        env,
        STATES[state](),
        phases,
        phase_of=lambda x, info: LABELS[info["phase"]],
        loop=loop,
        log_keys=LOG_KEYS + (SPEED_LOG_KEYS if speeds.alternates else ()),
        terminate=StallRule(stall_s),
        target_info=target_info,
    )


def with_seed(loop: LoopConfig, seed: int) -> LoopConfig:
    """``loop`` with the run's seed."""
    return dataclasses.replace(loop, seed=seed)


__all__ = [
    "BIPED_LOOP",
    "ITERATIONS",
    "LOG_KEYS",
    "Refitter",
    "SAMPLE_BUDGET_S",
    "StallRule",
    "make_biped",
    "make_loss",
    "make_space",
    "target_info",
    "with_seed",
]
