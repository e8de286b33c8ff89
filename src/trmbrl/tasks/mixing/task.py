"""The contact-safe mixing task as a one-phase :class:`~trmbrl.learning.Task` (thesis §3.3).

1. standard state: the env's [Θ, Θ̇]; 2-3. reformulated state: Eq. 3.8 (:class:`ArmState`,
Θ̂ by Eq. 3.10); 4. objective: Eq. 3.9 circle tracking (:class:`CircleTracking`, a 0.1 m
circle with a 5 s period centred on the bowl); 5. control space, one of the thesis'
three (§3.3.3, :func:`~trmbrl.planning.space_from_name`):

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

from trmbrl.learning import LoopConfig, Phase, Task
from trmbrl.planning import space_from_name
from trmbrl.states.arm import ArmState
from trmbrl.tasks.toy.objective import Circle, CircleTracking
from trmbrl.tasks.toy.task import make_optimizer

U_MAX = 0.2
BETA_S = 0.3
GAMMA_T = 0.2
#: Algorithm 1 settings of the mixing task (thesis §3.3.3: 12 trials x 100 steps, M = 65).
MIXING_LOOP = LoopConfig(trials=12, max_steps=100, num_frequencies=32)
LOG_KEYS = ("tracking_error", "stick_force_max", "stick_tip_speed_max", "stick_tip", "particles_in_bowl")


def make_space(space: str, ln_alpha_s: float | None, ln_alpha_t: float | None, state: ArmState = ArmState(2)):
    """The control space of §3.3.3 (see the module docstring)."""
    return space_from_name(
        space,
        U_MAX,
        ln_alpha_s=ln_alpha_s,
        ln_alpha_t=ln_alpha_t,
        beta_s=BETA_S,
        gamma_t=GAMMA_T,
        position_indices=state.position_indices,
        velocity_indices=state.velocity_indices,
    )


def make_mixing(
    *,
    space: str = "uncertainty",
    ln_alpha_s: float | None = 6.0,
    ln_alpha_t: float | None = 6.0,
    iterations: int = 20,
    num_particles: int = 900,
    particle_diameter: float | None = None,
    scene: str = "cylinder",
    particle_reset: str = "same",
    record_qpos: bool = False,
    loop: LoopConfig = MIXING_LOOP,
) -> Task:
    """Build the mixing task (defaults: thesis §3.3.2-3.3.3).

    Args:
        space: "fixed", "linear" or "uncertainty".
        ln_alpha_s, ln_alpha_t: ln α of Eq. 3.6 / 3.7; None disables that mechanism.
        iterations: gradient-optimiser iterations per plan.
        num_particles, particle_diameter: particle options of the env (diameter None: the
            scene's, 0.03 m in the cylinder, 0.015 m in the bowl).
        scene: a named scene of :data:`~trmbrl.tasks.mixing.scene.SCENES`.
        particle_reset: "same" pile every trial or settled "per_trial" (MixingEnv).
        record_qpos: log the full MuJoCo state each step (for videos; large with 900).
        loop: loop settings (``loop.max_steps`` is also the env's trial length).
    """
    from trmbrl.tasks.mixing.env import MixingEnv
    from trmbrl.tasks.mixing.scene import scene_config

    config = scene_config(scene, particle_diameter, num_particles=num_particles)
    center = config.bowl_center
    objective = CircleTracking(circle=Circle(center=center), dt=0.1)
    state = ArmState(2)
    phase = Phase.create(
        objective,
        make_space(space, ln_alpha_s, ln_alpha_t, state),
        horizon=3,
        steps_ahead=1,
        optimizer=make_optimizer("gradient", iterations),
    )

    def env():
        return MixingEnv(
            q0=objective.initial_joint_angles(),
            marker=objective.reference_np,
            max_steps=loop.max_steps,
            u_max=U_MAX,
            config=config,
            particle_reset=particle_reset,
            info_qpos=record_qpos,
        )

    keys = LOG_KEYS + (("qpos",) if record_qpos else ())
    return Task.single(env, state, phase, loop=loop, log_keys=keys, step_metrics=objective.step_metrics)
