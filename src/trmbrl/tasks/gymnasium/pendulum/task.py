"""``Pendulum-v1`` as a one-phase :class:`~trmbrl.learning.Task` (thesis §5.2 steps 1-5).

1. standard state: Gymnasium's o = [cos θ, sin θ, θ̇]; 2-3. reformulated state
   x = [sin θ, cos θ, θ̇] (:class:`PendulumState`); 4. objective: the upright pose
   (:func:`upright_loss`); 5. control space: the box U = [-2, 2] N·m of the env, or the
   uncertainty-aware space of Eq. 3.5-3.7 on U (Σ_p = the variances of sin θ and cos θ,
   ṗ = θ̇; thesis defaults ln α_s = ln α_t = 6, β_s = 0.3, γ_t = 0.2).

The env is the unmodified ``gym.make("Pendulum-v1")`` (dt = 0.05 s, 200-step episodes).
The planner is ahead pMPC (n = 1) with the gradient optimiser; its horizon H must see a
swing's worth of the future (default 15 steps = 0.75 s; 10 warm-started Adam
iterations per step). The model learns
Δx = x_{t+1} - x_t (``delta_targets``): with dt = 0.05 s the state changes little per step.
"""

from __future__ import annotations

import gymnasium as gym

from trmbrl.learning import LoopConfig, Phase, Task
from trmbrl.planning import Budget, GradientOptimizer, space_from_name
from trmbrl.tasks.gymnasium.pendulum.objective import upright_loss
from trmbrl.tasks.gymnasium.pendulum.state import PendulumState

ENV_ID = "Pendulum-v1"
MAX_TORQUE = 2.0  # N·m, Pendulum-v1's action bound
EPISODE_STEPS = 200

#: Algorithm 1 settings: a 30-step random first trial (1.5 s), then full 200-step episodes
#: with the model updated online every 10 steps (beyond the thesis; ``online_every=0``
#: gives the thesis' between-trial refits only).
PENDULUM_LOOP = LoopConfig(
    trials=3,
    max_steps=EPISODE_STEPS,
    exploration_trials=1,
    exploration_steps=30,
    num_frequencies=32,
    delta_targets=True,
    fit_restarts=1,
    online_every=10,
)


def make_pendulum(
    *,
    space: str = "box",
    horizon: int = 15,
    iterations: int = 10,
    ln_alpha_s: float | None = 6.0,
    ln_alpha_t: float | None = 6.0,
    velocity_weight: float = 0.01,
    loop: LoopConfig = PENDULUM_LOOP,
    render_mode: str | None = None,
) -> Task:
    """Build the Pendulum task.

    Args:
        space: "box" (U itself) or "uncertainty" (Eq. 3.5-3.7); "fixed"/"linear" also work.
        horizon: H, pMPC steps (0.05 s each).
        iterations: gradient (Adam) iterations per plan, warm-started from the last plan.
        ln_alpha_s, ln_alpha_t: ln α of Eq. 3.6 / 3.7 (uncertainty-aware space).
        velocity_weight: w_θ̇ of the objective.
        loop: loop settings.
        render_mode: passed to ``gym.make``.
    """
    state = PendulumState()
    loss = upright_loss(velocity_weight=velocity_weight)
    sp = space_from_name(
        space,
        MAX_TORQUE,
        ln_alpha_s=ln_alpha_s,
        ln_alpha_t=ln_alpha_t,
        position_indices=state.position_indices,
        velocity_indices=state.velocity_indices,
    )
    optimizer = GradientOptimizer(Budget(iterations=iterations), learning_rate=0.1)
    phase = Phase.create(loss, sp, horizon=horizon, steps_ahead=1, optimizer=optimizer)
    return Task.single(lambda: gym.make(ENV_ID, render_mode=render_mode), state, phase, loop=loop)
