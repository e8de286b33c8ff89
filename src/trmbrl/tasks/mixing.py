"""The contact-safe mixing task assembled from public pieces (thesis §3.3, §5.2 steps 1-5).

1. standard state: the env's [Θ, Θ̇]; 2-3. reformulated state: Eq. 3.8 (:class:`ArmState`,
Θ̂ by Eq. 3.10); 4. objective: Eq. 3.9 circle tracking (:class:`CircleTracking`, a 0.1 m
circle with a 5 s period centred on the bowl); 5. control space, one of the thesis'
three (§3.3.3):

- ``"fixed"``: the standard contact-unsafe MBRL, α_s = α_t = 0 (Eq. 3.6-3.7 give K_s = 1,
  K_t = 0, i.e. U itself);
- ``"linear"``: linear changing, ‖Σ_p‖₂ replaced by 1/N (N = collected samples);
- ``"uncertainty"``: ours, Eq. 3.5-3.7 on the position variance.

Parameters are the thesis': M = 65 (n = 32 frequencies), H = 3, u ∈ [-0.2, 0.2] rad/s
per 0.1 s step, β_s = 0.3, γ_t = 0.2, k_p = 1, 12 trials x 100 steps. ``ln_alpha_s`` /
``ln_alpha_t`` = None stands for α = 0 (that mechanism disabled), as the thesis' "α = 0".
The planner is the toy task's: ahead pMPC (n = 1) with the gradient optimiser.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from trmbrl.envs.mixing import MixingEnv
from trmbrl.errors import ConfigError
from trmbrl.learning.loop import LoopConfig
from trmbrl.planning import PMPC, AheadPMPC, Budget, GradientOptimizer, UncertaintyAware
from trmbrl.planning.control_spaces import LinearChanging
from trmbrl.states.arm import ArmState

U_MAX = 0.2
BETA_S = 0.3
GAMMA_T = 0.2
INFO_KEYS = ("tracking_error", "stick_force_max", "stick_tip_speed_max", "stick_tip",
             "particles_in_bowl")


@dataclasses.dataclass(frozen=True)
class MixingTask:
    """Everything ``trmbrl.learning.learn`` needs for the mixing task."""

    env: MixingEnv
    state: ArmState
    objective: Any
    space: Any
    planner: AheadPMPC
    config: LoopConfig


def _alpha(ln_alpha: float | None) -> float:
    return 0.0 if ln_alpha is None else math.exp(ln_alpha)


def make_space(space: str, ln_alpha_s: float | None, ln_alpha_t: float | None,
               state: ArmState = ArmState(2)):
    """The control space of §3.3.3 (see the module docstring)."""
    if space == "fixed":
        return UncertaintyAware.create(-U_MAX, U_MAX, alpha_s=0.0, alpha_t=0.0, beta_s=BETA_S,
                                       gamma_t=GAMMA_T, position_indices=state.position_indices,
                                       velocity_indices=state.velocity_indices)
    if space == "uncertainty":
        return UncertaintyAware.create(-U_MAX, U_MAX, alpha_s=_alpha(ln_alpha_s),
                                       alpha_t=_alpha(ln_alpha_t), beta_s=BETA_S,
                                       gamma_t=GAMMA_T, position_indices=state.position_indices,
                                       velocity_indices=state.velocity_indices)
    if space == "linear":
        return LinearChanging.create(-U_MAX, U_MAX, alpha_s=_alpha(ln_alpha_s),
                                     alpha_t=_alpha(ln_alpha_t), beta_s=BETA_S, gamma_t=GAMMA_T,
                                     velocity_indices=state.velocity_indices)
    raise ConfigError(f"unknown space {space!r}; valid: 'fixed', 'linear', 'uncertainty'")


def make_mixing(*, space: str = "uncertainty", ln_alpha_s: float | None = 6.0,
                ln_alpha_t: float | None = 6.0, trials: int = 12, max_steps: int = 100,
                seed: int = 0, iterations: int = 20, num_particles: int = 900,
                particle_diameter: float = 0.03, record_qpos: bool = False) -> MixingTask:
    """Build the mixing task (defaults: thesis §3.3.2-3.3.3).

    Args:
        space: "fixed", "linear" or "uncertainty".
        ln_alpha_s, ln_alpha_t: ln α of Eq. 3.6 / 3.7; None disables that mechanism.
        trials: learning trials (the first is random exploration).
        max_steps: steps per trial.
        seed: seed of the loop.
        iterations: gradient-optimiser iterations per plan.
        num_particles, particle_diameter: particle options of the env.
        record_qpos: log the full MuJoCo state each step (for videos; large with 900).
    """
    env = MixingEnv(max_steps=max_steps, u_max=U_MAX, num_particles=num_particles,
                    particle_diameter=particle_diameter, info_qpos=record_qpos)
    state = ArmState(2)
    sp = make_space(space, ln_alpha_s, ln_alpha_t, state)
    opt = GradientOptimizer(Budget(iterations=iterations), learning_rate=0.1)
    planner = AheadPMPC(PMPC(env.task, horizon=3, control_dim=2, optimizer=opt), 1)
    config = LoopConfig(trials=trials, max_steps=max_steps, num_frequencies=32, seed=seed,
                        info_keys=INFO_KEYS + (("qpos",) if record_qpos else ()))
    return MixingTask(env, state, env.task, sp, planner, config)
