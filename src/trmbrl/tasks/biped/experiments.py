"""``fig4_7``, ``fig4_9``, ``table4_3``: energy-state MBRL on the spring-loaded biped (ch. 4).

One run learns to walk from scratch with one seed (:func:`trmbrl.tasks.biped.make_biped`,
Algorithm 1 with per-phase LGM-FF models) and repeats trials until ``sample_budget_s`` of
samples (480 s = 19,200 steps at 40 Hz, §4.3.5); the trial that crosses the budget is
completed. Per trial it records: walked distance [m], success (20 m), how it ended, its
steps, the cumulative sample time [s] before and after it, the DS share, plan-time
percentiles, iterations, and the one-step model error of 1ᵀE [J]; per step: time, hip x,
the energy vector E and the model's one-step prediction of it (Fig. 4.8), the phase and the
controls with their bounds.

* Fig. 4.7: ``state=energy,tde2,standard`` (all with the energy-aware space);
* Fig. 4.9: ``space=none,box,energy`` (No pMPC applies u* directly, Eq. 4.33-4.36);
* Table 4.3: :func:`run_timing` times one pMPC iteration (H-step prediction + loss +
  gradient) with the real losses and spaces for the three states.

Seeds default to 30 (as for Figs. 4.12-4.13). The default sweeps are each figure's settings.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.lab.recorder import Recorder
from trmbrl.lab.registry import PlotSpec, register
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.biped.claims import report_section
from trmbrl.tasks.biped.control import named_holds
from trmbrl.tasks.biped.speeds import SpeedSchedule
from trmbrl.tasks.biped.task import BIPED_LOOP, SAMPLE_BUDGET_S

ENV_ID = "trmbrl/SpringBiped-v0"
CONTROL_DT = 0.025
ENDINGS = ("goal", "fall", "backward", "unstable", "stall", "time limit")
#: Save the per-phase models each time this many samples (60 s) have been collected.
MODEL_EVERY = int(round(60.0 / CONTROL_DT))


@dataclass(frozen=True)
class BipedRunConfig:
    """Settings of one biped learning run (defaults: thesis §4.3.3-4.3.5)."""

    state: Literal["energy", "tde2", "tde2-elastic", "standard"] = "energy"
    """Robot state: energy 9-dim (Eq. 4.41), TDE2 13-dim (Eq. 4.40), TDE2 as line 1014 reads
    it (13-dim, Θ_S replaced by E_S), standard 16-dim (Eq. 4.39)."""
    space: Literal["energy", "box", "none"] = "energy"
    """pMPC control space: energy-aware u* ± δ (ours), box ±6 (standard pMPC), or none
    (No pMPC: u* applied directly, no learning)."""
    iterations: int = 0
    """Gradient iterations per plan; 0 uses 43 / 30 / 25 for 9 / 13 / 16 dims (25 ms at the
    thesis' Table 4.3 times)."""
    sample_budget_s: float = SAMPLE_BUDGET_S
    """Collect trials until this much sample time [s] (thesis: 480)."""
    loop: LoopConfig = BIPED_LOOP
    """Algorithm 1 settings (trials are bounded by the sample budget; the run's seed wins)."""
    refit_growth: float = 0.5
    """Full hyperparameter refit when a phase's data grew by this fraction; else update."""
    stall_s: float = 10.0
    """End a trial after this long without a phase change [s] (our stall rule)."""
    reset_noise: float = 0.01
    """Uniform actuator-angle perturbation at each reset [rad]."""
    start: Literal["rest", "moving"] = "rest"
    """Each trial starts at rest in the DS stance, or moving with 1ᵀE = E* (the thesis does
    not say; from rest the first kick can hop the robot over, docs/results/biped/oracle.md)."""
    wall_clock_s: float | None = None
    """Also stop each plan after this many seconds (real-time use); None: iterations only."""
    holds: Literal["fixed", "stride", "literal"] = "fixed"
    """PD holds: the oracle-validated ones (tasks/biped/control.py), the same with session
    8's DS hips (both ψ held at the stride), or the thesis text read literally (link-side
    length hold, P-only torso hold)."""
    goal_distance: float = 20.0
    """A trial succeeds, and ends, when the hip has walked this far [m] (§4.3.4: 20 m)."""
    terrain_max_height: float = 0.0
    """0: flat ground; else uneven ground of U(0, this) [m] patches, drawn anew for every
    trial (Fig. 4.12: 0.010 and 0.015)."""
    speed: str = "0.4"
    """Peak CoM speed v_p [m/s] (Eq. 4.28; §4.3.3: 0.4), or "alternating": 0.3 and 0.7 m/s
    in turn, switching at the first DS past each 5 m mark (Fig. 4.13)."""

    def __post_init__(self):
        if self.iterations < 0 or self.sample_budget_s <= 0:
            raise ConfigError(
                f"iterations >= 0 and sample_budget_s > 0 required, got "
                f"{self.iterations}, {self.sample_budget_s}"
            )
        if not self.goal_distance > 0 or not self.terrain_max_height >= 0:
            raise ConfigError(
                f"goal_distance > 0 and terrain_max_height >= 0 required, got "
                f"{self.goal_distance!r}, {self.terrain_max_height!r}"
            )
        SpeedSchedule.parse(self.speed)  # a clear error for a bad speed

    @property
    def speeds(self) -> SpeedSchedule:
        return SpeedSchedule.parse(self.speed)

    def env_options(self) -> dict:
        """The :class:`SpringBipedConfig` fields this run changes (goal, terrain)."""
        if self.goal_distance == 20.0 and self.terrain_max_height == 0.0:
            return {}
        terrain = {"length": max(24.0, self.goal_distance + 4.0)}
        if self.terrain_max_height > 0:
            terrain.update(kind="uneven", max_height=self.terrain_max_height)
        options = {"goal_distance": self.goal_distance, "terrain": terrain}
        if self.terrain_max_height > 0:
            options["new_terrain_each_reset"] = True
        return options


def mujoco_model(config: BipedRunConfig, seed: int = 0, arrays: dict | None = None):
    """The biped's MuJoCo model (for ``trmbrl video``), on the ground of the trial whose
    ``arrays`` are given (``info.terrain_seed``: uneven ground is new every trial)."""
    from trmbrl.tasks.biped.env import SpringBipedEnv

    env = SpringBipedEnv(**config.env_options())
    if arrays is not None and "info.terrain_seed" in arrays:
        env.reset(options={"terrain_seed": int(np.asarray(arrays["info.terrain_seed"]).ravel()[0])})
    return env.model


def trial_metrics(log, n_before: int, view, config) -> tuple[dict, dict]:
    ex = log.extras
    dist = np.asarray(ex["distance"], dtype=np.float64)
    energy = np.asarray(ex["energy"], dtype=np.float64)
    phase = np.asarray(ex["phase"], dtype=np.int64)
    pred_total = np.full(len(dist), np.nan)
    if not log.exploration and view is not None:
        pred_total = np.array(
            [
                float(view.moments(np.concatenate([m, v]))[2])
                for m, v in zip(log.predicted_mean, log.predicted_var)
            ]
        )
    total = energy.sum(axis=1)
    n_after = n_before + log.steps
    metrics = {
        "distance": float(dist[-1]),
        "success": bool(dist[-1] >= config.goal_distance),
        "steps": int(log.steps),
        "sample_time": n_after * CONTROL_DT,
        "sample_time_start": n_before * CONTROL_DT,
        "ds_share": float(np.mean(phase == 0)),
        "exploration": bool(log.exploration),
        "plan_time_p50": float(np.median(log.plan_time)),
        "plan_time_p95": float(np.percentile(log.plan_time, 95)),
        "plan_iterations": float(np.mean(log.plan_iterations)),
        "energy_err_1step": float(np.sqrt(np.nanmean((pred_total - total) ** 2)))
        if np.isfinite(pred_total).any()
        else float("nan"),
    }
    if config.terrain_max_height > 0:  # the trial's ground, to draw it again (videos)
        metrics["terrain_seed"] = int(ex["terrain_seed"][0])
    if "v_peak" in ex:
        metrics["speed_segments"] = int(np.max(ex["speed_segment"])) + 1
    steps = {
        "t": np.asarray(ex["time"], dtype=np.float64),
        "distance": dist,
        "energy": energy,
        "energy_total": total,
        "energy_total_pred": pred_total,
        "phase": phase,
        "u": np.asarray(log.controls),
        "lo": np.asarray(log.lo),
        "hi": np.asarray(log.hi),
        "com_vx": np.asarray(ex["com_vel"], dtype=np.float64)[:, 0],
    }
    if "v_peak" in ex:
        steps["v_peak"] = np.asarray(ex["v_peak"], dtype=np.float64)
    return metrics, steps


def run_task(config: BipedRunConfig, seed: int):
    """The biped task and loop settings of one run of ``config`` with ``seed``."""
    from trmbrl.tasks.biped.task import make_biped

    loop = dataclasses.replace(config.loop, seed=seed)
    task = make_biped(
        state=config.state,
        space=config.space,
        iterations=config.iterations or None,
        wall_clock_s=config.wall_clock_s,
        holds=named_holds(config.holds),
        reset_noise=config.reset_noise,
        start=config.start,
        stall_s=config.stall_s,
        loop=loop,
        speeds=config.speeds,
        env_options=config.env_options(),
    )
    return task, loop


def _run_learning(config: BipedRunConfig, seed: int, rec: Recorder) -> None:
    from trmbrl.lab.checkpoint import loop_checkpointer, loop_resume
    from trmbrl.learning import learn
    from trmbrl.tasks.biped import objective as ob
    from trmbrl.tasks.biped.task import Refitter

    task, loop = run_task(config, seed)
    view = ob.EnergyView(config.state)
    budget = int(round(config.sample_budget_s / CONTROL_DT))
    resume, saved = loop_resume(rec, task.labels)  # a killed run goes on after its last trial
    n = int(saved.get("samples", 0))

    def on_trial_end(trial, log, models):
        nonlocal n
        metrics, steps = trial_metrics(log, n, view, config)
        crossed = n // MODEL_EVERY != (n + log.steps) // MODEL_EVERY
        n += log.steps
        arrays = {k: v for k, v in log.as_dict().items() if k != "info.qpos"}
        arrays.update(qpos=np.asarray(log.extras["qpos"]), dt=np.asarray(CONTROL_DT))
        # per-phase models (1-2 MB each) every 60 s of samples and after the last trial
        save = (crossed or n >= budget) and models
        rec.callback(trial, metrics, steps=steps, arrays=arrays, model=dict(models) if save else None)

    learn(
        task,
        loop,
        on_trial_end=on_trial_end,
        fit=Refitter(loop, config.refit_growth),
        stop=lambda trial, log: n >= budget,
        resume=resume,
        on_checkpoint=loop_checkpointer(rec, task.labels, lambda: {"samples": n}),
    )


#: Per-step env info a No pMPC trial saves (ours saves all of it): what the gait and failure
#: logs read (scripts/biped_gait_logs.py, biped_failures.py) and what ``trmbrl video`` replays.
NO_PMPC_LOGGED = ("phase", "energy", "foot_clearance", "target_energy", "com_vel", "terrain_seed", "qpos")


def _run_no_pmpc(config: BipedRunConfig, seed: int, rec: Recorder) -> None:
    """Fig. 4.9's "No pMPC": the theoretical velocities applied directly, same trials."""
    from trmbrl.tasks.biped.control import phase_action
    from trmbrl.tasks.biped.env import SpringBipedEnv
    from trmbrl.tasks.biped.oracle import theoretical
    from trmbrl.tasks.biped.speeds import SpeedScheduleWrapper
    from trmbrl.tasks.biped.task import StallRule

    holds = named_holds(config.holds)
    speeds, base = config.speeds, holds.scripted.gait
    options = config.env_options()
    if speeds != SpeedSchedule():
        options["gait"] = dataclasses.asdict(speeds.gait(speeds.speed(0)))
    env = SpringBipedEnv(reset_noise=config.reset_noise, start=config.start, **options)
    if speeds.alternates:
        env = SpeedScheduleWrapper(env, speeds)
    rng = np.random.default_rng(seed)
    stall = StallRule(config.stall_s)
    budget = int(round(config.sample_budget_s / CONTROL_DT))
    n, trial = 0, 0
    while n < budget:
        _, info = env.reset(seed=int(rng.integers(2**31)))
        rows = {k: [] for k in ("distance", "time", *NO_PMPC_LOGGED)}
        for _ in range(config.loop.max_steps):
            u = theoretical(info, info["phase"], speeds.gait(info.get("v_peak", speeds.speed(0)), base))
            _, _, term, trunc, info = env.step(phase_action(u, info, info["phase"], holds))
            for k in rows:
                if k in info:  # E* is in info only where the speed alternates
                    rows[k].append(np.asarray(info[k], dtype=np.float64))
            if term or trunc or stall(None, info):
                break
        k = len(rows["time"])
        dist = np.array(rows["distance"])
        arrays = {f"info.{key}": np.array(rows[key]) for key in NO_PMPC_LOGGED if key != "qpos" and rows[key]}
        arrays["info.phase"] = arrays["info.phase"].astype(np.int64)
        arrays["info.terrain_seed"] = arrays["info.terrain_seed"].astype(np.int64)
        arrays.update(qpos=np.array(rows["qpos"]), dt=np.asarray(CONTROL_DT))  # as ours saves them
        metrics = {
            "distance": float(dist[-1]),
            "success": bool(dist[-1] >= config.goal_distance),
            "steps": k,
            "sample_time": (n + k) * CONTROL_DT,
            "sample_time_start": n * CONTROL_DT,
            "ds_share": float(np.mean(np.array(rows["phase"]) == 0)),
            "exploration": False,
        }
        rec.callback(
            trial,
            metrics,
            steps={"t": np.array(rows["time"]), "distance": dist, "energy": np.array(rows["energy"])},
            arrays=arrays,
        )
        n += k
        trial += 1


def run_biped(config: BipedRunConfig, seed: int, rec: Recorder) -> dict:
    """Learn to walk from scratch with the given seed, recording every trial."""
    if config.space == "none":
        _run_no_pmpc(config, seed, rec)
    else:
        _run_learning(config, seed, rec)
    trials = rec.trials
    after = [t for t in trials if t["sample_time_start"] >= 120.0]
    return {
        "distance": trials[-1]["distance"],
        "success": trials[-1]["success"],
        "trials": len(trials),
        "best_distance": max(t["distance"] for t in trials),
        "success_after_120s": float(np.mean([t["success"] for t in after])) if after else float("nan"),
    }


#: Curve titles and axes of ``trmbrl plot`` (Figs. 4.7 and 4.9's quantities).
LABELS = (
    ("distance", "distance walked in the trial [m]"),
    ("energy_err_1step", "one-step model error of 1ᵀE, RMSE over the trial [J]"),
    ("ds_share", "share of the trial's steps in double support [-]"),
    ("sample_time", "samples collected by the end of the trial [s]"),
)
_PLOT = PlotSpec(
    metrics=("distance", "energy_err_1step", "ds_share"),
    time_column="sample_time",
    success_column="success",
    headline="distance",
    analysis=report_section,
    labels=LABELS,
)
REGISTRATION = dict(
    env_id=ENV_ID, mujoco_model=mujoco_model, plot=_PLOT, wall_clock_keys=("plan_time*",), default_seeds=30
)
register("fig4_7", BipedRunConfig, default_grid=("state=energy,tde2,standard",), **REGISTRATION)(run_biped)
register("fig4_9", BipedRunConfig, default_grid=("space=none,box,energy",), **REGISTRATION)(run_biped)


@dataclass(frozen=True)
class TimingConfig:
    """Settings of the Table 4.3 timing: per-iteration pMPC time for the three states."""

    samples: int = 400
    """Exploration steps used to fit each phase's model before timing."""
    plans: int = 40
    """Plans timed per state and phase (after one warm-up plan)."""
    iterations: int = 50
    """Iterations per timed plan (time per iteration = plan time / iterations)."""


@register(
    "table4_3",
    TimingConfig,
    env_id=ENV_ID,
    default_seeds=1,
    plot=PlotSpec(headline="ms_per_iteration_energy"),
    wall_clock_keys=("ms_*", "speedup_*"),
)
def run_timing(config: TimingConfig, seed: int, rec: Recorder) -> dict:
    """Time one pMPC iteration with the real losses, spaces and fitted per-phase models."""
    import jax
    import jax.numpy as jnp

    from trmbrl.learning import learn
    from trmbrl.learning.loop import default_fit
    from trmbrl.planning.pmpc import Belief
    from trmbrl.tasks.biped.task import make_biped

    out = {}
    for state in ("energy", "tde2", "standard"):
        loop = dataclasses.replace(
            BIPED_LOOP, seed=seed, trials=2, max_steps=config.samples, exploration_trials=1
        )
        task = make_biped(state=state, iterations=config.iterations, loop=loop)
        res = learn(task, loop, stop=lambda trial, log: trial >= 0)  # exploration only
        times = []
        for label, phase in task.phases.items():
            data = res.datasets[label]
            model = default_fit(loop)(data.inputs, data.targets, jax.random.key(seed))
            pmpc, space = phase.planner.pmpc, phase.space
            state0 = pmpc.init(jax.random.key(seed))
            xs = data.inputs[:, : data.inputs.shape[1] - phase.control_dim]
            for i in range(config.plans + 1):
                belief = Belief.observed(jnp.asarray(xs[i % len(xs)]))
                tic = time.perf_counter()
                sol = pmpc.plan(state0, belief, model, space, 0)
                jax.block_until_ready(sol)
                if i:  # the first plan compiles
                    times.append((time.perf_counter() - tic) / config.iterations)
        out[f"ms_per_iteration_{state}"] = 1e3 * float(np.median(times))
        out[f"ms_per_iteration_{state}_rsd"] = float(np.std(times) / np.mean(times))
    for state in ("energy", "tde2"):
        out[f"speedup_{state}"] = out["ms_per_iteration_standard"] / out[f"ms_per_iteration_{state}"]
    rec.log_trial(out)
    return out


__all__ = ["BipedRunConfig", "TimingConfig", "run_biped", "run_timing"]
