"""``Reacher-v5`` as a one-phase :class:`~trmbrl.learning.Task` (thesis §5.2 steps 1-5).

1. standard state: Gymnasium's observation (10,); 2-3. reformulated state: the arm only,
   x = [sin q, cos q, q̇] (:class:`ReacherState`); the target, drawn per episode, is read
   by the objective, not modelled; 4. objective: the exact expected squared fingertip-target
   distance under the predicted belief plus w_u‖u‖² (:class:`FingertipDistance`), the
   target set from each observation by ``Phase.loss_of`` (a traced planner argument: a new
   target never recompiles); 5. control space: the box U = [-1, 1]² of the env, or the
   uncertainty-aware space of Eq. 3.5-3.7 on U (Σ_p = the sin/cos variances, ṗ = q̇).

The env is the unmodified ``gym.make("Reacher-v5")`` (dt = 0.02 s, 50-step episodes);
:class:`TargetInInfo` only copies the target and the fingertip distance into ``info`` so
that they are logged. Planner: ahead pMPC (n = 1), gradient optimiser. H = 10 steps
(0.2 s): full torque turns a joint 1 rad in 5 steps (to 19 rad/s), so a reach of up to
π rad and its braking fit in the horizon. The model learns Δx (``delta_targets``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from trmbrl.learning import LoopConfig, Phase, Task
from trmbrl.planning import Budget, GradientOptimizer, space_from_name
from trmbrl.tasks.gymnasium.reacher.objective import ArmGeometry, FingertipDistance
from trmbrl.tasks.gymnasium.reacher.state import ReacherState

ENV_ID = "Reacher-v5"
MAX_TORQUE = 1.0  # Reacher-v5's action bound per joint
EPISODE_STEPS = 50
#: w_u [m²]: a full-torque step (‖u‖² = 2) costs as much as being 1.4 mm off, far inside
#: the 1 cm success radius: it only removes torque that buys no distance.
CONTROL_WEIGHT = 1e-6

#: Algorithm 1 settings: one random 50-step episode, then 50-step episodes (29 of them:
#: 1,500 interactions in all), the model updated online every 10 steps (beyond the
#: thesis; ``online_every=0`` gives the thesis' between-trial refits only).
REACHER_LOOP = LoopConfig(
    trials=30,
    max_steps=EPISODE_STEPS,
    exploration_trials=1,
    exploration_steps=EPISODE_STEPS,
    num_frequencies=32,
    delta_targets=True,
    fit_restarts=1,
    online_every=10,
)


class TargetInInfo(gym.Wrapper):
    """Copies the target (x, y) and the env's fingertip-target distance into ``info``.

    The env is unchanged: ``info["target"]`` is the observation's target entries and
    ``info["distance"]`` the norm of its fingertip - target entries [m].
    """

    def _with(self, obs, info):
        o = np.asarray(obs, dtype=np.float64)
        return {**info, "target": ReacherState.target(o), "distance": float(np.linalg.norm(o[8:10]))}

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._with(obs, info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._with(obs, info)


def geometry() -> ArmGeometry:
    """The arm geometry read from the env's own MuJoCo model."""
    env = gym.make(ENV_ID)
    try:
        return ArmGeometry.from_model(env.unwrapped.model)
    finally:
        env.close()


def make_reacher(
    *,
    space: str = "box",
    horizon: int = 10,
    iterations: int = 10,
    ln_alpha_s: float | None = 6.0,
    ln_alpha_t: float | None = 6.0,
    control_weight: float = CONTROL_WEIGHT,
    loop: LoopConfig = REACHER_LOOP,
    render_mode: str | None = None,
) -> Task:
    """Build the Reacher task.

    Args:
        space: "box" (U itself) or "uncertainty" (Eq. 3.5-3.7); "fixed"/"linear" also work.
        horizon: H, pMPC steps (0.02 s each).
        iterations: gradient (Adam) iterations per plan, warm-started from the last plan.
        ln_alpha_s, ln_alpha_t: ln α of Eq. 3.6 / 3.7 (uncertainty-aware space).
        control_weight: w_u of the objective [m²].
        loop: loop settings.
        render_mode: passed to ``gym.make``.
    """
    state, geom = ReacherState(), geometry()
    loss = FingertipDistance.create(geom, control_weight)
    sp = space_from_name(
        space,
        MAX_TORQUE,
        ln_alpha_s=ln_alpha_s,
        ln_alpha_t=ln_alpha_t,
        position_indices=state.position_indices,
        velocity_indices=state.velocity_indices,
    )

    def episode_loss(observation, info):
        return loss.at(ReacherState.target(observation) + geom.target_offset)

    optimizer = GradientOptimizer(Budget(iterations=iterations), learning_rate=0.1)
    phase = Phase.create(loss, sp, horizon=horizon, steps_ahead=1, optimizer=optimizer, loss_of=episode_loss)

    def env():
        return TargetInInfo(gym.make(ENV_ID, render_mode=render_mode))

    return Task.single(env, state, phase, loop=loop, log_keys=("target", "distance"))
