"""What goes wrong in a learnt walk, read from its logs: phase timings, energy tracking, foot clearance.

For the trials that started after ``--after`` s of samples, per method (grouped as
``trmbrl.tasks.biped.claims`` groups them: ours' learnt trials, and No pMPC's, which apply u*
alone and, since session 20, save the arrays read here), split into walks that reached their
goal and walks that did not, from each trial's saved arrays:

* **phase timings**: the mean duration of a double and of a single support [s];
* **energy tracking**: |1ᵀE − E*| at the last step of each DS, after the kick that should
  deliver E* (Eq. 4.28; E* per step from ``info.target_energy`` when the speed alternates,
  else from the run's v_p) [J], and its signed median (> 0: the kick overshoots E*);
* **foot clearance**: per SS, the highest the swing foot rises over the ground below it
  (``info.foot_clearance``, the larger of the two feet: the support foot is on the ground)
  [m]; a low swing over uneven ground scuffs. Runs recorded before the clearance was
  logged report none.

Usage::

    python scripts/biped_gait_logs.py runs/fig4_12 "runs/fig4_9_walk/runs/space=energy" \
        --out docs/results/biped/robustness

Prints one table and writes ``<out>/gait_logs.json`` (atomically) when ``--out`` is given.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.lab import results as R
from trmbrl.tasks.biped import claims as C
from trmbrl.tasks.biped.gait import target_energy
from trmbrl.tasks.biped.phases import DS, SS
from trmbrl.tasks.biped.speeds import SpeedSchedule

CONTROL_DT = 0.025


def _runs_of(phase: np.ndarray, which: int) -> list[np.ndarray]:
    idx = np.flatnonzero(phase == which)
    return np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if len(idx) else []


def trial_logs(arrays: dict, e_star: float) -> dict:
    """One trial's phase durations [s], DS-end energy errors [J] and SS swing clearances [m]."""
    phase = np.asarray(arrays["info.phase"])
    total = np.asarray(arrays["info.energy"], dtype=np.float64).sum(axis=1)
    target = np.asarray(arrays.get("info.target_energy", np.full(len(phase), e_star)), dtype=np.float64)
    ds, ss = _runs_of(phase, DS), _runs_of(phase, SS)
    out = {
        "ds_s": [len(r) * CONTROL_DT for r in ds],
        "ss_s": [len(r) * CONTROL_DT for r in ss],
        "ds_end_energy_error_J": [float(abs(total[r[-1]] - target[r[-1]])) for r in ds],
        "ds_end_energy_excess_J": [float(total[r[-1]] - target[r[-1]]) for r in ds],
        "swing_clearance_m": [],
    }
    if "info.foot_clearance" in arrays:
        clear = np.asarray(arrays["info.foot_clearance"], dtype=np.float64)
        out["swing_clearance_m"] = [float(clear[r].max(axis=1).max()) for r in ss]
    return out


def _median(values: list) -> float:
    return float(np.median(values)) if len(values) else float("nan")


def method_logs(runs: list[C.Run], after_s: float) -> dict:
    """Medians over the late learnt trials of one method, for walks that reached the goal and not."""
    pooled = {
        k: {
            "trials": 0,
            "ds_s": [],
            "ss_s": [],
            "ds_end_energy_error_J": [],
            "ds_end_energy_excess_J": [],
            "swing_clearance_m": [],
        }
        for k in ("reached", "failed")
    }
    for run in runs:
        cfg = R.read_json(run.path / R.CONFIG)["config"]
        schedule = SpeedSchedule.parse(str(cfg.get("speed", "0.4")))
        e_star = target_energy(schedule.gait(schedule.speed(0)))
        for t, arrays in C.late_learnt_trials(run, after_s):
            logs = trial_logs(arrays, e_star)
            group = pooled["reached" if t["success"] else "failed"]
            group["trials"] += 1
            for key, values in logs.items():
                group[key] += values
    return {
        "seeds": [r.seed for r in runs],
        **{
            k: {"trials": g["trials"], **{f"median_{n}": _median(v) for n, v in g.items() if n != "trials"}}
            for k, g in pooled.items()
        },
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+", type=Path, help="sweep or run directories")
    ap.add_argument("--after", type=float, default=C.CLAIM_AFTER_S, help="samples before a trial [s]")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    runs = R.finished_runs(args.dirs)
    result = {m.label: method_logs(v, args.after) for m, v in C.collect(runs).items()}
    # No pMPC runs recorded before session 20 saved no arrays: they have nothing to show
    result = {k: r for k, r in result.items() if r["reached"]["trials"] + r["failed"]["trials"]}
    title = (
        f"Trials started after {args.after:g} s of samples (ours: planned with a model; No pMPC: u* alone)"
    )
    table = Table(title=f"{title}: medians")
    for col in (
        "method",
        "walks",
        "trials",
        "DS [s]",
        "SS [s]",
        "DS-end |1ᵀE − E*| [J]",
        "DS-end 1ᵀE − E* [J]",
        "swing clearance [mm]",
    ):
        table.add_column(escape(col))
    for label, r in result.items():
        for k in ("reached", "failed"):
            g = r[k]
            table.add_row(
                label,
                k,
                str(g["trials"]),
                f"{g['median_ds_s']:.3f}",
                f"{g['median_ss_s']:.3f}",
                f"{g['median_ds_end_energy_error_J']:.2f}",
                f"{g['median_ds_end_energy_excess_J']:+.2f}",
                f"{1e3 * g['median_swing_clearance_m']:.1f}",
            )
    Console().print(table)
    if args.out is not None:
        R.atomic_write_json(args.out / "gait_logs.json", {"after_s": args.after, "methods": result})
    return result


if __name__ == "__main__":
    main()
