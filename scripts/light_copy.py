"""Copy a sweep's finished runs without their arrays: config, meta and the trial table.

The light copy is what ``docs/results/`` keeps (≈ 10 KB per run instead of ≈ 9 MB): the
claims and the per-trial curves (``trmbrl plot``) read only these files, so a sweep that
outlives a sitting can be committed run by run and finished later with ``--seed-start``.

Usage::

    python scripts/light_copy.py runs/bowl_fig3_6 docs/results/mixing/bowl_fig3_6
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from trmbrl.lab import results as R

KEPT = (R.CONFIG, R.META, R.TRIALS)


def light_copy(sweep: Path, out: Path) -> list[Path]:
    """Copy each finished run's kept files under ``out/runs/...``; returns the copied runs."""
    copied = []
    for run in R.find_runs(sweep):
        meta = R.read_json(run / R.META) if (run / R.META).exists() else {}
        if meta.get("status") != "done":
            continue
        dest = out / run.relative_to(sweep)
        dest.mkdir(parents=True, exist_ok=True)
        for name in KEPT:
            shutil.copy2(run / name, dest / name)
        copied.append(dest)
    if (sweep / R.SWEEP).exists():
        out.mkdir(parents=True, exist_ok=True)  # no finished run may have made it
        shutil.copy2(sweep / R.SWEEP, out / R.SWEEP)
    return copied


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("out", type=Path)
    args = ap.parse_args(argv)
    runs = light_copy(args.sweep, args.out)
    print(f"{len(runs)} finished runs copied to {args.out}")


if __name__ == "__main__":
    main()
