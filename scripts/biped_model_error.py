"""The learnt models' one-step error on the quantity the DS loss reads, per method.

For every finished biped run, the trials started after ``--after`` s of samples (120 s):
the per-trial RMSE of the phase model's one-step prediction of 1ᵀE [J]
(``energy_err_1step``, predicted at t, measured at t+1), its median per seed, and the
spread of those medians over seeds; the DS share of steps and the median plan time too.
Fig. 4.7 asks whether the 9-dim energy state learns at least as well as the 13- and 16-dim
ones; this says how well each state's model predicts what its DS loss reads.

Usage::

    python scripts/biped_model_error.py runs/fig4_7_walk "runs/fig4_9_walk/runs/space=energy" \
        --out docs/results/biped/fig4_7_walk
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


def method_errors(runs: list[C.Run], after_s: float) -> dict:
    """Per-seed medians over the late trials, and their spread over seeds."""
    per_seed = {}
    for run in runs:
        late = [t for t in run.trials if t.get("sample_time_start", 0.0) >= after_s]
        late = [t for t in late if not t.get("exploration")]
        err = np.array([t.get("energy_err_1step", np.nan) for t in late], dtype=np.float64)
        if not np.isfinite(err).any():
            continue
        per_seed[run.seed] = {
            "trials": len(late),
            "energy_err_1step_median_J": float(np.nanmedian(err)),
            "ds_share": float(np.mean([t["ds_share"] for t in late])),
            "plan_time_p50_ms": float(1e3 * np.median([t["plan_time_p50"] for t in late])),
        }
    med = np.array([s["energy_err_1step_median_J"] for s in per_seed.values()])
    return {
        "seeds": sorted(per_seed),
        "per_seed": per_seed,
        "energy_err_1step_J": {
            "median": float(np.median(med)) if len(med) else float("nan"),
            "min": float(med.min()) if len(med) else float("nan"),
            "max": float(med.max()) if len(med) else float("nan"),
        },
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+", type=Path, help="sweep or run directories")
    ap.add_argument("--after", type=float, default=C.CLAIM_AFTER_S, help="samples before a trial [s]")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    runs = R.finished_runs(args.dirs)
    result = {m.label: method_errors(v, args.after) for m, v in C.collect(runs).items() if m.space != "none"}
    table = Table(title=f"One-step 1ᵀE model error, trials started after {args.after:g} s of samples")
    columns = ("method", "seeds", "median over seeds [J]", "range of seed medians [J]")
    columns += ("DS share", "plan p50 [ms]")
    for col in columns:
        table.add_column(escape(col))
    for label, r in result.items():
        e, s = r["energy_err_1step_J"], list(r["per_seed"].values())
        table.add_row(
            label,
            str(len(r["seeds"])),
            f"{e['median']:.3f}",
            f"{e['min']:.3f}-{e['max']:.3f}",
            f"{np.mean([x['ds_share'] for x in s]):.3f}" if s else "-",
            f"{np.median([x['plan_time_p50_ms'] for x in s]):.1f}" if s else "-",
        )
    Console().print(table)
    if args.out is not None:
        R.atomic_write_json(args.out / "model_error.json", {"after_s": args.after, "methods": result})
    return result


if __name__ == "__main__":
    main()
