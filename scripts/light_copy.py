"""Copy a sweep's finished runs without their arrays: config, meta and the trial table.

The light copy is what ``docs/results/`` keeps (≈ 10 KB per run instead of ≈ 9 MB): the
claims and the per-trial curves (``trmbrl plot``) read only these files, so a sweep that
outlives a sitting can be committed run by run and finished later with ``--seed-start``.

Usage::

    python scripts/light_copy.py runs/bowl_fig3_6 docs/results/mixing/bowl_fig3_6
    python scripts/light_copy.py runs/fig4_13 docs/results/biped/robustness/fig4_13 --final-models

``--final-models`` also keeps the models saved after each run's last trial (≈ 2.4 MB for
a biped run: two per-phase models), so that ``cross`` can walk them in a later sitting,
after ``runs/`` is gone;
``--models-of SETTING`` (repeatable) keeps them only for those settings' runs
(``--models-of speed=0.3 --models-of speed=0.7``: cross walks no alternating model).

Copying several sweeps of one experiment into the same ``out`` (a run resumed in its own
sweep directory, say) keeps one ``sweep.json``: the seeds are merged when the grids agree,
and the first one is kept when they do not (each run's config.json holds its setting).
"""

from __future__ import annotations

import argparse
import shutil
from collections.abc import Sequence
from pathlib import Path

from trmbrl.lab import results as R

KEPT = (R.CONFIG, R.META, R.TRIALS)


def light_copy(
    sweep: Path, out: Path, final_models: bool = False, models_of: Sequence[str] | None = None
) -> list[Path]:
    """Copy each finished run's kept files under ``out/runs/...`` (and, with
    ``final_models``, its newest models, for the settings in ``models_of`` if given);
    returns the copied runs."""
    if (sweep / R.SWEEP).exists() and (out / R.SWEEP).exists():
        check_same_experiment(sweep / R.SWEEP, out / R.SWEEP)  # before any run is copied
    copied = []
    for run in R.finished_runs([sweep]):
        dest = out / run.relative_to(sweep)
        dest.mkdir(parents=True, exist_ok=True)
        for name in KEPT:
            shutil.copy2(run / name, dest / name)
        keep = final_models and (models_of is None or run.parent.name in models_of)
        for model in R.newest_model_files(run)[1] if keep else []:
            (dest / R.MODELS_DIR).mkdir(exist_ok=True)
            shutil.copy2(model, dest / R.MODELS_DIR / model.name)
        copied.append(dest)
    if (sweep / R.SWEEP).exists():
        out.mkdir(parents=True, exist_ok=True)  # no finished run may have made it
        note = copy_spec(sweep / R.SWEEP, out / R.SWEEP)
        if note:
            print(note)
    return copied


def check_same_experiment(src: Path, dst: Path) -> dict:
    """``dst``'s sweep.json, if it is a sweep of ``src``'s experiment; else ResultsError."""
    old, new = R.read_json(dst), R.read_json(src)
    if old.get("experiment") != new.get("experiment"):
        raise R.ResultsError(
            f"{dst} is a sweep of {old.get('experiment')!r}, not of {new.get('experiment')!r} "
            f"as {src}; copy into another directory"
        )
    return old


def copy_spec(src: Path, dst: Path) -> str | None:
    """Write ``src`` (a sweep.json) to ``dst``, merged with the one already there; returns
    a note when ``dst`` is kept as it was."""
    new = R.read_json(src)
    if not dst.exists():
        R.atomic_write_json(dst, new)
        return None
    old = check_same_experiment(src, dst)
    if (old.get("grid"), old.get("base")) != (new.get("grid"), new.get("base")):
        return f"kept {dst}: {src} has another grid or base ({new.get('grid')} vs {old.get('grid')})"
    seeds = sorted(set(old.get("seeds", [])) | set(new.get("seeds", [])))
    invocations = new.get("invocations", [])
    invocations = [i for i in old.get("invocations", []) if i not in invocations] + invocations
    created = min(filter(None, (old.get("created"), new.get("created"))), default=None)
    R.atomic_write_json(dst, dict(new, seeds=seeds, invocations=invocations, created=created))
    return None


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--final-models", action="store_true", help="keep each run's newest models")
    ap.add_argument("--models-of", action="append", metavar="SETTING", help="only these settings' models")
    args = ap.parse_args(argv)
    if args.models_of and not args.final_models:
        ap.error("--models-of needs --final-models")
    try:
        runs = light_copy(args.sweep, args.out, args.final_models, args.models_of)
    except R.ResultsError as exc:
        raise SystemExit(f"light_copy: {exc}") from None
    print(f"{len(runs)} finished runs copied to {args.out}")


if __name__ == "__main__":
    main()
