"""``MountainCarContinuous-v0`` as a one-phase :class:`~trmbrl.learning.Task` (§5.2).

1-3. state: the env's own x = [position, velocity] (m-like units of the env; already the
standard state, with no wrap-around); 4. objective: the goal, E[(p - 0.45)²] under the
predicted belief (the generic :class:`~trmbrl.planning.QuadraticLoss`), whose expectation
adds the position variance; 5. control space: the box U = [-1, 1] or the uncertainty-aware
space (Σ_p = var(position), ṗ = velocity). The env is the unmodified
``gym.make("MountainCarContinuous-v0")`` behind an :class:`ActionRepeat` of 5 (the
peer's), so one control step is 5 interactions and a 999-step episode is 200 control
steps. Reaching the goal needs a swing to the left first: the horizon (H = 25 control
steps = 125 interactions) must see it, and the sampling CEM optimiser searches it.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from trmbrl.errors import ShapeError
from trmbrl.learning import LoopConfig, Phase, Task
from trmbrl.planning import Budget, CEMOptimizer, QuadraticLoss, space_from_name
from trmbrl.tasks.gymnasium.repeat import ActionRepeat

ENV_ID = "MountainCarContinuous-v0"
GOAL_POSITION = 0.45  # the env's goal
REPEAT = 5  # the peer's action repeat
MOUNTAIN_CAR_LOOP = LoopConfig(
    trials=3,
    max_steps=200,
    exploration_trials=1,
    exploration_steps=10,
    num_frequencies=32,
    delta_targets=True,
    fit_restarts=1,
    online_every=5,
)


def car_state(observation, info=None) -> np.ndarray:
    """x = [position, velocity] (the env's observation, checked)."""
    o = np.asarray(observation, dtype=np.float64)
    if o.shape != (2,):
        raise ShapeError(f"{ENV_ID} observations have shape (2,), got {o.shape}")
    return o


def goal_loss(velocity_weight: float = 0.0) -> QuadraticLoss:
    """E[(p - 0.45)²] (+ w E[v²]); no control term: the env's -0.1 u² is small."""
    return QuadraticLoss.create(np.diag([1.0, velocity_weight]), np.zeros((1, 1)), [GOAL_POSITION, 0.0])


def make_mountain_car(
    *,
    space: str = "box",
    horizon: int = 25,
    iterations: int = 5,
    population: int = 64,
    repeat: int = REPEAT,
    loop: LoopConfig = MOUNTAIN_CAR_LOOP,
) -> Task:
    """Build the MountainCar task (CEM optimiser: the swing-left plan is not a local step)."""
    sp = space_from_name(
        space, 1.0, ln_alpha_s=6.0, ln_alpha_t=6.0, position_indices=(0,), velocity_indices=(1,)
    )
    opt = CEMOptimizer(Budget(iterations=iterations), population=population, elites=8)
    phase = Phase.create(goal_loss(), sp, horizon=horizon, steps_ahead=1, optimizer=opt)

    def env():
        return ActionRepeat(gym.make(ENV_ID), repeat)

    return Task.single(env, car_state, phase, loop=loop, log_keys=("interactions",))
