"""``toy_tracking``: the 2-DoF MuJoCo arm learns to track a circle (thesis §3.3.2-3.3.3).

The experiment wires the public toy task (:func:`trmbrl.tasks.toy.make_toy`: ArmState of
Eq. 3.8, circle-tracking loss of Eq. 3.9, uncertainty-aware control space of Eq. 3.5-3.7,
ahead pMPC) into the MBRL loop of Algorithm 1 (:func:`trmbrl.learning.learn`) and records
every trial through the loop's ``on_trial_end`` callback:

- per trial: mean/max tracking error [m], success (mean error below 2 cm, the thesis'
  "acquired" threshold), mean K_s (Eq. 3.6), planning-time percentiles [s], the number of
  samples and the collected sample time [s];
- per step: tracking error, K_s, the control bounds, the controls, the plan time and the
  end-effector position (for workspace heatmaps);
- arrays: the loop's full :class:`~trmbrl.learning.TrialLog` plus ``qpos`` (Eq. 3.10),
  ``qvel``, the reference marker's ``mocap_pos`` and ``dt``, so ``trmbrl video`` can
  replay any trial;
- the LGM-FF model that controlled the trial (none in the random exploration trial).

Defaults are the thesis settings: 12 trials x 100 steps at 0.1 s, M = 65 features,
H = 3, ln α_s = ln α_t = 6, β_s = 0.3, γ_t = 0.2.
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
from trmbrl.tasks.toy.task import TOY_LOOP

SUCCESS_ERROR_M = 0.02


@dataclass(frozen=True)
class ToyTrackingConfig:
    """Settings of the toy tracking experiment (defaults: thesis §3.3.2-3.3.3)."""

    loop: LoopConfig = TOY_LOOP
    """Algorithm 1 settings: 12 trials x 100 steps (10 s, two laps), M = 65 (the run's seed
    wins)."""
    dt: float = 0.1
    """Control period [s] (thesis: 0.1)."""
    optimizer: Literal["gradient", "cem"] = "gradient"
    """pMPC optimiser: gradient-based (Adam) or CEM."""
    iterations: int = 0
    """Optimiser iterations per plan; 0 uses the task default (20 gradient, 5 CEM)."""
    space: Literal["uncertainty", "fixed", "linear", "box"] = "uncertainty"
    """Control space: uncertainty-aware (Eq. 3.5-3.7), fixed (α = 0), linear changing or
    the box U."""
    ln_alpha_s: float | None = 6.0
    """ln α_s of Eq. 3.6 (thesis: 6); None disables scaling."""
    ln_alpha_t: float | None = 6.0
    """ln α_t of Eq. 3.7 (thesis: 6); None disables translating."""
    steps_ahead: int = 1
    """n of the ahead pMPC: plan u_{t+n} while u_t executes (Alg. 1)."""
    success_error: float = SUCCESS_ERROR_M
    """A trial succeeds if its mean tracking error is below this [m] (thesis: 2 cm)."""
    stop_on_success: bool = False
    """End a run at its first successful trial (saves time in quick sweeps)."""

    def __post_init__(self):
        for name in ("steps_ahead",):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.iterations < 0 or self.dt <= 0:
            raise ConfigError(f"iterations >= 0 and dt > 0 required, got {self.iterations}, {self.dt}")


def mujoco_model(config: ToyTrackingConfig, seed: int = 0):
    """The toy arm's MuJoCo model (for ``trmbrl video``)."""
    from trmbrl.tasks.toy.env import ToyArmEnv

    return ToyArmEnv(dt=config.dt).model


def _trial_record(log, state, objective, env, trial: int, n_samples: int, config):
    err = np.asarray(log.extras["tracking_error"], dtype=np.float64)
    states = np.asarray(log.states)
    qpos = np.asarray(state.joint_angles(states))  # Eq. 3.10
    ee = np.asarray(objective.end_effector(states))[:, :2]
    refs = np.asarray(objective.reference(np.arange(len(err))))  # (T, 2) [m]
    reference = env.model.body("reference")
    mocap = np.tile(env.model.body_pos[reference.id], (len(err), env.model.nmocap, 1))
    mocap[:, reference.mocapid[0], :2] = refs  # the marker moves in the arm's plane
    k_s = np.asarray(log.k_s, dtype=np.float64)
    metrics = {
        "tracking_error": float(err.mean()),
        "max_tracking_error": float(err.max()),
        "success": bool(err.mean() < config.success_error),
        "exploration": bool(log.exploration),
        "k_s_mean": finite_mean(k_s),
        "plan_time_p50": float(np.median(log.plan_time)),
        "plan_time_p95": float(np.percentile(log.plan_time, 95)),
        "n_samples": int(n_samples),
        "sample_time": float(n_samples * config.dt),
    }
    steps = {
        "t": np.arange(len(err)) * config.dt,
        "tracking_error": err,
        "k_s": k_s,
        "u": np.asarray(log.controls),
        "lo": np.asarray(log.lo),
        "hi": np.asarray(log.hi),
        "plan_time": np.asarray(log.plan_time),
        "ee": ee,
    }
    arrays = {
        **log.as_dict(),
        "qpos": qpos,
        "qvel": np.asarray(state.joint_velocities(states)),
        "mocap_pos": mocap,
        "dt": np.asarray(config.dt),
        "trial": np.asarray(trial),
    }
    return metrics, steps, arrays


@register(
    "toy_tracking",
    ToyTrackingConfig,
    env_id="trmbrl/ToyArm-v0",
    mujoco_model=mujoco_model,
    plot=PlotSpec(
        metrics=("tracking_error", "max_tracking_error", "k_s_mean"),
        time_column="sample_time",
        success_column="success",
        heatmaps=(("ee_0", "ee_1", "tracking_error"),),
        headline="tracking_error",
    ),
    wall_clock_keys=("plan_time*",),
)
def run(config: ToyTrackingConfig, seed: int, rec: Recorder) -> dict:
    """Learn the toy task from scratch with the given seed, recording every trial."""
    from trmbrl.lab.checkpoint import loop_checkpointer, loop_resume
    from trmbrl.learning import learn
    from trmbrl.tasks.toy.task import make_toy

    loop = dataclasses.replace(config.loop, seed=seed)
    toy = make_toy(
        optimizer=config.optimizer,
        iterations=config.iterations or None,
        space=config.space,
        ln_alpha_s=config.ln_alpha_s,
        ln_alpha_t=config.ln_alpha_t,
        steps_ahead=config.steps_ahead,
        dt=config.dt,
        loop=loop,
    )
    objective = toy.phases["main"].loss  # the CircleTracking objective
    rec.expect_trials(loop.trials)
    resume, saved = loop_resume(rec, toy.labels)  # a killed run goes on after its last trial
    n_samples = int(saved.get("samples", 0))

    def on_trial_end(trial, log, models):
        nonlocal n_samples
        n_samples += log.steps
        metrics, steps, arrays = _trial_record(
            log, toy.state, objective, toy.environment, trial, n_samples, config
        )
        rec.callback(trial, metrics, steps=steps, arrays=arrays, model=models.get("main"))

    def stop(trial, log):
        return config.stop_on_success and float(np.mean(log.extras["tracking_error"])) < config.success_error

    learn(
        toy,
        loop,
        on_trial_end=on_trial_end,
        stop=stop,
        resume=resume,
        on_checkpoint=loop_checkpointer(rec, toy.labels, lambda: {"samples": n_samples}),
    )
    trials = rec.trials
    best = min(t["tracking_error"] for t in trials)
    first_success = next((t["trial"] for t in trials if t["success"]), -1)
    return {
        "tracking_error": trials[-1]["tracking_error"],
        "best_tracking_error": best,
        "first_success_trial": first_success,
        "success": trials[-1]["success"],
    }
