"""``fig4_12``, ``fig4_13``, ``cross``: the learnt walker off its training conditions (§4.3.5).

The same learning framework and settings as Figs. 4.7/4.9 (thesis line 1073), with:

* **Fig. 4.12**: uneven ground of U(0, 10 mm) and U(0, 15 mm) patches, a new terrain for
  every trial (the robot never sees its ground twice), success = a 10 m walk.
* **Fig. 4.13**: peak CoM speed v_p = 0.3 and 0.7 m/s (E* of Eq. 4.28), and an
  alternating mode that switches between them at the first DS past each 5 m mark
  (:mod:`.speeds`); success = a 30 m walk. A trial may last 120 s (4,800 steps) instead
  of 60 s: v_p is the speed at the stride's apex, and u* alone at v_p = 0.3 walked
  0.61 m/s on average (robustness/README.md), so 30 m takes about 50 s, slower learnt
  walks longer.
* **Cross-performing** (``cross``): the final per-phase models of every ``fig4_13`` run
  learnt at one speed walk ``walks`` trials at the other, frozen (nothing is refit).

Everything else (H = 3, n = 1, the energy-aware space, the 480 s sample budget, the holds
and the iterations) is Fig. 4.9's "ours".
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.lab.config import config_from_dict
from trmbrl.lab.recorder import Recorder
from trmbrl.lab.registry import register
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.biped.experiments import (
    CONTROL_DT,
    REGISTRATION,
    BipedRunConfig,
    run_biped,
    run_task,
    trial_metrics,
)
from trmbrl.tasks.biped.speeds import FIG4_13_SPEEDS
from trmbrl.tasks.biped.task import BIPED_LOOP

#: A trial may last this long in Fig. 4.13 (120 s: 30 m with room at v_p = 0.3) [steps of 25 ms].
SPEED_TRIAL_STEPS = 4800


@dataclass(frozen=True)
class TerrainRunConfig(BipedRunConfig):
    """Fig. 4.12: ours learning on unseen uneven ground."""

    goal_distance: float = 10.0
    """A trial succeeds, and ends, when the hip has walked this far [m] (Fig. 4.12: 10 m)."""
    terrain_max_height: float = 0.010
    """Uneven ground of U(0, this) [m] patches, drawn anew for every trial (0.010 and 0.015)."""


@dataclass(frozen=True)
class SpeedRunConfig(BipedRunConfig):
    """Fig. 4.13: ours learning to walk at another, or an alternating, speed."""

    goal_distance: float = 30.0
    """A trial succeeds, and ends, when the hip has walked this far [m] (Fig. 4.13: 30 m)."""
    speed: str = "0.3"
    """Peak CoM speed v_p [m/s]: "0.3", "0.7" or "alternating" (Fig. 4.13)."""
    loop: LoopConfig = dataclasses.replace(BIPED_LOOP, max_steps=SPEED_TRIAL_STEPS)
    """Algorithm 1 settings; a trial lasts up to 120 s, so that 30 m fits at 0.3 m/s."""


def run_condition(config: BipedRunConfig, seed: int, rec: Recorder) -> dict:
    """Learn to walk from scratch under this run's ground and speed (``run_biped``)."""
    return run_biped(config, seed, rec)


_TERRAINS, _SPEEDS = ("terrain_max_height=0.01,0.015",), ("speed=0.3,0.7,alternating",)
register("fig4_12", TerrainRunConfig, default_grid=_TERRAINS, **REGISTRATION)(run_condition)
register("fig4_13", SpeedRunConfig, default_grid=_SPEEDS, **REGISTRATION)(run_condition)


def final_models(run_dir: Path) -> tuple[int, dict]:
    """The trial index and phase -> LGM-FF of a biped run's newest per-phase model files."""
    from trmbrl.models import LGMFF

    trial, files = R.newest_model_files(run_dir)
    if not any(f.name.endswith("_DS.npz") for f in files):
        raise ConfigError(f"{run_dir} holds no per-phase models (models/trial_XXX_DS.npz)")
    return trial, {p: R.load_model(run_dir, trial, LGMFF, phase=p) for p in ("DS", "SS")}


@dataclass(frozen=True)
class CrossConfig:
    """Cross-performing (Fig. 4.13): frozen models learnt at one speed walk at the other."""

    source: str = "runs/fig4_13"
    """The ``fig4_13`` sweep whose ``speed=<learnt_at>/seed_<seed>`` runs supply the models."""
    learnt_at: Literal["0.3", "0.7"] = "0.3"
    """v_p the models were learnt at [m/s]; they walk at the other of 0.3 and 0.7."""
    walks: int = 5
    """Frozen walks per model (thesis: five)."""

    def __post_init__(self):
        if self.walks < 1:
            raise ConfigError(f"walks must be >= 1, got {self.walks!r}")

    @property
    def walk_at(self) -> str:
        a, b = (f"{v:g}" for v in FIG4_13_SPEEDS)
        return b if self.learnt_at == a else a


def learnt_run(config: CrossConfig, seed: int) -> tuple[Path, SpeedRunConfig]:
    """The source run of ``seed`` and its learning config (state, space, holds, ...)."""
    run = Path(config.source) / "runs" / f"speed={config.learnt_at}" / f"seed_{seed:03d}"
    if not (run / R.CONFIG).exists():
        raise ConfigError(
            f"no fig4_13 run at {run} (source={config.source!r}, learnt_at={config.learnt_at!r})"
        )
    saved = json.loads((run / R.CONFIG).read_text())["config"]
    learnt = config_from_dict(SpeedRunConfig, saved, where=str(run / R.CONFIG))
    if learnt.speed != config.learnt_at:
        raise ConfigError(f"{run} was learnt at speed {learnt.speed!r}, not {config.learnt_at!r}")
    return run, learnt


@register("cross", CrossConfig, default_grid=("learnt_at=0.3,0.7",), **REGISTRATION)
def run_cross(config: CrossConfig, seed: int, rec: Recorder) -> dict:
    """Walk the final models of ``seed``'s run learnt at ``learnt_at`` at the other speed."""
    import jax

    from trmbrl.learning import planning_models, run_trial
    from trmbrl.tasks.biped import objective as ob

    run, learnt = learnt_run(config, seed)
    trial, models = final_models(run)
    walking = dataclasses.replace(learnt, speed=config.walk_at)
    task, loop = run_task(walking, seed)
    spaces = {label: phase.space for label, phase in task.phases.items()}
    planning = planning_models(models, loop)
    # the samples that trained the models: those before the trial they controlled, which
    # is every walk's "sample time before the trial" (no walk adds any)
    learnt_trials = R.load_trials(run)
    rows = np.flatnonzero(np.asarray(learnt_trials["trial"]) == trial)
    if not len(rows):
        raise ConfigError(f"{run}/{R.TRIALS} has no row for trial {trial}, whose models it saved")
    n_trained = int(round(float(learnt_trials["sample_time_start"][rows[0]]) / CONTROL_DT))
    view, rng, key = ob.EnergyView(walking.state), np.random.default_rng(seed), jax.random.key(seed)
    for walk in range(config.walks):
        key, k_plan = jax.random.split(key)
        log = run_trial(task, planning, spaces, {}, trial=walk + 1, config=loop, key=k_plan, rng=rng)
        metrics, steps = trial_metrics(log, n_trained, view, walking)
        rec.callback(walk, {**metrics, "models_after_trial": trial}, steps=steps)
    trials = rec.trials
    return {
        "mean_distance": float(np.mean([t["distance"] for t in trials])),
        "success_rate": float(np.mean([t["success"] for t in trials])),
        "walks": len(trials),
        "models_after_trial": trial,
    }


__all__ = [
    "CrossConfig",
    "SpeedRunConfig",
    "TerrainRunConfig",
    "final_models",
    "learnt_run",
    "run_condition",
    "run_cross",
]
