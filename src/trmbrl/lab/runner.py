"""Execute one run into its run directory: config.json, meta.json, the recorder, failures.

:func:`execute` is what every executor calls, in this process or in a worker: it takes a
picklable :class:`RunTask` (config as a JSON dict, so that tasks cross process and Ray
boundaries without pickling user classes) and returns a small :class:`RunResult`.

Order of writes: the run directory's lock is taken (:mod:`trmbrl.lab.store`), the files
of an unfinished run of ours are removed, then ``config.json`` and a ``meta.json`` with
``"status": "running"`` are written, then the run's own files, and ``meta.json`` with
``"done"`` (after the files were checked against their manifest) or ``"failed"`` last. A
run killed at any point therefore reads as unfinished and is redone on resume, from its
last trial-level checkpoint if its run function writes them (:mod:`trmbrl.lab.checkpoint`;
``meta.json`` then lists each ``resumed`` attempt, and ``run_s`` sums the attempts).
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from trmbrl.errors import TrmbrlError
from trmbrl.lab import checkpoint as checkpoints
from trmbrl.lab import registry, store
from trmbrl.lab import results as R
from trmbrl.lab.config import config_from_dict, config_to_dict
from trmbrl.lab.recorder import Recorder

# Progress events: ("start", run_id, None), ("trial", run_id, (trial, n_expected)),
# ("end", run_id, status). Plain tuples, so they pass through any queue.
Event = tuple[str, str, Any]
EventSink = Callable[[Event], None]


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs to execute one run.

    Attributes:
        experiment: Registered experiment name.
        module: Module that registers it (imported in the worker).
        config: The full resolved config as a JSON dict.
        seed: The run's seed; with the config it fully determines the run.
        run_dir: Run directory (absolute path string).
        run_id: Short name for progress bars and tables, e.g. ``base/seed_003``.
        setting: Sweep setting id (``base`` outside grids).
        overrides: The grid values of this setting, ``{dotted key: value}``.
        provenance: Git SHA, package versions and host (computed once per sweep).
    """

    experiment: str
    module: str
    config: dict[str, Any]
    seed: int
    run_dir: str
    run_id: str
    setting: str = "base"
    overrides: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class RunResult:
    """What a run reports back to the sweep (the full record is on disk).

    Attributes:
        run_id: As in the task.
        setting: As in the task.
        seed: As in the task.
        run_dir: As in the task.
        status: ``done``, ``failed`` or ``skipped`` (finished in an earlier sweep).
        n_trials: Trials recorded.
        summary: Summary numbers (the run function's return, or its last trial).
        run_s: Time inside the run function, minus the recorder's writes [s].
        io_s: Time spent writing results [s].
        wall_s: Time of the whole ``execute`` call, set-up and bookkeeping included [s].
        error: Last line of the traceback if the run failed.
    """

    run_id: str
    setting: str
    seed: int
    run_dir: str
    status: str
    n_trials: int = 0
    summary: dict[str, Any] = field(default_factory=dict)
    run_s: float = 0.0
    io_s: float = 0.0
    wall_s: float = 0.0
    error: str | None = None


def make_task(
    experiment: registry.Experiment,
    config: Any,
    seed: int,
    run_dir: str | os.PathLike,
    *,
    run_id: str | None = None,
    setting: str = "base",
    overrides: dict[str, Any] | None = None,
    provenance: dict[str, Any] | None = None,
) -> RunTask:
    """Build a task from a config object (checked against the experiment's config class)."""
    if not isinstance(config, experiment.config_cls):
        raise TrmbrlError(
            f"config for {experiment.name!r} must be {experiment.config_cls.__name__}, "
            f"got {type(config).__name__}"
        )
    return RunTask(
        experiment=experiment.name,
        module=experiment.module,
        config=config_to_dict(config),
        seed=int(seed),
        run_dir=str(Path(run_dir).resolve()),
        run_id=run_id or f"seed_{seed}",
        setting=setting,
        overrides=dict(overrides or {}),
        provenance=provenance if provenance is not None else R.provenance(),
    )


def skipped_result(task: RunTask) -> RunResult:
    """The result of a run finished (or kept failed) earlier, read back from its meta.json."""
    meta = R.read_json(Path(task.run_dir) / R.META)
    timing = meta.get("timing", {})
    return RunResult(
        run_id=task.run_id,
        setting=task.setting,
        seed=task.seed,
        run_dir=task.run_dir,
        status="skipped" if meta.get("status") == "done" else meta.get("status", "failed"),
        n_trials=meta.get("n_trials", 0),
        summary=meta.get("summary", {}),
        run_s=timing.get("run_s", 0.0),
        io_s=timing.get("io_s", 0.0),
        error=meta.get("error"),
    )


def _failed_result(task: RunTask, error: str, wall_start: float, emit: EventSink) -> RunResult:
    emit(("end", task.run_id, "failed"))
    return RunResult(
        run_id=task.run_id,
        setting=task.setting,
        seed=task.seed,
        run_dir=task.run_dir,
        status="failed",
        error=error,
        wall_s=time.perf_counter() - wall_start,
    )


def task_identity(task: RunTask) -> dict[str, Any]:
    """What the run directory's config.json must say to hold this task's run."""
    return {"experiment": task.experiment, "seed": task.seed, "config": task.config}


def config_defaults(experiment: str, module: str | None = None) -> dict[str, Any] | None:
    """The experiment's config defaults as a dict (for :func:`~trmbrl.lab.config.same_config`);
    None if it cannot be built without arguments."""
    try:
        return config_to_dict(registry.get(experiment, module).config_cls())
    except (TypeError, TrmbrlError):
        return None


def execute(
    task: RunTask, emit: EventSink | None = None, *, replace_done: bool = False, resume: bool = True
) -> RunResult:
    """Execute ``task`` into its run directory and return its result.

    The directory must be missing, empty, or a run directory of ours (see
    :mod:`trmbrl.lab.store`); the run holds its lock throughout. A run found finished and
    intact once the lock is held is kept (``skipped``) unless ``replace_done``. A killed run
    with an intact checkpoint goes on from it unless ``resume`` is False.

    An exception inside the run function is recorded (status ``failed`` with the traceback
    in meta.json) and reported in the result; it does not propagate, and neither does a
    file-system error while recording (the result is ``failed`` with its message).
    KeyboardInterrupt does propagate and leaves the run unfinished.

    Raises:
        ResultsError: The directory is foreign (nothing is written to it).
    """
    wall_start = time.perf_counter()
    emit = emit or (lambda event: None)
    run_dir = Path(task.run_dir)
    store.check_writable_run_dir(run_dir)
    lock = store.DirLock(run_dir)
    try:
        lock.acquire()
    except store.RunLockedError as exc:
        return _failed_result(task, str(exc), wall_start, emit)
    except OSError as exc:
        return _failed_result(task, f"cannot create {run_dir}: {R.error_text(exc)}", wall_start, emit)
    try:
        defaults = config_defaults(task.experiment, task.module)
        if not replace_done and store.why_not_done(run_dir, task_identity(task), defaults) is None:
            return skipped_result(task)  # finished by another invocation meanwhile
        return _execute_locked(task, emit, run_dir, lock, wall_start, resume)
    except (OSError, TrmbrlError) as exc:  # recording failed: the run stays unfinished
        return _failed_result(task, f"{type(exc).__name__}: {R.error_text(exc)}", wall_start, emit)
    finally:
        lock.release()


def execute_in_sweep(task: RunTask, emit: EventSink | None = None) -> RunResult:
    """:func:`execute`, with a foreign run directory failing only this run (not the sweep)."""
    try:
        return execute(task, emit)
    except R.ResultsError as exc:
        return _failed_result(task, str(exc), time.perf_counter(), emit or (lambda event: None))


def _execute_locked(
    task: RunTask, emit: EventSink, run_dir: Path, lock: store.DirLock, wall_start: float, allow_resume: bool
) -> RunResult:
    defaults = config_defaults(task.experiment, task.module)
    resume = checkpoints.resumable(run_dir, task_identity(task), defaults) if allow_resume else None
    resumed: list[dict[str, Any]] = []
    if resume is None:
        store.clear_own(run_dir)
        R.atomic_write_json(
            run_dir / R.CONFIG,
            {
                "experiment": task.experiment,
                "seed": task.seed,
                "setting": task.setting,
                "overrides": task.overrides,
                "config": task.config,
            },
        )
        started = R.now_iso()
    else:  # a killed run goes on after its last checkpointed trial
        checkpoints.prune(run_dir, resume)
        old = R.read_json(run_dir / R.META)
        started = old.get("start", R.now_iso())
        resumed = list(old.get("resumed", [])) + [{"at": R.now_iso(), "trials": resume.n_trials}]
    config_sha = store.sha256_file(run_dir / R.CONFIG)
    meta: dict[str, Any] = {
        "status": "running",
        "experiment": task.experiment,
        "seed": task.seed,
        "run_id": task.run_id,
        "start": started,
        "pid": os.getpid(),
        **task.provenance,
    }
    if resumed:
        meta["resumed"] = resumed
    R.atomic_write_json(run_dir / R.META, meta)
    emit(("start", task.run_id, None))

    def on_trial(trial: int, n_expected: int | None, metrics: dict) -> None:
        emit(("trial", task.run_id, (trial, n_expected)))

    rec = Recorder(run_dir, on_trial=on_trial, guard=lock.check, resume=resume)
    error = tb = None
    try:
        exp = registry.get(task.experiment, task.module)
        summary = exp.run(config_from_dict(exp.config_cls, task.config), task.seed, rec)
    except Exception as exc:  # recorded below; one failed run must not stop a sweep
        summary, tb = None, traceback.format_exc()
        error = f"{type(exc).__name__}: {exc}"
    run_s = rec.run_seconds
    if error is None:
        checkpoints.remove(run_dir)  # a finished run needs none (a failed one is redone whole)
    rec.flush()  # before "done": a finished run always has its complete trial table
    if summary is None:
        summary = {k: v for k, v in (rec.trials[-1] if rec.trials else {}).items() if k != "trial"}
    # "done" only once every file the run wrote is on disk as written (the manifest).
    files = {R.CONFIG: config_sha, **rec.files}
    if error is None:
        problems = store.verify_files(run_dir, files)
        if problems:
            error = tb = f"ResultsError: incomplete run: {'; '.join(problems)}"
    status = "failed" if error else "done"
    meta.update(
        status=status,
        end=R.now_iso(),
        n_trials=rec.n_trials,
        summary=dict(summary),
        model_class=rec.model_class,
        error=error,
        traceback=tb,
        files=files,
        timing={"run_s": run_s, "io_s": rec.io_seconds},
    )
    lock.check()
    R.atomic_write_json(run_dir / R.META, meta)
    emit(("end", task.run_id, status))
    return RunResult(
        run_id=task.run_id,
        setting=task.setting,
        seed=task.seed,
        run_dir=task.run_dir,
        status=status,
        n_trials=rec.n_trials,
        summary=dict(summary),
        run_s=run_s,
        io_s=rec.io_seconds,
        wall_s=time.perf_counter() - wall_start,
        error=error,
    )
