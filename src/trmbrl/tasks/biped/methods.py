"""How recorded biped runs group into the methods the claims compare (thesis §4.3.5, Figs. 4.7-4.13).

A run's :class:`Method` is what it compares, read from its ``config.json``: the control
space ("No pMPC", "standard pMPC", "ours"), the state, an explicit iteration count, the PD
holds and the start, and the condition it walks in (ground, v_p, goal, or a frozen cross
walk). Runs of one method pool, whatever sweep they came from; runs of two never do.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from trmbrl.lab import results as R

SPACE_NAMES = {"none": "No pMPC", "box": "standard pMPC", "energy": "ours"}
STATE_NAMES = {"energy": "", "tde2": "TDE2", "tde2-elastic": "TDE2-elastic", "standard": "standard-16"}


@dataclasses.dataclass(frozen=True, order=True)
class Method:
    """What a run compares: its space, state and iterations, under its holds and start."""

    holds: str = "fixed"
    start: str = "rest"
    space: str = "energy"
    state: str = "energy"
    iterations: int = 0  # 0: the state's 25 ms budget (43 / 30 / 25)
    goal: float = 20.0  # success distance [m] (Figs. 4.12: 10, 4.13: 30)
    terrain: float = 0.0  # largest ground height [m]; 0: flat
    speed: str = "0.4"  # v_p [m/s], "alternating", or "0.3->0.7" for a cross walk

    @classmethod
    def of(cls, config: dict) -> Method:
        from trmbrl.tasks.biped.task import ITERATIONS

        state = config.get("state", "energy")
        it = int(config.get("iterations", 0))
        space = config.get("space", "energy")
        speed = str(config.get("speed", "0.4"))
        if "learnt_at" in config:  # a cross walk (robustness.CrossConfig)
            a = config["learnt_at"]
            speed = f"{a}->{'0.7' if a == '0.3' else '0.3'}"
        return cls(
            holds=config.get("holds", "fixed"),
            start=config.get("start", "rest"),
            space=space,
            state=state,
            iterations=0 if space == "none" or it == ITERATIONS.get(state) else it,
            goal=float(config.get("goal_distance", 30.0 if "learnt_at" in config else 20.0)),
            terrain=float(config.get("terrain_max_height", 0.0)),
            speed=speed,
        )

    @property
    def flat_default(self) -> bool:
        """Flat ground, v_p = 0.4 m/s and 20 m walks: Figs. 4.7 and 4.9's conditions."""
        return self.goal == 20.0 and self.terrain == 0.0 and self.speed == "0.4"

    @property
    def context(self) -> tuple[str, str]:
        return self.holds, self.start

    @property
    def label(self) -> str:
        """A readable name (module docstring)."""
        extras = [STATE_NAMES.get(self.state, self.state) if self.space != "none" else ""]
        if self.iterations:
            extras.append(f"{self.iterations} it")
        if self.terrain:
            extras.append(f"terrain 0-{self.terrain * 1000:g} mm")
        if "->" in self.speed:
            extras.append("learnt at {} m/s, walks at {} m/s".format(*self.speed.split("->")))
        elif self.speed != "0.4":
            extras.append("alternating v_p" if self.speed == "alternating" else f"v_p {self.speed} m/s")
        if self.goal != 20.0:
            extras.append(f"{self.goal:g} m")
        if self.holds != "fixed":
            extras.append(f"holds={self.holds}")
        if self.start != "rest":
            extras.append(f"start={self.start}")
        extras = [e for e in extras if e]
        name = SPACE_NAMES.get(self.space, self.space)
        return name + (f" ({', '.join(extras)})" if extras else "")


@dataclasses.dataclass(frozen=True)
class Run:
    """One recorded run: its seed, trial rows and directory."""

    seed: int
    trials: list[dict]
    path: Path
    budget_s: float


def collect(run_dirs) -> dict[Method, list[Run]]:
    """Runs with trials grouped by method; per (method, seed) the run with the largest
    sample budget (e.g. a 480 s run over a 120 s development run of the same seed).

    A run still running (or failed) is left out, with a warning: its partial table would
    count as a seed whose late trials never came. Runs without a ``meta.json`` (written
    outside the runner) are taken as they are."""
    groups: dict[Method, dict[int, Run]] = {}
    for path in run_dirs:
        table = Path(path) / R.TRIALS
        if not table.exists():
            continue
        if (status := R.run_status(path)) not in ("done", "missing"):
            warnings.warn(f"{path}: left out of the claims, its status is {status!r}", stacklevel=2)
            continue
        cfg = R.read_json(Path(path) / R.CONFIG)
        rows = pq.read_table(table).to_pylist()
        if not rows:
            continue
        seed, config = int(cfg["seed"]), cfg["config"]
        run = Run(seed, rows, Path(path), float(config.get("sample_budget_s", 480.0)))
        kept = groups.setdefault(Method.of(config), {})
        if seed not in kept or run.budget_s > kept[seed].budget_s:
            kept[seed] = run
    return {k: [v[s] for s in sorted(v)] for k, v in sorted(groups.items())}


def late_learnt_trials(run: Run, after_s: float):
    """Yield (trial row, saved arrays) for each learnt trial of ``run`` that started after
    ``after_s`` s of samples and saved its arrays (No pMPC runs recorded before session 20 saved none)."""
    for t in run.trials:
        if t["sample_time_start"] < after_s or t.get("exploration", False):
            continue
        path = run.path / R.ARRAYS_DIR / f"{R.trial_name(int(t['trial']))}.npz"
        if path.exists():
            with np.load(path) as saved:
                yield t, {k: saved[k] for k in saved.files}


__all__ = ["SPACE_NAMES", "STATE_NAMES", "Method", "Run", "collect", "late_learnt_trials"]
