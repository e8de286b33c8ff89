"""Park a sweep's unfinished runs in the repository, so that another machine resumes them.

``runs/`` is not committed, and a sitting's machine need not outlive it: a 2 h biped run
killed at 1.5 h by a sitting's end is lost with the machine, however well it checkpointed.
``park`` copies each unfinished run that has an intact trial checkpoint
(:mod:`trmbrl.lab.checkpoint`) under OUT: its config, meta and lock, the newest checkpoint
and the trial files that checkpoint holds (≈ 3 MB for a biped run), nothing written after
it. ``restore`` copies them back into a sweep directory, where the same ``trmbrl sweep
... --out`` resumes each after its last checkpoint, as if it had been killed there.

Stop the sweep before parking (``kill -STOP`` its process group, or end it): a checkpoint
renamed into place while it is copied would not be the one listed. Usage::

    python scripts/park_runs.py park runs/fig4_12 docs/results/biped/robustness/parked/fig4_12
    python scripts/park_runs.py restore docs/results/biped/robustness/parked/fig4_12 runs/fig4_12

Restore never overwrites: a run directory that already exists in the sweep is left as it
is (it may hold newer work), and is named in the output. Delete a parked run once its run
has finished and landed.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from trmbrl.lab import checkpoint as checkpoints
from trmbrl.lab import results as R
from trmbrl.lab import store


class ParkError(R.ResultsError):
    """A parked copy does not check out as a resumable run."""


def _run_dirs(sweep: Path) -> list[Path]:
    return sorted(p.parent for p in (sweep / "runs").glob("**/" + R.META))


def _copy(src_root: Path, dest_root: Path, names: list[str]) -> None:
    for name in names:
        (dest_root / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src_root / name, dest_root / name)


def park_run(run: Path, dest: Path) -> int | None:
    """Copy the unfinished ``run``'s resumable state to ``dest``; the trials its checkpoint
    holds, or None (finished, never checkpointed, or a broken checkpoint: nothing copied)."""
    if R.run_status(run) != "running":
        return None
    resume = checkpoints.latest(run)
    if resume is None:
        return None
    own = [p.relative_to(run).as_posix() for p in sorted(resume.directory.iterdir()) if p.is_file()]
    names = [R.CONFIG, R.META, *sorted(resume.files), *own]
    names += [store.LOCK] if (run / store.LOCK).exists() else []
    if dest.exists():  # an older parking of the same run: this one supersedes it
        if checkpoints.latest(dest) is None:
            raise ParkError(f"{dest} exists and is not a parked run; choose another OUT")
        shutil.rmtree(dest)
    _copy(run, dest, names)
    parked = checkpoints.latest(dest)
    if parked is None or parked.n_trials != resume.n_trials:
        raise ParkError(f"the parked copy {dest} does not check out; the run stays in {run}")
    return resume.n_trials


def park(sweep: Path, out: Path) -> dict[str, int]:
    """Park every resumable unfinished run of ``sweep`` under ``out``: ``{run: trials}``."""
    parked = {}
    for run in _run_dirs(sweep):
        rel = run.relative_to(sweep)
        trials = park_run(run, out / rel)
        if trials is not None:
            parked[rel.as_posix()] = trials
    if parked and (sweep / R.SWEEP).exists():
        shutil.copy2(sweep / R.SWEEP, out / R.SWEEP)
    return parked


def restore(out: Path, sweep: Path) -> tuple[dict[str, int], list[str]]:
    """Copy the parked runs of ``out`` into ``sweep``: (``{run: trials}`` restored, runs
    left alone because the sweep already holds them)."""
    if not (out / "runs").is_dir():
        raise ParkError(f"{out} holds no parked runs (no {out / 'runs'} folder)")
    restored, kept = {}, []
    for parked in _run_dirs(out):
        rel = parked.relative_to(out)
        resume = checkpoints.latest(parked)
        if resume is None:
            raise ParkError(f"the parked run {parked} has no intact checkpoint")
        if (sweep / rel).exists():
            kept.append(rel.as_posix())
            continue
        shutil.copytree(parked, sweep / rel)
        restored[rel.as_posix()] = resume.n_trials
    if (out / R.SWEEP).exists() and not (sweep / R.SWEEP).exists():
        shutil.copy2(out / R.SWEEP, sweep / R.SWEEP)
    return restored, kept


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("park", help="copy a sweep's unfinished runs to OUT")
    p.add_argument("sweep", type=Path)
    p.add_argument("out", type=Path)
    r = sub.add_parser("restore", help="copy parked runs back into a sweep")
    r.add_argument("out", type=Path)
    r.add_argument("sweep", type=Path)
    args = ap.parse_args(argv)
    if args.command == "park":
        parked = park(args.sweep, args.out)
        for run, trials in parked.items():
            print(f"parked {run} after {trials} trials")
        print(f"{len(parked)} unfinished runs parked in {args.out}")
        return
    restored, kept = restore(args.out, args.sweep)
    for run, trials in restored.items():
        print(f"restored {run} (resumes after trial {trials})")
    for run in kept:
        print(f"left alone {run}: the sweep already holds it")


if __name__ == "__main__":
    main()
