"""``pendulum``: learn the ``Pendulum-v1`` swing-up from scratch (issue 17, thesis §5.2).

A random first trial of 30 steps (1.5 s), then full 200-step episodes (at most 2) of ahead pMPC on the
LGM-FF model, refit between trials and (by default) updated online every 10 steps. The run
stops at the first episode that succeeds (|θ| < 0.2 rad over its last 50 steps). Recorded
per trial: Gymnasium's return and mean cost, success, the interactions before the trial
and the interaction at which the pendulum entered the upright band for good, K_s and plan
times; per step θ, the torque and its bounds; arrays for ``trmbrl video``.

The peer (a public GP-pMPC implementation) reports controlling Pendulum in fewer than 100
interactions: :data:`PEER_INTERACTIONS`.
"""

from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass
from typing import Literal

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.lab.recorder import Recorder
from trmbrl.lab.registry import PlotSpec, register
from trmbrl.lab.stats import finite_mean
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.gymnasium.episodes import first_success_of, learn_recorded
from trmbrl.tasks.gymnasium.pendulum import metrics
from trmbrl.tasks.gymnasium.pendulum.state import PendulumState
from trmbrl.tasks.gymnasium.pendulum.task import PENDULUM_LOOP

ASSET = pathlib.Path(__file__).with_name("pendulum.xml")
DT = 0.05  # s, Pendulum-v1's step
#: "controls Pendulum in less than hundred interactions" (the peer's README).
PEER_INTERACTIONS = 100


@dataclass(frozen=True)
class PendulumConfig:
    """Settings of the Pendulum experiment."""

    loop: LoopConfig = PENDULUM_LOOP
    """Algorithm 1 settings: 30 random steps, then 200-step episodes, online every 10 steps
    (the run's seed wins)."""
    space: Literal["box", "uncertainty", "fixed", "linear"] = "box"
    """Control space: the box U = [-2, 2] N·m or uncertainty-aware (Eq. 3.5-3.7)."""
    horizon: int = 15
    """H of the pMPC, steps of 0.05 s."""
    iterations: int = 10
    """Gradient (Adam) iterations per plan."""
    ln_alpha_s: float | None = 6.0
    """ln α_s of Eq. 3.6 (thesis: 6)."""
    ln_alpha_t: float | None = 6.0
    """ln α_t of Eq. 3.7 (thesis: 6)."""
    velocity_weight: float = 0.01
    """w_θ̇ of the upright objective (a tenth of Gymnasium's ratio: a fast swing through the
    bottom is cheap within the short horizon)."""
    stop_on_success: bool = True
    """End the run at its first successful episode."""

    def __post_init__(self):
        if self.horizon < 1 or self.iterations < 1:
            raise ConfigError(f"horizon and iterations must be >= 1, got {self.horizon}, {self.iterations}")


def mujoco_model(config: PendulumConfig, seed: int = 0):
    """The rendering model of the pendulum (for ``trmbrl video``)."""
    import mujoco

    return mujoco.MjModel.from_xml_path(str(ASSET))


def trial_record(log, trial: int, before: int, model_dt: float = DT):
    """(metrics, steps, arrays) of one trial; ``before`` = interactions before it."""
    theta_next = PendulumState.angle(log.next_states)
    cost = -np.asarray(log.rewards, dtype=np.float64)
    success = metrics.upright(theta_next)
    settle = metrics.settle_step(theta_next)
    k_s = np.asarray(log.k_s, dtype=np.float64)
    m = {
        "return": float(-cost.sum()),
        "cost": float(cost.mean()),
        "success": bool(success),
        "exploration": bool(log.exploration),
        "interactions_before": int(before),
        "interactions": int(before + log.steps),
        "sample_time": float((before + log.steps) * model_dt),
        "settle_at": float(before + settle) if success else float("nan"),
        "final_abs_theta": float(np.abs(theta_next[-1])),
        "k_s_mean": finite_mean(k_s),
        "plan_time_p50": float(np.median(log.plan_time)),
        "plan_time_p95": float(np.percentile(log.plan_time, 95)),
    }
    steps = {
        "t": np.arange(log.steps) * model_dt,
        "theta": theta_next,
        "cost": cost,
        "u": np.asarray(log.controls),
        "lo": np.asarray(log.lo),
        "hi": np.asarray(log.hi),
        "k_s": k_s,
        "plan_time": np.asarray(log.plan_time),
    }
    theta = PendulumState.angle(log.states)
    arrays = {
        **log.as_dict(),
        "qpos": theta[:, None],
        "qvel": np.asarray(log.states)[:, 2:3],
        "dt": np.asarray(model_dt),
        "trial": np.asarray(trial),
    }
    return m, steps, arrays


@register(
    "pendulum",
    PendulumConfig,
    env_id="Pendulum-v1",
    mujoco_model=mujoco_model,
    plot=PlotSpec(
        metrics=("cost", "return", "final_abs_theta", "k_s_mean"),
        time_column="sample_time",
        success_column="success",
        headline="settle_at",
    ),
    wall_clock_keys=("plan_time*",),
    default_grid=("space=box,uncertainty",),
    default_seeds=10,
)
def run(config: PendulumConfig, seed: int, rec: Recorder) -> dict:
    """Learn the swing-up from scratch with the given seed, recording every trial."""
    from trmbrl.tasks.gymnasium.pendulum.task import make_pendulum

    loop = dataclasses.replace(config.loop, seed=seed)
    task = make_pendulum(
        space=config.space,
        horizon=config.horizon,
        iterations=config.iterations,
        ln_alpha_s=config.ln_alpha_s,
        ln_alpha_t=config.ln_alpha_t,
        velocity_weight=config.velocity_weight,
        loop=loop,
    )
    trials = learn_recorded(task, loop, rec, trial_record, stop_on_success=config.stop_on_success)
    k, at = first_success_of(trials, "settle_at")
    return {
        "solved": k is not None,
        "success_trial": -1 if k is None else k,
        "settle_at": at,
        "interactions": trials[-1]["interactions"],
        "within_peer": bool(k is not None and at <= PEER_INTERACTIONS),
    }
