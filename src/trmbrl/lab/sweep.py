"""Resumable seed x grid sweeps: plan the runs, skip finished ones, execute the rest.

A sweep is an experiment, a base config, a grid (``{dotted key: [values]}``, expanded as a
Cartesian product) and a list of seeds. Its directory holds ``sweep.json`` and one run
directory per (setting, seed) at ``runs/<setting>/seed_<k>``. Starting the same sweep on
the same directory again resumes it: runs that are ``done`` with every file matching the
manifest in their ``meta.json`` are skipped; a run killed mid-way after a trial-level
checkpoint goes on from it, in place (:mod:`trmbrl.lab.checkpoint`); every other run (never
started, killed before a checkpoint, failed, corrupt) is redone from scratch, its old
directory moved to ``quarantine/`` with a warning (see :mod:`trmbrl.lab.store`). The sweep directory is locked
while a sweep runs in it, so two sweeps never write one directory. Since a
run is a pure function of its config and seed, the resumed sweep's results equal those of
an uninterrupted one. A different base config or grid on an existing directory is an
error (results of two sweeps never mix); more seeds extend the sweep.

Overhead accounting: the sweep measures its wall time and the time the runs spent inside
their run functions; ``overhead = 1 - sum(run_s) / (workers * wall_s)`` is the share of
worker time spent on anything else (process start, imports, I/O, progress, idling).
"""

from __future__ import annotations

import itertools
import re
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from trmbrl.errors import ConfigError
from trmbrl.lab import checkpoint as checkpoints
from trmbrl.lab import registry, store
from trmbrl.lab import results as R
from trmbrl.lab.config import (
    config_to_dict,
    flat_keys,
    replace_fields,
    same_config,
    unknown_key_error,
)
from trmbrl.lab.executors import Executor
from trmbrl.lab.runner import (
    EventSink,
    RunResult,
    RunTask,
    config_defaults,
    make_task,
    skipped_result,
    task_identity,
)


@dataclass(frozen=True)
class SweepResult:
    """The outcome of one sweep invocation.

    Attributes:
        sweep_dir: The sweep directory.
        results: One result per run, in plan order (``skipped`` = finished earlier).
        wall_s: Wall time of this invocation [s].
        workers: Number of parallel workers.
    """

    sweep_dir: Path
    results: list[RunResult]
    wall_s: float
    workers: int
    executed: list[RunResult] = field(default_factory=list)

    @property
    def overhead(self) -> float:
        """Share of worker time outside the run functions in this invocation, in [0, 1]."""
        busy = sum(r.run_s for r in self.executed)
        return 1.0 - busy / (self.workers * self.wall_s) if self.wall_s > 0 else 0.0


def setting_id(overrides: dict[str, Any]) -> str:
    """Directory-safe name of a grid setting, e.g. ``alpha_s=403,gain=0.5``; ``base`` if empty."""
    if not overrides:
        return "base"
    text = ",".join(f"{k}={v}" for k, v in overrides.items())
    return re.sub(r"[^A-Za-z0-9_.,=+-]", "_", text)


def expand_grid(grid: dict[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Cartesian product of the grid, in key order then value order; ``[{}]`` if empty.

    Raises:
        ConfigError: A key has no values, or repeats a value (two runs would share a
            directory).
    """
    keys = list(grid)
    for key in keys:
        if len(grid[key]) == 0:
            raise ConfigError(f"grid key {key!r} has no values")
        seen: list[Any] = []
        for value in grid[key]:
            if value in seen:
                raise ConfigError(f"grid key {key!r} repeats the value {value!r}; give each value once")
            seen.append(value)
    return [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]


def plan(
    experiment: registry.Experiment,
    base: Any,
    grid: dict[str, Sequence[Any]],
    seeds: Sequence[int],
    sweep_dir: str | Path,
    provenance: dict[str, Any] | None = None,
) -> list[RunTask]:
    """Return one task per (setting, seed), with configs resolved and validated.

    Raises:
        ConfigError: A grid key is not a config field (the message lists the valid keys),
            a value is invalid, or seeds repeat.
    """
    check_seeds(seeds)
    sweep_dir = Path(sweep_dir).resolve()
    provenance = provenance if provenance is not None else R.provenance()
    valid = set(flat_keys(experiment.config_cls))
    for key in grid:
        if key.replace("-", "_") not in valid:
            raise unknown_key_error(key, valid, f"the grid of {experiment.name}")
    tasks = []
    settings: dict[str, dict[str, Any]] = {}
    for overrides in expand_grid(grid):
        config = replace_fields(base, overrides)
        sid = setting_id(overrides)
        if sid in settings:  # e.g. "a/b" and "a_b" give the same directory name
            raise ConfigError(
                f"grid settings {settings[sid]} and {overrides} share the "
                f"directory name {sid!r}; make the values differ in letters "
                f"or digits"
            )
        settings[sid] = overrides
        for seed in seeds:
            run_dir = sweep_dir / "runs" / sid / f"seed_{seed:03d}"
            tasks.append(
                make_task(
                    experiment,
                    config,
                    seed,
                    run_dir,
                    run_id=f"{sid}/seed_{seed:03d}",
                    setting=sid,
                    overrides=overrides,
                    provenance=provenance,
                )
            )
    return tasks


MAX_SEED = 2**31 - 1  # the largest seed every RNG the tasks use (NumPy, JAX) accepts


def check_seeds(seeds: Sequence[int]) -> None:
    """Raise ConfigError unless the seeds are distinct integers in [0, MAX_SEED]."""
    for seed in seeds:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
            raise ConfigError(f"seeds must be integers in [0, {MAX_SEED}], got {seed!r}")
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"seeds must be distinct, got {list(seeds)}")


# What a sweep directory may hold besides its run directories.
SWEEP_LAYOUT = {R.SWEEP, R.SUMMARY, "runs", R.QUARANTINE, store.LOCK, "figures"}


def check_sweep_dir(sweep_dir: Path) -> None:
    """Raise ResultsError unless ``sweep_dir`` is missing, empty, or a sweep directory."""
    if not sweep_dir.exists():
        return
    if not sweep_dir.is_dir():
        raise R.ResultsError(f"{sweep_dir} is a file, not a directory; choose another --out")
    foreign = sorted(
        p.name for p in sweep_dir.iterdir() if p.name not in SWEEP_LAYOUT and not p.name.startswith(".")
    )
    if foreign:
        raise R.ResultsError(
            f"{sweep_dir} is not a sweep directory: it holds {', '.join(foreign[:5])}"
            f"{' ...' if len(foreign) > 5 else ''}; choose a new or empty --out"
        )


def _check_or_write_spec(sweep_dir: Path, spec: dict[str, Any], defaults: dict | None = None) -> None:
    path = sweep_dir / R.SWEEP
    if path.exists():
        try:
            old = R.read_json(path)
        except R.ResultsError as exc:
            raise R.ResultsError(
                f"{exc}. Move it away to resume this sweep: each finished run is checked "
                f"against its own config.json and kept"
            ) from None
        for key in ("experiment", "base", "grid"):
            same = (
                same_config(old.get(key), spec[key], defaults)
                if key == "base" and defaults is not None
                else old.get(key) == spec[key]
            )
            if not same:
                raise R.ResultsError(
                    f"{sweep_dir} holds a sweep with a different {key}: {old.get(key)!r} "
                    f"vs {spec[key]!r} now; use a new output directory"
                )
        spec = dict(
            spec,
            seeds=sorted(set(old["seeds"]) | set(spec["seeds"])),
            created=old.get("created"),
            invocations=old.get("invocations", []),
        )
    else:
        spec = dict(spec, created=R.now_iso(), invocations=[])
    R.atomic_write_json(path, spec)


def _append_invocation(sweep_dir: Path, info: dict[str, Any]) -> None:
    path = sweep_dir / R.SWEEP
    spec = R.read_json(path)
    spec["invocations"] = spec.get("invocations", []) + [info]
    R.atomic_write_json(path, spec)


def write_summary(sweep_dir: Path, results: Sequence[RunResult]) -> Path:
    """Write ``summary.parquet``: one row per run with status, timings and summary numbers."""
    rows = []
    for r in results:
        row = {
            "run_id": r.run_id,
            "setting": r.setting,
            "seed": r.seed,
            "status": "done" if r.status == "skipped" else r.status,
            "n_trials": r.n_trials,
            "run_s": r.run_s,
            "io_s": r.io_s,
            "error": r.error,
        }
        row.update({f"summary.{k}": v for k, v in r.summary.items()})
        rows.append(row)
    return R.atomic_write_parquet(sweep_dir / R.SUMMARY, pa.Table.from_pylist(rows))


def run_sweep(
    experiment: registry.Experiment,
    base: Any,
    *,
    seeds: Sequence[int],
    sweep_dir: str | Path,
    executor: Executor,
    grid: dict[str, Sequence[Any]] | None = None,
    emit: EventSink | None = None,
    on_result: Any = None,
    rerun_failed: bool = True,
    started_at: float | None = None,
    on_warning: Callable[[str], None] | None = None,
) -> SweepResult:
    """Run (or resume) a sweep and return its results in plan order.

    Args:
        experiment: The registered experiment.
        base: Base config (an instance of ``experiment.config_cls``).
        seeds: Seeds of each setting.
        sweep_dir: Output directory (created; an existing sweep there is resumed).
        executor: Where runs execute (see :mod:`trmbrl.lab.executors`).
        grid: ``{dotted config key: [values]}``; empty or None runs the base config only.
        emit: Receives progress events of the runs.
        on_result: Called with each :class:`RunResult` as it arrives (skipped ones first).
        rerun_failed: Redo runs that failed in an earlier invocation (else keep them).
        started_at: ``time.perf_counter()`` when the sweep began (e.g. before the executor
            started its workers), so the wall time includes the process start; default: now.
        on_warning: Receives each warning (a run redone after its directory was moved to
            ``quarantine/``); default: :class:`ResultsWarning` through ``warnings``.

    Raises:
        ResultsError: The directory is not a sweep's, holds another sweep, has a corrupt
            sweep.json, or is in use by another sweep.
    """
    start = time.perf_counter() if started_at is None else started_at
    grid = {k: list(v) for k, v in (grid or {}).items()}
    sweep_dir = Path(sweep_dir).resolve()
    warn = on_warning or (lambda text: warnings.warn(text, ResultsWarning, stacklevel=3))
    tasks = plan(experiment, base, grid, list(seeds), sweep_dir)
    check_sweep_dir(sweep_dir)
    with store.DirLock(sweep_dir, "sweep"):
        _check_or_write_spec(
            sweep_dir,
            {
                "experiment": experiment.name,
                "base": config_to_dict(base),
                "grid": config_to_dict(grid),
                "seeds": list(seeds),
            },
            config_to_dict(experiment.config_cls()),
        )
        finished, todo = split_finished(tasks, keep_failed=not rerun_failed)
        by_id: dict[str, RunResult] = {}
        for task in tasks:
            if task.run_id in finished:
                by_id[task.run_id] = finished[task.run_id]
                if on_result is not None:
                    on_result(by_id[task.run_id])
        runnable, quarantined = [], []
        for task, why in todo:
            try:
                if why is None and (resume := checkpoints.latest(task.run_dir)) is not None:
                    last = resume.n_trials - 1
                    warn(f"{task.run_id} was killed after trial {last}: it resumes from its checkpoint")
                if why is not None:
                    moved = store.quarantine(task.run_dir, sweep_dir)
                    quarantined.append(str(moved.relative_to(sweep_dir)))
                    warn(f"{task.run_id} is redone: {why}; its old directory is kept in {moved}")
                runnable.append(task)
            except (OSError, R.ResultsError) as exc:  # e.g. a live orphan still writes it
                text = R.error_text(exc)
                warn(f"{task.run_id} cannot be redone now: {text}")
                by_id[task.run_id] = RunResult(
                    task.run_id, task.setting, task.seed, task.run_dir, "failed", error=text
                )
        executed = []
        # seed-major: a sweep stopped early holds whole seeds of every setting, so paired
        # tests across settings can already run on it (results stay in plan order)
        runnable.sort(key=lambda t: t.seed)
        for result in executor.run(runnable, emit or (lambda event: None)):
            by_id[result.run_id] = result
            executed.append(result)
            if on_result is not None:
                on_result(result)
        ordered = [by_id[t.run_id] for t in tasks]
        write_summary(sweep_dir, ordered)
        wall = time.perf_counter() - start
        _append_invocation(
            sweep_dir,
            {
                "end": R.now_iso(),
                "wall_s": wall,
                "executor": executor.name,
                "workers": executor.workers,
                "executed": len(executed),
                "skipped": len(finished),
                "quarantined": quarantined,
            },
        )
    return SweepResult(sweep_dir, ordered, wall, executor.workers, executed)


class ResultsWarning(UserWarning):
    """A run of a resumed sweep was found unfinished or corrupt and is redone."""


def split_finished(
    tasks: Sequence[RunTask],
    keep_failed: bool = False,
) -> tuple[dict[str, RunResult], list[tuple[RunTask, str | None]]]:
    """Finished runs (``{run_id: result}``) and the rest, each with why its directory
    must be moved aside first (None: there is nothing to move).

    A run counts as finished only if its files match its manifest and its config.json is
    this task's; with ``keep_failed`` a recorded failure counts as finished too. A killed
    run with an intact checkpoint is not moved: it resumes from it.
    """
    finished: dict[str, RunResult] = {}
    todo: list[tuple[RunTask, str | None]] = []
    for task in tasks:
        run_dir = Path(task.run_dir)
        if not run_dir.is_dir() or not any(run_dir.iterdir()):
            todo.append((task, None))
            continue
        status = R.run_status(run_dir)
        defaults = config_defaults(task.experiment, task.module)
        why = store.why_not_done(run_dir, task_identity(task), defaults)
        if why is None or (keep_failed and status == "failed"):
            finished[task.run_id] = skipped_result(task)
        elif checkpoints.resumable(run_dir, task_identity(task), defaults) is not None:
            todo.append((task, None))  # killed after a checkpoint: resumed in place
        else:
            todo.append((task, why))
    return finished, todo
