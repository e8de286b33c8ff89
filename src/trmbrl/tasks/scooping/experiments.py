"""``fig3_14``, ``fig3_15``: contact-safe MBRL on the simulated scooping task (§3.3.4).

One run learns the scooping task (:func:`~trmbrl.tasks.scooping.task.make_scooping`:
Eq. 3.8 state for 4 joints, Eq. 3.9 pose tracking with k_p = k_o = 1, a §3.3.3 control
space, ahead pMPC, Algorithm 1) from scratch with one seed, 40 trials x 65 steps, on one
particle pile that persists over the trials. Per trial it records
(:func:`~trmbrl.tasks.scooping.metrics.trial_metrics_from_arrays`): the top-view
distance to the reference (mean, 95th percentile), the 1 cm cells visited, particles
transferred and scattered, success (≥ half the reference replay's transfer), the top-5 %
and maximum wrist force, and the successes so far; per step: the spoon's xy, the
distance, the wrist force, the scattered count and K_s; per trial arrays: the particle
positions at the trial's end (Fig. 3.15's picture) and what ``trmbrl video`` needs.

Both experiments share this run; they differ in what ``trmbrl plot`` draws:

- Fig. 3.14: top-view exploration trajectories of all trials per method, with the
  reference and the container outlines (:mod:`.figures`), and the spread per trial;
- Fig. 3.15: the scattered particles after each method's 6th successful scoop (picture
  and count), and scattered particles and spread against the trial.

Default sweep: ``space=fixed,linear,uncertainty`` with ln α_s = ln α_t = 5 (line 584's
{α_s, α_t = 5} read as ln α, issue 14). The α = 5 sensitivity case is
``--grid space=linear,uncertainty ln_alpha_s=1.6094 ln_alpha_t=1.6094``.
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
from trmbrl.tasks.scooping import ENV_ID
from trmbrl.tasks.scooping.claims import report_section
from trmbrl.tasks.scooping.metrics import trial_metrics_from_arrays
from trmbrl.tasks.scooping.task import SCOOPING_LOOP

SUCCESSES_FOR_FIG3_15 = 6


@dataclass(frozen=True)
class ScoopingRunConfig:
    """Settings of one scooping-task learning run (defaults: thesis §3.3.4)."""

    space: Literal["fixed", "linear", "uncertainty"] = "uncertainty"
    """Control space: fixed (α = 0), linear changing (1/N) or ours (‖Σ_p‖₂)."""
    ln_alpha_s: float | None = 5.0
    """ln α_s of Eq. 3.6 (scaling); None disables scaling (α_s = 0)."""
    ln_alpha_t: float | None = 5.0
    """ln α_t of Eq. 3.7 (translating); None disables translating (α_t = 0)."""
    loop: LoopConfig = SCOOPING_LOOP
    """Algorithm 1 settings: 40 trials x 65 steps at 0.2 s, M = 65 (the run's seed wins)."""
    num_particles: int = 250
    """Particles in the source container at the start (they persist over the trials)."""
    iterations: int = 20
    """Gradient pMPC iterations per plan."""
    reference_transfer: float | None = None
    """Particles the reference replay transfers; a success moves half of it. None: measured
    by the true-model replay on three fresh piles (seeds 0-2) at the run's start."""
    record_qpos: bool = False
    """Save the full MuJoCo state per step, so ``trmbrl video`` shows the particles."""
    particle_reset: Literal["never", "trial"] = "never"
    """never: one pile persists over the trials, as on the thesis' hardware; trial: every
    trial starts from the fresh settled pile (a diagnostic: it separates learning from the
    pile's depletion)."""

    def __post_init__(self):
        if self.iterations < 1:
            raise ConfigError(f"iterations must be >= 1, got {self.iterations}")
        if self.num_particles < 0:
            raise ConfigError(f"num_particles must be >= 0, got {self.num_particles}")
        if self.reference_transfer is not None and not self.reference_transfer > 0:
            raise ConfigError(f"reference_transfer must be > 0, got {self.reference_transfer}")


def mujoco_model(config: ScoopingRunConfig, seed: int = 0):
    """The model whose qpos the run saves (no particles unless ``record_qpos``)."""
    from trmbrl.tasks.scooping.env import ScoopingEnv

    n = config.num_particles if config.record_qpos else 0
    return ScoopingEnv(num_particles=n).model


def _trial_record(log, env, state, trial: int, ref_transfer: float, config: ScoopingRunConfig):
    ex = log.extras
    n = len(log.rewards)
    ref = env.reference.positions[1 : n + 1]  # info_t after step t is compared with p*_t
    spoon = np.asarray(ex["spoon_pos"], dtype=np.float64)
    force = np.asarray(ex["wrist_force_max"], dtype=np.float64)
    outside = np.asarray(ex["particles_outside"])
    target = np.asarray(ex["particles_target"])
    metrics = trial_metrics_from_arrays(
        spoon,
        ref,
        force,
        target_start=int(target[0] - log.rewards[0]),
        target_end=int(target[-1]),
        outside_end=int(outside[-1]),
        spoon_end=int(ex["particles_spoon"][-1]),
        reference_transfer=ref_transfer,
    )
    k_s = np.asarray(log.k_s, dtype=np.float64)
    metrics.update(
        {
            "exploration": bool(log.exploration),
            "k_s_mean": finite_mean(k_s),
            "source_left": int(ex["particles_source"][-1]),
            "plan_time_p50": float(np.median(log.plan_time)),
        }
    )
    steps = {
        "t": np.arange(1, n + 1) * env.dt,
        "spoon": spoon[:, :2],
        "top_view_distance": np.asarray(ex["top_view_distance"], dtype=np.float64),
        "wrist_force": force,
        "particles_outside": outside,
        "k_s": k_s,
        "u": np.asarray(log.controls),
    }
    if config.record_qpos:
        qpos = np.asarray(ex["qpos"])
    else:
        qpos = np.asarray(state.joint_angles(np.asarray(log.next_states)))  # Eq. 3.10
    model = env.model
    mocap = np.tile(model.body_pos[model.body("reference").id], (n, model.nmocap, 1))
    mocap[:, model.body("reference").mocapid[0]] = ref
    arrays = {
        **{k: v for k, v in log.as_dict().items() if k != "info.qpos"},
        "qpos": qpos,
        "mocap_pos": mocap,
        "dt": np.asarray(env.dt),
        "trial": np.asarray(trial),
        "particles_end": env.particle_positions(),
        "reference": ref,
    }
    return metrics, steps, arrays


def run_scooping(config: ScoopingRunConfig, seed: int, rec: Recorder) -> dict:
    """Learn the scooping task from scratch with the given seed, recording every trial.

    A killed run resumes after its last trial: the checkpoint holds the loop state and the
    env's physics state, since with ``particle_reset="never"`` the pile persists."""
    from trmbrl.lab.checkpoint import loop_checkpointer, loop_resume, resumed_arrays
    from trmbrl.learning import learn
    from trmbrl.tasks.scooping.model import ScoopingConfig
    from trmbrl.tasks.scooping.replay import reference_transfer
    from trmbrl.tasks.scooping.task import make_scooping

    ref_transfer = config.reference_transfer or reference_transfer(
        ScoopingConfig(num_particles=config.num_particles)
    )
    loop = dataclasses.replace(config.loop, seed=seed)
    task = make_scooping(
        space=config.space,
        ln_alpha_s=config.ln_alpha_s,
        ln_alpha_t=config.ln_alpha_t,
        iterations=config.iterations,
        num_particles=config.num_particles,
        record_qpos=config.record_qpos,
        particle_reset=config.particle_reset,
        loop=loop,
    )
    rec.expect_trials(loop.trials)
    resume, saved = loop_resume(rec, task.labels)  # a killed run goes on after its last trial
    env = task.environment
    state = resumed_arrays(rec)
    if "physics" in state:  # the pile as the last checkpointed trial left it
        env.restore_physics_state(state["physics"])
    distances = [state["distances"]] if "distances" in state else []
    successes = [int(saved.get("successes", 0))]

    def on_trial_end(trial, log, models):
        metrics, steps, arrays = _trial_record(log, task.environment, task.state, trial, ref_transfer, config)
        successes.append(successes[-1] + int(metrics["success"]))
        metrics["successes"] = successes[-1]
        metrics["reference_transfer"] = ref_transfer
        distances.append(steps["top_view_distance"])
        rec.callback(trial, metrics, steps=steps, arrays=arrays, model=models.get("main"))

    def run_state():
        return {"physics": env.physics_state(), "distances": np.concatenate(distances)}

    learn(
        task,
        loop,
        on_trial_end=on_trial_end,
        resume=resume,
        on_checkpoint=loop_checkpointer(rec, task.labels, lambda: {"successes": successes[-1]}, run_state),
    )
    trials = rec.trials
    sixth = next((t["trial"] for t in trials if t["successes"] >= SUCCESSES_FOR_FIG3_15), -1)
    # distance_p95 / scattered: the claims' measures (p95 over all trials; at the end)
    return {
        "successes": successes[-1],
        "trial_of_6th_success": sixth,
        "distance_p95": float(np.percentile(np.concatenate(distances), 95)),
        "scattered": trials[-1]["scattered"],
        "scattered_at_6th": trials[sixth]["scattered"] if sixth >= 0 else float("nan"),
        "force_top5": float(np.mean([t["force_top5"] for t in trials])),
        "reference_transfer": ref_transfer,
    }


_COMMON = dict(
    env_id=ENV_ID,
    mujoco_model=mujoco_model,
    wall_clock_keys=("plan_time*",),
    default_grid=("space=fixed,linear,uncertainty",),
)

#: Curve titles and axes of ``trmbrl plot`` (Figs. 3.14-3.15's quantities).
LABELS = (
    ("distance_p95", "top-view distance to the reference, 95th percentile [m]"),
    ("distance_mean", "top-view distance to the reference, mean [m]"),
    ("cells_visited", "1 cm top-view cells visited [count]"),
    ("transferred", "particles transferred to the target container [count]"),
    ("force_top5", "wrist force, mean of the top 5 % [N]"),
    ("scattered", "particles outside both containers [count]"),
    ("successes", "successful scoops so far [count]"),
)


register(
    "fig3_14",
    ScoopingRunConfig,
    plot=PlotSpec(
        metrics=("distance_p95", "distance_mean", "cells_visited", "transferred", "force_top5"),
        success_column="success",
        headline="distance_p95",
        analysis=report_section,
        labels=LABELS,
    ),
    **_COMMON,
)(run_scooping)
register(
    "fig3_15",
    ScoopingRunConfig,
    plot=PlotSpec(
        metrics=("scattered", "distance_p95", "transferred", "successes"),
        headline="scattered",
        analysis=report_section,
        labels=LABELS,
    ),
    **_COMMON,
)(run_scooping)
