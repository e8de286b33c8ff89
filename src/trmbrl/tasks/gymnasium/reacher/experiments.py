"""``reacher``: learn ``Reacher-v5`` from scratch (issue 17, thesis §5.2).

One random 50-step episode, then 50-step episodes of ahead pMPC on the LGM-FF arm model,
refit before every episode (Algorithm 1; ``--refit doubling`` searches only when the data
doubled, :mod:`.refit`) and updated online every 10 steps, to 1,500
interactions in all. Recorded per episode: the final fingertip-target distance (the env's),
success (< 1 cm at the end), the interactions before and after it, Gymnasium's return,
K_s and plan times; per step the distance, the torques and their bounds; arrays for
``trmbrl video``. The run's summary is the target's number: the success rate of the
episodes that start after 1,000 interactions (:func:`metrics.rate_after`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.lab.recorder import Recorder
from trmbrl.lab.registry import PlotSpec, register
from trmbrl.lab.stats import finite_mean
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.gymnasium.episodes import learn_recorded
from trmbrl.tasks.gymnasium.reacher import metrics
from trmbrl.tasks.gymnasium.reacher.refit import doubling_fit
from trmbrl.tasks.gymnasium.reacher.state import ReacherState
from trmbrl.tasks.gymnasium.reacher.task import CONTROL_WEIGHT, ENV_ID, REACHER_LOOP

DT = 0.02  # s, Reacher-v5's step (frame skip 2 of 0.01 s)


@dataclass(frozen=True)
class ReacherConfig:
    """Settings of the Reacher experiment."""

    loop: LoopConfig = REACHER_LOOP
    """Algorithm 1 settings: one random 50-step episode, then 29 episodes, online every
    10 steps (the run's seed wins)."""
    space: Literal["box", "uncertainty", "fixed", "linear"] = "box"
    """Control space: the box U = [-1, 1]² or uncertainty-aware (Eq. 3.5-3.7)."""
    horizon: int = 10
    """H of the pMPC, steps of 0.02 s."""
    iterations: int = 10
    """Gradient (Adam) iterations per plan."""
    ln_alpha_s: float | None = 6.0
    """ln α_s of Eq. 3.6 (thesis: 6)."""
    ln_alpha_t: float | None = 6.0
    """ln α_t of Eq. 3.7 (thesis: 6)."""
    control_weight: float = CONTROL_WEIGHT
    """w_u [m²] of the objective (1.4 mm² per full-torque step)."""
    refit: Literal["doubling", "every_trial"] = "every_trial"
    """Hyperparameter searches before every trial (Algorithm 1, the thesis' schedule), or
    only when the data doubled with exact posterior updates between (:mod:`.refit`; ~6×
    cheaper, but it kept a bad optimum for 16 episodes in seed 0)."""

    def __post_init__(self):
        if self.horizon < 1 or self.iterations < 1:
            raise ConfigError(f"horizon and iterations must be >= 1, got {self.horizon}, {self.iterations}")


def mujoco_model(config: ReacherConfig, seed: int = 0):
    """Reacher-v5's own MuJoCo model (for ``trmbrl video``)."""
    import gymnasium as gym

    env = gym.make(ENV_ID)
    model = env.unwrapped.model
    env.close()
    return model


def trial_record(log, trial: int, before: int, model_dt: float = DT):
    """(metrics, steps, arrays) of one trial; ``before`` = interactions before it."""
    distance = np.asarray(log.extras["distance"], dtype=np.float64)
    target = np.asarray(log.extras["target"], dtype=np.float64)
    k_s = np.asarray(log.k_s, dtype=np.float64)
    m = {
        "final_distance": float(distance[-1]),
        "success": metrics.reached(distance),
        "mean_distance": float(distance.mean()),
        "return": float(np.sum(log.rewards)),
        "exploration": bool(log.exploration),
        "interactions_before": int(before),
        "interactions": int(before + log.steps),
        "sample_time": float((before + log.steps) * model_dt),
        "k_s_mean": finite_mean(k_s),
        "plan_time_p50": float(np.median(log.plan_time)),
        "plan_time_p95": float(np.percentile(log.plan_time, 95)),
    }
    steps = {
        "t": np.arange(log.steps) * model_dt,
        "distance": distance,
        "u": np.asarray(log.controls),
        "lo": np.asarray(log.lo),
        "hi": np.asarray(log.hi),
        "k_s": k_s,
        "plan_time": np.asarray(log.plan_time),
    }
    states = np.asarray(log.states)
    arrays = {
        **log.as_dict(),
        "qpos": np.concatenate([ReacherState.angles(states), target], axis=1),
        "qvel": np.concatenate([states[:, 4:6], np.zeros((log.steps, 2))], axis=1),
        "dt": np.asarray(model_dt),
        "trial": np.asarray(trial),
    }
    return m, steps, arrays


@register(
    "reacher",
    ReacherConfig,
    env_id=ENV_ID,
    mujoco_model=mujoco_model,
    plot=PlotSpec(
        metrics=("final_distance", "success", "mean_distance", "k_s_mean"),
        time_column="sample_time",
        success_column="success",
        headline="success_rate_after_1000",
    ),
    wall_clock_keys=("plan_time*",),
    default_grid=("space=box",),
    default_seeds=10,
)
def run(config: ReacherConfig, seed: int, rec: Recorder) -> dict:
    """Learn to reach from scratch with the given seed, recording every episode."""
    from trmbrl.tasks.gymnasium.reacher.task import make_reacher

    loop = dataclasses.replace(config.loop, seed=seed)
    task = make_reacher(
        space=config.space,
        horizon=config.horizon,
        iterations=config.iterations,
        ln_alpha_s=config.ln_alpha_s,
        ln_alpha_t=config.ln_alpha_t,
        control_weight=config.control_weight,
        loop=loop,
    )
    fit = doubling_fit(loop) if config.refit == "doubling" else None
    trials = learn_recorded(task, loop, rec, trial_record, fit=fit)
    success = [t["success"] for t in trials]
    before = [t["interactions_before"] for t in trials]
    explore = [t["exploration"] for t in trials]
    rate, n = metrics.rate_after(success, before, explore)
    model_based = [s for s, e in zip(success, explore, strict=True) if not e]
    return {
        "success_rate_after_1000": rate,
        "episodes_after_1000": n,
        "success_rate_model_based": float(np.mean(model_based)) if model_based else float("nan"),
        "final_distance_last": trials[-1]["final_distance"],
        "interactions": trials[-1]["interactions"],
        "target_met": bool(n and rate >= metrics.TARGET_RATE),
    }
