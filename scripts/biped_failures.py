"""Where and how the learnt biped fails: end distance and end reason of late trials (issue 12).

For the trials that started after ``--after`` s of samples (the 97.1 % claim's trials), per
method (grouped as ``trmbrl.tasks.biped.claims`` groups them, so holds and starts never
pool), this counts the failed trials by the distance they reached (< 1 m, backward ones
included, 1–2 m, 2–5 m, 5–10 m, 10–20 m, ≥ 20 m for Fig. 4.13's 30 m walks) and, where a
run saved its trial arrays (the learners do, and No pMPC since session 20), by the end reason of
§4.3.4 read from the last step: "fall" (hip P_z ≤ 0.35 m), "backward" (Ṗ_x ≤ −0.75 m/s),
otherwise "stall" (our 10 s rule) or the step cap. A start
failure (within 1 m, the first strides from rest) and a failure in mid-walk point to
different causes: the thesis does not say how a trial starts.

Usage::

    python scripts/biped_failures.py runs/fig4_9_walk runs/fig4_9_walk_moving --after 120 \\
        --out docs/results/biped/fig4_9_walk

Prints one table and writes ``<out>/failures.json`` (atomically) when ``--out`` is given.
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
from trmbrl.tasks.biped.config import SpringBipedConfig

# every failure falls in one bin: a walk that ended behind its start is "< 1 m"
EDGES = (-np.inf, 1.0, 2.0, 5.0, 10.0, 20.0, np.inf)
BINS = tuple(zip(EDGES[:-1], EDGES[1:]))

REASONS = ("fall", "backward", "stall or cap", "unknown")


def bin_name(lo: float, hi: float) -> str:
    if lo == -np.inf:
        return f"< {hi:g} m"
    return f"≥ {lo:g} m" if hi == np.inf else f"{lo:g}-{hi:g} m"


def end_reason(arrays: dict, cfg: SpringBipedConfig) -> str:
    """§4.3.4's reason from a failed trial's last step (qpos[1] is the hip height P_z)."""
    if "qpos" not in arrays or "info.com_vel" not in arrays:
        return "unknown"
    if arrays["qpos"][-1, 1] <= cfg.fall_height:
        return "fall"
    if arrays["info.com_vel"][-1, 0] <= cfg.backward_velocity:
        return "backward"
    return "stall or cap"


def method_failures(runs: list[C.Run], after_s: float) -> dict:
    """The late trials of one method's runs: their count, failures by distance and reason."""
    cfg = SpringBipedConfig()
    dist, reasons, n = [], [], 0
    for run in runs:
        for t in run.trials:
            if t["sample_time_start"] < after_s or t.get("exploration", False):
                continue
            n += 1
            if t["success"]:
                continue
            dist.append(float(t["distance"]))
            path = run.path / "arrays" / f"{R.trial_name(int(t['trial']))}.npz"
            reasons.append(end_reason(dict(np.load(path)), cfg) if path.exists() else "unknown")
    dist_a = np.asarray(dist)
    by_distance = {bin_name(lo, hi): int(((dist_a >= lo) & (dist_a < hi)).sum()) for lo, hi in BINS}
    return {
        "seeds": [r.seed for r in runs],
        "trials": n,
        "failures": len(dist),
        "by_distance": by_distance,
        "by_reason": {r: reasons.count(r) for r in REASONS},
        "median_failure_distance": float(np.median(dist_a)) if dist else float("nan"),
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+", type=Path, help="sweep or run directories")
    ap.add_argument("--after", type=float, default=C.CLAIM_AFTER_S, help="samples before a trial [s]")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    runs = R.finished_runs(args.dirs)
    result = {m.label: method_failures(v, args.after) for m, v in C.collect(runs).items()}
    table = Table(title=f"Failed trials started after {args.after:g} s of samples")
    ended = [f"ended {bin_name(lo, hi)}" for lo, hi in BINS]
    for col in ("method", "seeds", "trials", "failed", *ended, *REASONS):
        table.add_column(escape(col))
    for label, r in result.items():
        table.add_row(
            label,
            str(len(r["seeds"])),
            str(r["trials"]),
            str(r["failures"]),
            *(str(v) for v in r["by_distance"].values()),
            *(str(v) for v in r["by_reason"].values()),
        )
    Console(width=200).print(table)
    if args.out is not None:
        R.atomic_write_json(args.out / "failures.json", {"after_s": args.after, "methods": result})
    return result


if __name__ == "__main__":
    main()
