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

from dataclasses import dataclass
from typing import Literal

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.experiments.recorder import Recorder
from trmbrl.experiments.registry import PlotSpec, register

SUCCESS_ERROR_M = 0.02


@dataclass(frozen=True)
class ToyTrackingConfig:
    """Settings of the toy tracking experiment (defaults: thesis §3.3.2-3.3.3)."""

    trials: int = 12
    """Learning trials per run, the first one random exploration (thesis: 12)."""
    max_steps: int = 100
    """Control steps per trial (thesis: 100, i.e. 10 s or two laps of the circle)."""
    dt: float = 0.1
    """Control period [s] (thesis: 0.1)."""
    optimizer: Literal["gradient", "cem"] = "gradient"
    """pMPC optimiser: gradient-based (Adam) or CEM."""
    iterations: int = 0
    """Optimiser iterations per plan; 0 uses the task default (20 gradient, 5 CEM)."""
    space: Literal["uncertainty", "box"] = "uncertainty"
    """Control space: uncertainty-aware (Eq. 3.5-3.7) or the fixed box."""
    log_alpha: float = 6.0
    """ln α_s = ln α_t of the uncertainty-aware space (thesis: 6)."""
    steps_ahead: int = 1
    """n of the ahead pMPC: plan u_{t+n} while u_t executes (Alg. 1)."""
    shared_features: bool = False
    """Share one Fourier feature set across output dimensions."""
    fit_restarts: int = 2
    """Hyperparameter initialisations per LGM-FF fit (evidence maximisation)."""
    success_error: float = SUCCESS_ERROR_M
    """A trial succeeds if its mean tracking error is below this [m] (thesis: 2 cm)."""
    stop_on_success: bool = False
    """End a run at its first successful trial (saves time in quick sweeps)."""

    def __post_init__(self):
        for name in ("trials", "max_steps", "steps_ahead", "fit_restarts"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.iterations < 0 or self.dt <= 0:
            raise ConfigError(f"iterations >= 0 and dt > 0 required, got {self.iterations}, {self.dt}")


def mujoco_model(config: ToyTrackingConfig, seed: int = 0):
    """The toy arm's MuJoCo model (for ``trmbrl video``)."""
    from trmbrl.envs.toy import ToyArmEnv
    from trmbrl.tasks.circle_tracking import CircleTracking

    return ToyArmEnv(task=CircleTracking(dt=config.dt), dt=config.dt).model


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
        "k_s_mean": float(np.nanmean(k_s)) if np.isfinite(k_s).any() else float("nan"),
        "plan_time_p50": float(np.median(log.plan_time)),
        "plan_time_p95": float(np.percentile(log.plan_time, 95)),
        "n_samples": int(n_samples),
        "sample_time": float(n_samples * config.dt),
    }
    steps = {
        "t": np.arange(len(err)) * config.dt, "tracking_error": err, "k_s": k_s,
        "u": np.asarray(log.controls), "lo": np.asarray(log.lo), "hi": np.asarray(log.hi),
        "plan_time": np.asarray(log.plan_time), "ee": ee,
    }
    arrays = {**log.as_dict(), "qpos": qpos, "qvel": np.asarray(state.joint_velocities(states)),
              "mocap_pos": mocap, "dt": np.asarray(config.dt), "trial": np.asarray(trial)}
    return metrics, steps, arrays


@register(
    "toy_tracking",
    ToyTrackingConfig,
    description="2-DoF MuJoCo arm learns to track a 0.1 m circle (LGM-FF + ahead pMPC, Alg. 1).",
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
    from trmbrl.learning import learn
    from trmbrl.learning.loop import default_fit
    from trmbrl.models import FitOptions
    from trmbrl.tasks.toy import make_toy

    toy = make_toy(
        optimizer=config.optimizer, iterations=config.iterations or None, space=config.space,
        log_alpha=config.log_alpha, trials=config.trials, seed=seed,
        steps_ahead=config.steps_ahead, shared_features=config.shared_features,
        dt=config.dt, max_steps=config.max_steps,
    )
    loop = toy.config

    fit = default_fit(loop, FitOptions(restarts=config.fit_restarts))  # warm-started refits

    rec.expect_trials(config.trials)
    n_samples = 0

    def on_trial_end(trial, log, model):
        nonlocal n_samples
        n_samples += log.steps
        metrics, steps, arrays = _trial_record(log, toy.state, toy.objective, toy.env, trial,
                                               n_samples, config)
        rec.callback(trial, metrics, steps=steps, arrays=arrays, model=model)

    def stop(trial, log):
        return config.stop_on_success and float(np.mean(log.extras["tracking_error"])) < config.success_error

    learn(toy.env, toy.state, toy.planner, toy.space, loop, fit=fit, on_trial_end=on_trial_end,
          stop=stop)
    trials = rec.trials
    best = min(t["tracking_error"] for t in trials)
    first_success = next((t["trial"] for t in trials if t["success"]), -1)
    return {"tracking_error": trials[-1]["tracking_error"], "best_tracking_error": best,
            "first_success_trial": first_success, "success": trials[-1]["success"]}
