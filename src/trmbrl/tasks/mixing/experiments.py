"""``fig3_6``, ``fig3_7``, ``fig3_8``: contact-safe MBRL on the simulated mixing task.

One run learns the mixing task (:func:`trmbrl.tasks.mixing.make_mixing`: Eq. 3.8 state,
Eq. 3.9 circle tracking, a §3.3.3 control space, ahead pMPC, Algorithm 1) from scratch
with one seed and records, per trial (:func:`trmbrl.tasks.mixing.metrics.trial_metrics`):
mean tracking error [m] and success (< 2 cm), the mean of the top 3/5/10 % stick forces
[N] (per-step force = maximum over the physics substeps), maximum and mean force, mean K_s
(Eq. 3.6), and whether all particles stayed in the bowl; per step: tracking error, stick
force, stick-tip xy and speed, K_s and the bounds (for the Fig. 3.8 maps).

The three experiments share this run function and config; they differ in what
``trmbrl plot`` draws, and each figure is the sweep over the thesis' settings:

- Fig. 3.6: ``ln_alpha_s=None,6,9 ln_alpha_t=None,6,9`` (None: α = 0), 20 seeds;
- Fig. 3.7: ``space=fixed,linear,uncertainty``, 20 seeds;
- Fig. 3.8: the same 3 x 3 grid, which holds settings (1)-(6), one seed (the thesis shows
  individual runs); the force and velocity maps are the maxima per location of the stick
  tip over all 12 trials.

These are the experiments' default sweeps, so ``trmbrl sweep fig3_6`` runs the figure.

Defaults are the thesis settings: 12 trials x 100 steps at 0.1 s, 900 particles, M = 65,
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
from trmbrl.tasks.mixing.claims import report_section
from trmbrl.tasks.mixing.maps import report_section as fig3_8_section
from trmbrl.tasks.mixing.metrics import trial_metrics
from trmbrl.tasks.mixing.task import MIXING_LOOP

ENV_ID = "trmbrl/Mixing-v0"


@dataclass(frozen=True)
class MixingRunConfig:
    """Settings of one mixing-task learning run (defaults: thesis §3.3.2-3.3.3)."""

    space: Literal["fixed", "linear", "uncertainty"] = "uncertainty"
    """Control space: fixed (α = 0), linear changing (1/N) or ours (‖Σ_p‖₂)."""
    ln_alpha_s: float | None = 6.0
    """ln α_s of Eq. 3.6 (scaling); None disables scaling (α_s = 0)."""
    ln_alpha_t: float | None = 6.0
    """ln α_t of Eq. 3.7 (translating); None disables translating (α_t = 0)."""
    loop: LoopConfig = MIXING_LOOP
    """Algorithm 1 settings: 12 trials x 100 steps at 0.1 s, M = 65 (the run's seed wins)."""
    num_particles: int = 900
    """Particles in the bowl (thesis: 900)."""
    particle_diameter: float | None = None
    """Particle diameter [m]; None: the scene's (cylinder 0.03 as the thesis, bowl 0.015)."""
    scene: Literal["cylinder", "bowl", "bowl_sea"] = "cylinder"
    """cylinder: the thesis' literal sizes (a 0.5 m-deep pile, the committed results);
    bowl: a shallow bowl with a 5.6 cm bed whose rim the stick reaches (issue 15);
    bowl_sea: that bowl stirred by the HEBI-like series-elastic arm (50 Nm/rad)."""
    particle_reset: Literal["same", "per_trial"] = "same"
    """same: every trial starts from one settled pile; per_trial: settled anew per trial."""
    iterations: int = 20
    """Gradient pMPC iterations per plan."""
    success_error: float = 0.02
    """A trial has acquired the task if its mean tracking error is below this [m]."""
    record_qpos: bool = False
    """Save the full MuJoCo state per step, so ``trmbrl video`` shows the particles."""

    def __post_init__(self):
        for name in ("iterations",):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.num_particles < 0:
            raise ConfigError(f"num_particles must be >= 0, got {self.num_particles}")


def mujoco_model(config: MixingRunConfig, seed: int = 0):
    """The model whose qpos the run saves (no particles unless ``record_qpos``)."""
    from trmbrl.tasks.mixing.env import MixingEnv
    from trmbrl.tasks.mixing.scene import scene_config

    n = config.num_particles if config.record_qpos else 0
    return MixingEnv(config=scene_config(config.scene, config.particle_diameter, num_particles=n)).model


def _trial_record(log, task, objective, trial: int, config: MixingRunConfig):
    ex = log.extras
    err = np.asarray(ex["tracking_error"], dtype=np.float64)
    force = np.asarray(ex["stick_force_max"], dtype=np.float64)
    speed = np.asarray(ex["stick_tip_speed_max"], dtype=np.float64)
    tip = np.asarray(ex["stick_tip"], dtype=np.float64)
    k_s = np.asarray(log.k_s, dtype=np.float64)
    metrics = trial_metrics(err, force, k_s, config.success_error)
    metrics.update(
        {
            "exploration": bool(log.exploration),
            "particles_in_bowl": bool(np.all(ex["particles_in_bowl"])),
            "speed_max": float(speed.max()),
            "plan_time_p50": float(np.median(log.plan_time)),
        }
    )
    env = task.environment
    steps = {
        "t": np.arange(len(err)) * env.dt,
        "tracking_error": err,
        "stick_force": force,
        "tip_speed": speed,
        "tip": tip[:, :2],
        "k_s": k_s,
        "u": np.asarray(log.controls),
        "lo": np.asarray(log.lo),
        "hi": np.asarray(log.hi),
    }
    if config.record_qpos:
        qpos = np.asarray(ex["qpos"])
    else:
        qpos = np.asarray(task.state.joint_angles(np.asarray(log.states)))  # Eq. 3.10
    model = env.model
    ref = model.body("reference")
    mocap = np.tile(model.body_pos[ref.id], (len(err), model.nmocap, 1))
    mocap[:, ref.mocapid[0], :2] = objective.reference_np(np.arange(len(err)))
    arrays = {
        **{k: v for k, v in log.as_dict().items() if k != "info.qpos"},
        "qpos": qpos,
        "mocap_pos": mocap,
        "dt": np.asarray(env.dt),
        "trial": np.asarray(trial),
    }
    return metrics, steps, arrays


def run_mixing(config: MixingRunConfig, seed: int, rec: Recorder) -> dict:
    """Learn the mixing task from scratch with the given seed, recording every trial."""
    from trmbrl.lab.checkpoint import loop_checkpointer, loop_resume
    from trmbrl.learning import learn
    from trmbrl.tasks.mixing.task import make_mixing

    loop = dataclasses.replace(config.loop, seed=seed)
    task = make_mixing(
        space=config.space,
        ln_alpha_s=config.ln_alpha_s,
        ln_alpha_t=config.ln_alpha_t,
        iterations=config.iterations,
        num_particles=config.num_particles,
        particle_diameter=config.particle_diameter,
        scene=config.scene,
        particle_reset=config.particle_reset,
        record_qpos=config.record_qpos,
        loop=loop,
    )
    objective = task.phases["main"].loss  # the CircleTracking objective
    rec.expect_trials(loop.trials)
    # The env keeps nothing between trials (each reset rebuilds its pile from the seed it
    # is given), so the loop state alone resumes a killed run after its last trial.
    resume, _ = loop_resume(rec, task.labels)

    def on_trial_end(trial, log, models):
        metrics, steps, arrays = _trial_record(log, task, objective, trial, config)
        rec.callback(trial, metrics, steps=steps, arrays=arrays, model=models.get("main"))

    learn(
        task,
        loop,
        on_trial_end=on_trial_end,
        resume=resume,
        on_checkpoint=loop_checkpointer(rec, task.labels, dict),
    )
    trials = rec.trials
    first = next((t["trial"] for t in trials if t["success"]), -1)
    # force_top5: the mean over all trials, Fig. 3.6's headline (the sweep table shows it)
    return {
        "tracking_error": trials[-1]["tracking_error"],
        "first_success_trial": first,
        "force_top5": float(np.mean([t["force_top5"] for t in trials])),
        "force_max": float(np.max([t["force_max"] for t in trials])),  # Fig. 3.8's
        "k_s_mean_all": finite_mean([t["k_s_mean"] for t in trials]),
        "success_by_trial_8": any(t["success"] for t in trials[:8]),
    }


_COMMON = dict(env_id=ENV_ID, mujoco_model=mujoco_model)
_CURVES = ("tracking_error", "force_top3", "force_top5", "force_top10", "k_s_mean")
#: Curve titles and axes of ``trmbrl plot`` (Figs. 3.6-3.8's quantities).
LABELS = (
    ("tracking_error", "tracking error, mean over the trial [m]"),
    ("force_top3", "stick force, mean of the top 3 % [N]"),
    ("force_top5", "stick force, mean of the top 5 % [N]"),
    ("force_top10", "stick force, mean of the top 10 % [N]"),
    ("k_s_mean", "scaling K_s (Eq. 3.6), trial mean [-]"),
    ("force_max", "stick force, max over the trial [N]"),
    ("speed_max", "stick-tip speed, max over the trial [m/s]"),
)

_SPACE_NAMES = {"fixed": "fixed", "linear": "linear changing", "uncertainty": "ours (uncertainty-aware)"}


def setting_name(key: str) -> str:
    """Legend name of a mixing sweep setting: the thesis' method or its (1)-(6) number.

    ``space=linear`` -> ``linear changing``; ``ln_alpha_s=6.0,ln_alpha_t=6.0`` ->
    ``(6) ours: ln α_s = 6, ln α_t = 6``; keys it does not know are kept.
    """
    from trmbrl.tasks.mixing.maps import setting_label, thesis_number

    parts = dict(p.split("=", 1) for p in key.split(",") if "=" in p)
    if set(parts) == {"space"}:
        return _SPACE_NAMES.get(parts["space"], key)
    if set(parts) == {"ln_alpha_s", "ln_alpha_t"}:
        vals = [None if v == "None" else float(v) for v in (parts["ln_alpha_s"], parts["ln_alpha_t"])]
        number = thesis_number(*vals)
        if number is not None:
            return setting_label(number).replace("\n", ": ")
        return ", ".join(
            f"ln α_{k[-1]} = {'0 (off)' if v is None else f'{v:g}'}" for k, v in zip(parts, vals)
        )
    return key


# The thesis' settings: Fig. 3.6 is the 3 x 3 grid (it contains Fig. 3.8's six pairs).
ALPHA_GRID = ("ln_alpha_s=None,6,9", "ln_alpha_t=None,6,9")
SPACE_GRID = ("space=fixed,linear,uncertainty",)

register(
    "fig3_6",
    MixingRunConfig,
    plot=PlotSpec(
        metrics=_CURVES,
        success_column="success",
        headline="force_top5",
        analysis=report_section,
        labels=LABELS,
        setting_names=setting_name,
    ),
    default_grid=ALPHA_GRID,
    **_COMMON,
)(run_mixing)
register(
    "fig3_7",
    MixingRunConfig,
    plot=PlotSpec(
        metrics=("force_top5", "k_s_mean", "tracking_error"),
        headline="force_top5",
        analysis=report_section,
        labels=LABELS,
        setting_names=setting_name,
    ),
    default_grid=SPACE_GRID,
    **_COMMON,
)(run_mixing)
register(
    "fig3_8",
    MixingRunConfig,
    plot=PlotSpec(
        metrics=("force_max", "speed_max", "tracking_error"),
        heatmaps=(("tip_0", "tip_1", "stick_force"), ("tip_0", "tip_1", "tip_speed")),
        headline="force_max",
        analysis=fig3_8_section,
        labels=LABELS,
        setting_names=setting_name,
    ),
    default_grid=ALPHA_GRID,
    default_seeds=1,
    **_COMMON,
)(run_mixing)
