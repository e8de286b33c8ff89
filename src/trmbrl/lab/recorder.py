"""The run-directory recorder that experiments and learning loops write through.

A run function gets a :class:`Recorder` and calls, once per trial::

    rec.log_trial(
        {"tracking_error": 0.013, "sample_time": 10.0},        # scalars -> trials.parquet
        steps={"t": t, "error": err, "pos": xy},               # (T,) or (T, k) -> steps/
        arrays={"qpos": qpos, "dt": 0.1},                       # anything -> arrays/*.npz
        model=model,                                            # model.save(path) -> models/
    )

A learning loop that should not depend on this package takes ``on_trial=rec.callback``:
a plain function ``callback(trial, metrics, steps=None, arrays=None, model=None)``.
After a trial, ``rec.checkpoint(write_files, extra)`` saves what the run needs to go on; a
run killed later resumes from there with ``rec.resumed`` set (:mod:`trmbrl.lab.checkpoint`).

Every write is atomic (see :mod:`trmbrl.lab.results`); the time spent writing is
accumulated in ``rec.io_seconds`` so that sweeps can report their own overhead. The
per-trial table is rewritten at most once per ``table_every_s`` while a run is going (so a
live run can be inspected) and always by :meth:`Recorder.flush` at its end.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from trmbrl.errors import ShapeError, TrmbrlError
from trmbrl.lab import checkpoint as checkpoints
from trmbrl.lab import results as R
from trmbrl.lab import store

ProgressHook = Callable[[int, int | None, dict[str, float]], None]


def _scalar(name: str, value: Any) -> float | int | bool:
    arr = np.asarray(value)
    if arr.shape != () or arr.dtype.kind not in "biuf":
        raise ShapeError(f"trial metric {name!r} must be a real scalar, got {value!r}")
    return arr.item()


def _step_columns(steps: Mapping[str, Any]) -> dict[str, np.ndarray]:
    columns: dict[str, np.ndarray] = {}
    length = None
    for name, value in steps.items():
        arr = np.asarray(value)
        if arr.ndim not in (1, 2) or arr.dtype.kind not in "biuf":
            raise ShapeError(f"step metric {name!r} must be real of shape (T,) or (T, k), got {arr.shape}")
        if length is not None and arr.shape[0] != length:
            raise ShapeError(f"step metric {name!r} has {arr.shape[0]} steps, the others have {length}")
        length = arr.shape[0]
        if arr.ndim == 1:
            columns[name] = arr
        else:
            # A (T, k) array becomes columns name_0 ... name_{k-1}, one scalar per cell.
            columns.update({f"{name}_{i}": arr[:, i] for i in range(arr.shape[1])})
    return columns


class Recorder:
    """Writes one run's per-trial metrics, per-step metrics, arrays and models.

    Args:
        run_dir: The run directory (created if missing).
        on_trial: Optional ``hook(trial, n_trials_expected, metrics)`` called after each
            trial is written (used for progress bars).
        table_every_s: Minimum time between rewrites of ``trials.parquet`` during a run [s]
            (0 rewrites it after every trial).
        guard: Called before every write; raises if this writer no longer owns the
            directory (the runner passes its lock's ``check``).
        resume: A checkpoint of this run (:mod:`trmbrl.lab.checkpoint`) to go on from:
            its trials count as recorded, and the run function reads ``resumed``.
    """

    def __init__(
        self,
        run_dir: str | Path,
        *,
        on_trial: ProgressHook | None = None,
        table_every_s: float = 1.0,
        guard: Callable[[], None] | None = None,
        resume: checkpoints.Resume | None = None,
    ):
        self.run_dir = Path(run_dir)
        self._guard = guard or (lambda: None)
        self._files: dict[str, str] = {}
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.io_seconds = 0.0
        self.table_every_s = table_every_s
        self._table_written = -float("inf")
        self.n_trials_expected: int | None = None
        self._on_trial = on_trial
        self._trials: list[dict[str, Any]] = []
        self._model_class: str | None = None
        self.resumed = resume
        self.prior_run_s = 0.0  # compute time of earlier attempts, up to their checkpoint
        if resume is not None:
            self._trials = [dict(row) for row in resume.trials]
            self._files = dict(resume.files)
            self._model_class = resume.model_class
            self.io_seconds, self.prior_run_s = resume.io_s, resume.run_s
        self._started = time.perf_counter()
        self._io_at_start = self.io_seconds

    @property
    def n_trials(self) -> int:
        """Number of trials logged so far."""
        return len(self._trials)

    @property
    def trials(self) -> list[dict[str, Any]]:
        """Per-trial metrics logged so far (copies), each with its ``trial`` index."""
        return [dict(row) for row in self._trials]

    @property
    def model_class(self) -> str | None:
        """``module:qualname`` of the saved models' class, once one was saved."""
        return self._model_class

    def expect_trials(self, n: int) -> None:
        """Tell progress bars how many trials the run will have (optional)."""
        self.n_trials_expected = int(n)

    def log_trial(
        self,
        metrics: Mapping[str, Any],
        steps: Mapping[str, Any] | None = None,
        arrays: Mapping[str, Any] | None = None,
        model: Any = None,
    ) -> int:
        """Record the next trial and return its index (0, 1, ...).

        Args:
            metrics: Scalar metrics of the trial (float, int or bool); NaN is allowed.
            steps: Per-step series, each of shape (T,) or (T, k); same T for all.
            arrays: Arrays of any shape, saved to ``arrays/trial_XXX.npz``.
            model: An object with ``save(path)``; saved to ``models/trial_XXX.npz``. A
                mapping phase label -> model saves one ``models/trial_XXX_<label>.npz``
                per phase (multi-phase tasks such as the biped).

        Raises:
            ShapeError: A metric is not a scalar or the step series differ in length.
        """
        trial = len(self._trials)
        row = {"trial": trial, **{str(k): _scalar(k, v) for k, v in metrics.items()}}
        columns = _step_columns(steps) if steps else None
        for label in model if isinstance(model, Mapping) else ():  # checked before any write
            if not str(label).replace("_", "").replace("-", "").isalnum():
                raise TrmbrlError(
                    f"phase label {label!r} cannot name a model file (letters, digits, _ and -)"
                )
        start = time.perf_counter()
        self._guard()
        name = R.trial_name(trial)
        if columns is not None:
            n = len(next(iter(columns.values()))) if columns else 0
            table = pa.table({"trial": np.full(n, trial), "step": np.arange(n), **columns})
            self._wrote(R.atomic_write_parquet(self.run_dir / R.STEPS_DIR / f"{name}.parquet", table))
        if arrays:
            self._wrote(R.atomic_write_npz(self.run_dir / R.ARRAYS_DIR / f"{name}.npz", dict(arrays)))
        if isinstance(model, Mapping):
            for label, m in model.items():
                self._save_model(trial, m, str(label))
        elif model is not None:
            self._save_model(trial, model)
        self._trials.append(row)
        if time.monotonic() - self._table_written >= self.table_every_s:
            self._write_table()
        self.io_seconds += time.perf_counter() - start
        if self._on_trial is not None:
            self._on_trial(trial, self.n_trials_expected, row)
        return trial

    @property
    def files(self) -> dict[str, str]:
        """``{path relative to the run directory: sha256}`` of every file written so far."""
        return dict(self._files)

    def _wrote(self, path: Path) -> None:
        # Hashed as written, so that a later loss or change of the file shows.
        self._files[Path(path).relative_to(self.run_dir).as_posix()] = store.sha256_file(path)

    def _write_table(self) -> None:
        # Rewritten whole: tiny, and the file on disk is always a valid table.
        self._guard()
        self._wrote(R.atomic_write_parquet(self.run_dir / R.TRIALS, pa.Table.from_pylist(self._trials)))
        self._table_written = time.monotonic()

    def flush(self) -> None:
        """Write ``trials.parquet`` now (the runner calls this when the run function returns)."""
        if self._trials:
            start = time.perf_counter()
            self._write_table()
            self.io_seconds += time.perf_counter() - start

    def save_model(self, trial: int, model: Any) -> Path:
        """Save ``model`` (anything with ``save(path)``) as the model after ``trial``."""
        start = time.perf_counter()
        path = self._save_model(trial, model)
        self.io_seconds += time.perf_counter() - start
        return path

    def _save_model(self, trial: int, model: Any, phase: str | None = None) -> Path:
        if not callable(getattr(model, "save", None)):
            raise TrmbrlError(f"model of type {type(model).__name__} has no save(path) method")
        path = R.model_path(self.run_dir, trial, phase)
        self._guard()
        with R.atomic_path(path) as tmp:
            model.save(tmp)
        self._wrote(path)
        cls = type(model)
        self._model_class = f"{cls.__module__}:{cls.__qualname__}"
        return path

    @property
    def run_seconds(self) -> float:
        """Compute time of the run so far, earlier attempts' included, writes excluded [s]."""
        elapsed = time.perf_counter() - self._started - (self.io_seconds - self._io_at_start)
        return self.prior_run_s + elapsed

    def checkpoint(self, write_files: Callable[[Path], None], extra: Mapping[str, Any] | None = None) -> Path:
        """Save a checkpoint after the trials recorded so far: ``write_files(directory)``
        writes the run function's state, ``extra`` is its JSON state (read back as
        ``resumed.extra``). A killed run then resumes from here (:mod:`trmbrl.lab.checkpoint`).
        """
        start = time.perf_counter()
        record = {
            "trials": self._trials,
            "files": {k: v for k, v in self._files.items() if k != R.TRIALS},  # rewritten on
            "model_class": self._model_class,
            "extra": dict(extra or {}),
            "run_s": self.run_seconds,
            "io_s": self.io_seconds,
        }
        path = checkpoints.write(self.run_dir, len(self._trials), write_files, record, self._guard)
        self.io_seconds += time.perf_counter() - start
        return path

    def callback(
        self,
        trial: int,
        metrics: Mapping[str, Any],
        steps: Mapping[str, Any] | None = None,
        arrays: Mapping[str, Any] | None = None,
        model: Any = None,
    ) -> None:
        """``on_trial`` hook for learning loops: records trial ``trial`` (must be the next).

        Raises:
            TrmbrlError: ``trial`` is not the next trial index (a skipped or repeated trial).
        """
        if trial != len(self._trials):
            raise TrmbrlError(f"callback got trial {trial}, expected trial {len(self._trials)}")
        self.log_trial(metrics, steps=steps, arrays=arrays, model=model)


class NullRecorder(Recorder):
    """A recorder that keeps metrics in memory and writes nothing (for baselines and tests)."""

    def __init__(self, on_trial: ProgressHook | None = None):
        self.run_dir = Path("/nonexistent")
        self._guard = lambda: None
        self._files = {}
        self.io_seconds = 0.0
        self.n_trials_expected = None
        self._on_trial = on_trial
        self._trials = []
        self._model_class = None
        self.resumed = None
        self.prior_run_s, self._started, self._io_at_start = 0.0, time.perf_counter(), 0.0

    def checkpoint(self, write_files, extra=None) -> Path:
        """Do nothing."""
        return Path("/nonexistent")

    def log_trial(self, metrics, steps=None, arrays=None, model=None) -> int:
        """Validate and keep the metrics in memory; write nothing."""
        trial = len(self._trials)
        self._trials.append({"trial": trial, **{str(k): _scalar(k, v) for k, v in metrics.items()}})
        if steps:
            _step_columns(steps)
        if self._on_trial is not None:
            self._on_trial(trial, self.n_trials_expected, self._trials[-1])
        return trial

    def save_model(self, trial, model) -> Path:
        """Do nothing."""
        return Path("/nonexistent")

    def flush(self) -> None:
        """Do nothing."""
