"""The toy task assembled from public pieces (thesis §5.2 steps 1-5 on the 2-DoF arm).

1. standard state: the env's [Θ, Θ̇]; 2-3. reformulated state: Eq. 3.8 (:class:`ArmState`);
4. objective: Eq. 3.9 circle tracking (:class:`CircleTracking`); 5. control space:
uncertainty-aware Eq. 3.5-3.7 (α_s = α_t = e⁶, β_s = 0.3, γ_t = 0.2, thesis §3.3.2) or the
box. The planner is ahead pMPC with M = 65 (n = 32), H = 3, n = 1 step ahead.

Default optimiser: gradient-based (Adam, 20 iterations, warm-started). Measured by
``benchmarks/bench_planning.py --only optimisers`` on a learnt toy model (cold starts, same
40 states, shared 2-core CPU): gradient 20 it reaches a mean 3-step loss of 1.43 mm in
14.6 ms (p50); CEM needs 5 x 64 samples (1.24 mm) at 220 ms or 10 x 64 (0.77 mm) at 379 ms,
15-25x the time, because with per-output features each batched prediction is expensive.
In closed loop, warm-started, the gradient default already tracks to 0.2-1 mm mean error
(5/5 seeds below 2 cm at trial 2), so CEM's lower cold-start loss buys nothing here.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from trmbrl.envs.toy import ToyArmEnv
from trmbrl.errors import ConfigError
from trmbrl.learning.loop import LoopConfig
from trmbrl.planning import (
    PMPC, AheadPMPC, Box, Budget, CEMOptimizer, GradientOptimizer, UncertaintyAware,
)
from trmbrl.states.arm import ArmState
from trmbrl.tasks.circle_tracking import CircleTracking


@dataclasses.dataclass(frozen=True)
class ToyTask:
    """Everything ``trmbrl.learning.learn`` needs for the toy task."""

    env: ToyArmEnv
    state: ArmState
    objective: CircleTracking
    space: Any
    planner: AheadPMPC
    config: LoopConfig


def make_toy(*, optimizer: str = "gradient", iterations: int | None = None,
             space: str = "uncertainty", log_alpha: float = 6.0, trials: int = 12,
             seed: int = 0, steps_ahead: int = 1, shared_features: bool = False,
             dt: float = 0.1, max_steps: int = 100) -> ToyTask:
    """Build the toy task.

    Args:
        optimizer: "gradient" (default) or "cem".
        iterations: optimiser iteration budget (default 20 gradient / 5 CEM iterations).
        space: "uncertainty" (Eq. 3.5-3.7) or "box".
        log_alpha: ln α_s = ln α_t of the uncertainty-aware space.
        trials: learning trials.
        seed: seed of the loop.
        steps_ahead: n of the ahead pMPC.
        shared_features: LGM-FF feature sharing across outputs.
        dt: control period, s (0.1; the real-time benchmark uses 0.025).
        max_steps: steps per trial.
    """
    u_max = 0.2 * dt / 0.1  # keep the thesis' 2 rad/s² acceleration limit at any dt
    env = ToyArmEnv(task=CircleTracking(dt=dt), dt=dt, u_max=u_max, max_steps=max_steps)
    state = ArmState(2)
    if space == "uncertainty":
        alpha = math.exp(log_alpha)
        sp = UncertaintyAware.create(-u_max, u_max, alpha_s=alpha, alpha_t=alpha, beta_s=0.3,
                                     gamma_t=0.2, position_indices=state.position_indices,
                                     velocity_indices=state.velocity_indices)
    elif space == "box":
        sp = Box.create(-u_max, u_max, 2)
    else:
        raise ConfigError(f"unknown space {space!r}; valid: 'uncertainty', 'box'")
    if optimizer == "gradient":
        opt = GradientOptimizer(Budget(iterations=iterations or 20), learning_rate=0.1)
    elif optimizer == "cem":
        opt = CEMOptimizer(Budget(iterations=iterations or 5), population=64, elites=8)
    else:
        raise ConfigError(f"unknown optimizer {optimizer!r}; valid: 'gradient', 'cem'")
    planner = AheadPMPC(PMPC(env.task, horizon=3, control_dim=2, optimizer=opt), steps_ahead)
    config = LoopConfig(trials=trials, max_steps=max_steps, num_frequencies=32, seed=seed,
                        shared_features=shared_features, info_keys=("tracking_error",))
    return ToyTask(env, state, env.task, sp, planner, config)
