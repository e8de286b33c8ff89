"""``mountain_car``: learn ``MountainCarContinuous-v0`` from scratch (issue 17, thesis §5.2).

A random first trial of 10 control steps (50 interactions at the action repeat of 5), then
200-step episodes (999 interactions) of ahead pMPC on the LGM-FF model, refit between
trials and updated online every 5 control steps. The run stops at the first episode that
reaches the goal (position ≥ 0.45, the env's own termination). Recorded per trial: the
Gymnasium return, whether and at which interaction the goal was reached, the interactions
before the trial, the highest position, K_s and plan times; per step the position,
velocity, force and bounds; arrays for ``trmbrl video`` (the rendering-only scene of
:mod:`.scene`).

The peer (a public GP-pMPC implementation) solves this env with an action repeat of 5;
issue 17's target is the goal in the first model-based episode within
:data:`TARGET_INTERACTIONS` interactions, random ones included.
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
from trmbrl.tasks.gymnasium.episodes import first_success_of, learn_recorded
from trmbrl.tasks.gymnasium.mountain_car import scene
from trmbrl.tasks.gymnasium.mountain_car.task import GOAL_POSITION, MOUNTAIN_CAR_LOOP, REPEAT

#: issue 17: the goal in the first model-based episode, within this many interactions.
TARGET_INTERACTIONS = 300
#: s of video per control step: Gymnasium shows this env at 30 env steps a second.
DISPLAY_DT = REPEAT / 30.0


@dataclass(frozen=True)
class MountainCarConfig:
    """Settings of the MountainCar experiment."""

    loop: LoopConfig = MOUNTAIN_CAR_LOOP
    """Algorithm 1 settings: 10 random control steps, then 200-step episodes, online every
    5 steps (the run's seed wins)."""
    space: Literal["box", "uncertainty", "fixed", "linear"] = "box"
    """Control space: the box U = [-1, 1] or uncertainty-aware (Eq. 3.5-3.7)."""
    horizon: int = 25
    """H of the pMPC in control steps (5 interactions each)."""
    iterations: int = 5
    """CEM iterations per plan."""
    population: int = 64
    """CEM samples per iteration."""
    stop_on_success: bool = True
    """End the run at its first episode that reaches the goal."""

    def __post_init__(self):
        if min(self.horizon, self.iterations) < 1 or self.population < 2:
            raise ConfigError(
                f"horizon and iterations must be >= 1 and population >= 2, got "
                f"{self.horizon}, {self.iterations}, {self.population}"
            )


def mujoco_model(config: MountainCarConfig, seed: int = 0):
    """The rendering-only scene of the hill and car (for ``trmbrl video``)."""
    return scene.mujoco_model()


def trial_record(log, trial: int, before: int):
    """(metrics, steps, arrays) of one trial; ``before`` = interactions before it. The video
    arrays hold the car at every control step and after the last one (T + 1 frames), so
    a video ends where the trial did, at the goal or not."""
    taken = np.asarray(log.extras["interactions"], dtype=np.int64)
    position = np.asarray(log.next_states)[:, 0]
    reached = bool(position[-1] >= GOAL_POSITION)
    k_s = np.asarray(log.k_s, dtype=np.float64)
    m = {
        "return": float(np.sum(log.rewards)),
        "success": reached,
        "exploration": bool(log.exploration),
        "interactions_before": int(before),
        "interactions": int(before + taken.sum()),
        "goal_at": float(before + taken.sum()) if reached else float("nan"),
        "max_position": float(position.max()),
        "k_s_mean": finite_mean(k_s),
        "plan_time_p50": float(np.median(log.plan_time)),
    }
    steps = {
        "interaction": before + np.cumsum(taken),
        "position": position,
        "velocity": np.asarray(log.next_states)[:, 1],
        "u": np.asarray(log.controls),
        "lo": np.asarray(log.lo),
        "hi": np.asarray(log.hi),
        "k_s": k_s,
    }
    visited = np.concatenate([np.asarray(log.states)[:, 0], np.asarray(log.next_states)[-1:, 0]])
    arrays = {
        **log.as_dict(),
        "qpos": scene.car_qpos(visited),
        "dt": np.asarray(DISPLAY_DT),
        "trial": np.asarray(trial),
    }
    return m, steps, arrays


@register(
    "mountain_car",
    MountainCarConfig,
    env_id="MountainCarContinuous-v0",
    mujoco_model=mujoco_model,
    plot=PlotSpec(
        metrics=("return", "max_position", "k_s_mean"),
        time_column="interactions",
        success_column="success",
        headline="goal_at",
    ),
    wall_clock_keys=("plan_time*",),
    default_grid=("space=box,uncertainty",),
    default_seeds=10,
)
def run(config: MountainCarConfig, seed: int, rec: Recorder) -> dict:
    """Learn to reach the goal from scratch with the given seed, recording every trial."""
    from trmbrl.tasks.gymnasium.mountain_car.task import make_mountain_car

    loop = dataclasses.replace(config.loop, seed=seed)
    task = make_mountain_car(
        space=config.space,
        horizon=config.horizon,
        iterations=config.iterations,
        population=config.population,
        loop=loop,
    )
    trials = learn_recorded(task, loop, rec, trial_record, stop_on_success=config.stop_on_success)
    k, at = first_success_of(trials, "goal_at")
    first_model_based = next((i for i, t in enumerate(trials) if not t["exploration"]), None)
    return {
        "solved": k is not None,
        "success_trial": -1 if k is None else k,
        "goal_at": at,
        "interactions": trials[-1]["interactions"],
        "repeat": REPEAT,
        "within_target": bool(k is not None and k == first_model_based and at <= TARGET_INTERACTIONS),
    }
