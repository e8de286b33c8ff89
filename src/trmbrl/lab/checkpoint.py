"""Trial-level checkpoints: a killed run resumes after its last finished trial.

A long run (a biped run is 40-60 min on a slow core) that is killed, by a sitting's end or
a pre-empted cluster node, used to be redone from its first trial. A run function that
checkpoints (``Recorder.checkpoint``, after each trial) leaves in its run directory::

    checkpoint/trial_012/   the state after 12 recorded trials:
        recorder.json       the recorder's rows and file manifest, the run function's own
                            JSON state, the compute time so far, and the SHA-256 of every
                            other file of this checkpoint
        ...                 the run function's files (e.g. the loop state of
                            :mod:`trmbrl.learning.checkpoint`)

Each checkpoint is written into a temporary directory and renamed into place (atomic), then
the older ones are removed. On a resume (:func:`resumable`) the newest checkpoint whose
files, and whose recorded trials' files, still match their checksums is used: the trial
files written after it are deleted, the recorder is restored, and the run function goes on
from there. Because a run is a pure function of its config and seed, its results equal an
uninterrupted run's (tests/lab/test_checkpoint_resume.py). A finished run deletes its
checkpoints. Anything that does not check out is not resumed: the run is redone whole, as
before checkpoints existed.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trmbrl.lab import results as R
from trmbrl.lab import store

DIR = R.CHECKPOINT_DIR
RECORD = "recorder.json"
#: The run function's own arrays in a checkpoint (:func:`loop_checkpointer`).
RUN_ARRAYS = "run_arrays.npz"
FORMAT, VERSION = "trmbrl.RunCheckpoint", 1
_NAME = re.compile(r"^trial_(\d+)$")


@dataclass(frozen=True)
class Resume:
    """A run's newest intact checkpoint.

    Attributes:
        directory: the checkpoint's directory (the run function's files are in it).
        trials: the recorder's per-trial rows up to the checkpoint.
        files: the recorder's manifest ``{relative path: sha256}`` at the checkpoint.
        model_class: the recorder's saved model class, if any.
        extra: the run function's own JSON state.
        run_s, io_s: compute and write time of the run up to the checkpoint [s].
    """

    directory: Path
    trials: list[dict[str, Any]]
    files: dict[str, str]
    model_class: str | None
    extra: dict[str, Any]
    run_s: float
    io_s: float

    @property
    def n_trials(self) -> int:
        return len(self.trials)


def write(
    run_dir: Path,
    n_trials: int,
    write_files: Callable[[Path], None],
    record: dict[str, Any],
    guard: Callable[[], None],
) -> Path:
    """Write checkpoint ``trial_<n_trials>`` atomically and drop the older ones."""
    root = run_dir / DIR
    root.mkdir(exist_ok=True)
    guard()
    final = root / R.trial_name(n_trials)
    tmp = root / f".{final.name}.tmp{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    write_files(tmp)
    checksums = {p.name: store.sha256_file(p) for p in sorted(tmp.iterdir()) if p.is_file()}
    header = {"format": FORMAT, "version": VERSION, **record, "checksums": checksums}
    R.atomic_write_json(tmp / RECORD, header)
    guard()
    if final.exists():  # a checkpoint of a crashed attempt at the same trial count
        shutil.rmtree(final)
    os.rename(tmp, final)
    for old in root.iterdir():
        if old != final:
            shutil.rmtree(old) if old.is_dir() else old.unlink()
    return final


def _read(directory: Path, run_dir: Path) -> Resume | None:
    try:
        record = R.read_json(directory / RECORD)
        if record.get("format") != FORMAT or record.get("version") != VERSION:
            return None
        own = {f"{DIR}/{directory.name}/{k}": v for k, v in record["checksums"].items()}
        if store.verify_files(run_dir, own) or store.verify_files(run_dir, record["files"]):
            return None
        return Resume(
            directory=directory,
            trials=list(record["trials"]),
            files=dict(record["files"]),
            model_class=record.get("model_class"),
            extra=dict(record.get("extra", {})),
            run_s=float(record.get("run_s", 0.0)),
            io_s=float(record.get("io_s", 0.0)),
        )
    except (R.ResultsError, KeyError, TypeError, ValueError, AttributeError):
        return None


def latest(run_dir: str | os.PathLike) -> Resume | None:
    """The newest intact checkpoint of the run, or None."""
    run_dir = Path(run_dir)
    root = run_dir / DIR
    if not root.is_dir():
        return None
    found = sorted((int(m.group(1)), p) for p in root.iterdir() if p.is_dir() and (m := _NAME.match(p.name)))
    for _, directory in reversed(found):
        resume = _read(directory, run_dir)
        if resume is not None:
            return resume
    return None


def resumable(
    run_dir: str | os.PathLike, expect: dict[str, Any], defaults: dict | None = None
) -> Resume | None:
    """The checkpoint to resume this unfinished run from, or None.

    Only a run that was killed (its meta.json still says ``running``) and whose config.json
    holds ``expect`` (experiment, seed, config) is resumed: a failed run is redone whole.
    """
    run_dir = Path(run_dir)
    try:
        if R.read_json(run_dir / R.META).get("status") != "running":
            return None
    except R.ResultsError:
        return None
    if store.holds_other_task(run_dir, expect, defaults) is not None:
        return None
    return latest(run_dir)


def prune(run_dir: str | os.PathLike, resume: Resume) -> None:
    """Delete the run's files that the checkpoint does not hold (trials written after it)
    and every other checkpoint; keeps config.json, meta.json and the lock."""
    run_dir = Path(run_dir)
    keep = set(resume.files) | {R.CONFIG, R.META, store.LOCK}
    for folder in (R.STEPS_DIR, R.ARRAYS_DIR, R.MODELS_DIR):
        for path in sorted((run_dir / folder).glob("*")) if (run_dir / folder).is_dir() else ():
            if f"{folder}/{path.name}" not in keep and path.is_file():
                path.unlink()
    (run_dir / R.TRIALS).unlink(missing_ok=True)  # rewritten from the restored rows
    for other in (run_dir / DIR).iterdir():
        if other != resume.directory:
            shutil.rmtree(other) if other.is_dir() else other.unlink()


def remove(run_dir: str | os.PathLike) -> None:
    """Delete the run's checkpoints (once it is finished)."""
    shutil.rmtree(Path(run_dir) / DIR, ignore_errors=True)


def loop_resume(rec, labels: tuple[Hashable, ...]):
    """For a run function that drives :func:`trmbrl.learning.learn`: the loop state to
    resume from (None on a fresh start) and the run function's saved JSON state ({})."""
    from trmbrl.learning.checkpoint import load_loop_state

    resume = rec.resumed
    if resume is None:
        return None, {}
    return load_loop_state(resume.directory, labels), dict(resume.extra)


def loop_checkpointer(
    rec,
    labels: tuple[Hashable, ...],
    extra: Callable[[], dict],
    arrays: Callable[[], dict[str, Any]] | None = None,
):
    """``on_checkpoint`` for :func:`trmbrl.learning.learn` that writes the loop state,
    ``extra()`` (the run function's own JSON state) and, if given, ``arrays()`` (its own
    arrays, e.g. an env's physics state, read back by :func:`resumed_arrays`) through the
    recorder."""
    from trmbrl.learning.checkpoint import save_loop_state

    def write(state, directory: Path) -> None:
        save_loop_state(state, directory, labels)
        if arrays is not None:
            R.atomic_write_npz(directory / RUN_ARRAYS, arrays())

    def on_checkpoint(state) -> None:
        rec.checkpoint(lambda directory: write(state, directory), extra())

    return on_checkpoint


def resumed_arrays(rec) -> dict[str, Any]:
    """The arrays :func:`loop_checkpointer` saved with the checkpoint the run resumes from
    ({} on a fresh start). The checkpoint's checksums were verified before the resume."""
    import numpy as np

    resume = rec.resumed
    path = None if resume is None else resume.directory / RUN_ARRAYS
    if path is None or not path.exists():
        return {}
    with np.load(path, allow_pickle=False) as saved:
        return {k: saved[k] for k in saved.files}
