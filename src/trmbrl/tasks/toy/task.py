"""The toy task as a one-phase :class:`~trmbrl.learning.Task` (thesis §5.2 steps 1-5).

1. standard state: the env's [Θ, Θ̇]; 2-3. reformulated state: Eq. 3.8 (:class:`ArmState`);
4. objective: Eq. 3.9 circle tracking (:class:`CircleTracking`); 5. control space:
uncertainty-aware Eq. 3.5-3.7 (α_s = α_t = e⁶, β_s = 0.3, γ_t = 0.2, thesis §3.3.2) or the
box. The planner is ahead pMPC with M = 65 (n = 32), H = 3, n = 1 step ahead and the
gradient optimiser (20 iterations; ``benchmarks/bench_planning.py --only optimisers``
compares it with CEM).
"""

from __future__ import annotations

import dataclasses

from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, Phase, Task
from trmbrl.planning import Budget, CEMOptimizer, GradientOptimizer, space_from_name
from trmbrl.states.arm import ArmState
from trmbrl.tasks.toy.objective import CircleTracking

#: Algorithm 1 settings of the toy task (thesis §3.3.2: 12 trials x 100 steps, M = 65).
TOY_LOOP = LoopConfig(trials=12, max_steps=100, num_frequencies=32)
LOG_KEYS = ("tracking_error",)


def make_optimizer(optimizer: str = "gradient", iterations: int | None = None):
    """The pMPC optimiser by name: "gradient" (Adam, 20 it.) or "cem" (5 x 64 samples)."""
    if optimizer == "gradient":
        return GradientOptimizer(Budget(iterations=iterations or 20), learning_rate=0.1)
    if optimizer == "cem":
        return CEMOptimizer(Budget(iterations=iterations or 5), population=64, elites=8)
    raise ConfigError(f"unknown optimizer {optimizer!r}; valid: 'gradient', 'cem'")


def make_toy(
    *,
    optimizer: str = "gradient",
    iterations: int | None = None,
    space: str = "uncertainty",
    ln_alpha_s: float | None = 6.0,
    ln_alpha_t: float | None = 6.0,
    steps_ahead: int = 1,
    dt: float = 0.1,
    loop: LoopConfig = TOY_LOOP,
) -> Task:
    """Build the toy task.

    Args:
        optimizer: "gradient" (default) or "cem".
        iterations: optimiser iteration budget (default 20 gradient / 5 CEM iterations).
        space: "uncertainty" (Eq. 3.5-3.7), "fixed", "linear" or "box".
        ln_alpha_s, ln_alpha_t: ln α of Eq. 3.6 / 3.7 (None: α = 0).
        steps_ahead: n of the ahead pMPC.
        dt: control period, s (0.1; the real-time benchmark uses 0.025).
        loop: loop settings (``loop.max_steps`` is also the env's trial length).
    """
    from trmbrl.tasks.toy.env import ToyArmEnv

    u_max = 0.2 * dt / 0.1  # keep the thesis' 2 rad/s² acceleration limit at any dt
    objective = CircleTracking(dt=dt)
    state = ArmState(2)
    sp = space_from_name(
        space,
        u_max,
        ln_alpha_s=ln_alpha_s,
        ln_alpha_t=ln_alpha_t,
        position_indices=state.position_indices,
        velocity_indices=state.velocity_indices,
    )
    phase = Phase.create(
        objective, sp, horizon=3, steps_ahead=steps_ahead, optimizer=make_optimizer(optimizer, iterations)
    )

    def env():
        return ToyArmEnv(
            q0=objective.initial_joint_angles(),
            marker=objective.reference_np,
            dt=dt,
            u_max=u_max,
            max_steps=loop.max_steps,
        )

    return Task.single(env, state, phase, loop=loop, log_keys=LOG_KEYS, step_metrics=objective.step_metrics)


def with_seed(loop: LoopConfig, seed: int) -> LoopConfig:
    """``loop`` with the run's seed."""
    return dataclasses.replace(loop, seed=seed)
