"""rich progress bars for sweeps (runs), the active runs (their trials), and summary tables.

:class:`SweepProgress` consumes the runs' events (``start``, ``trial``, ``end``; see
:mod:`trmbrl.lab.runner`) and their results: one bar counts finished runs of the
sweep, one counts all trials, and one bar per active run counts its trials. It draws on
stderr so that stdout stays clean for tables and paths. :func:`summary_table` is the table
printed at the end: one row per setting with the headline metric's mean ± 95 % CI over
seeds, then one row per failed run with its error.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from trmbrl.lab.runner import Event, RunResult
from trmbrl.lab.stats import mean_ci


class SweepProgress:
    """Progress of a sweep: a context manager fed with events and results.

    Args:
        n_runs: Runs in the sweep, finished ones included.
        n_finished: Runs already finished before this invocation (skipped).
        console: Where to draw (default: stderr).
        enabled: False draws nothing (for tests and ``--quiet``).
    """

    def __init__(
        self, n_runs: int, n_finished: int = 0, *, console: Console | None = None, enabled: bool = True
    ):
        self.console = console or Console(stderr=True)
        self.enabled = enabled
        self.n_runs = n_runs
        self._progress = Progress(
            TextColumn("{task.description:<28}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=self.console,
            disable=not enabled,
            transient=False,
            refresh_per_second=4,
        )
        self._sweep = self._progress.add_task("sweep (runs)", total=n_runs, completed=n_finished)
        self._trials = self._progress.add_task("trials (all runs)", total=None)
        self._active: dict[str, TaskID] = {}
        self._expected: dict[str, int] = {}
        self._done_trials: dict[str, int] = defaultdict(int)
        self._to_start = n_runs - n_finished

    def __enter__(self) -> SweepProgress:
        self._progress.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._progress.stop()

    def event(self, event: Event) -> None:
        """Handle a run's progress event."""
        kind, run_id, payload = event
        if kind == "start" and run_id not in self._active:
            self._active[run_id] = self._progress.add_task(f"  run {run_id}", total=None)
        elif kind == "trial" and run_id in self._active:
            trial, expected = payload
            self._done_trials[run_id] = trial + 1
            if expected is not None and run_id not in self._expected:
                self._expected[run_id] = expected
                # Until every run has started, assume the others expect as many trials.
                total = sum(self._expected.values()) + expected * (self._to_start - len(self._expected))
                self._progress.update(self._trials, total=max(total, 1))
            self._progress.update(self._active[run_id], completed=trial + 1, total=expected)
            self._progress.update(self._trials, completed=sum(self._done_trials.values()))
        elif kind == "end" and run_id in self._active:
            self._progress.remove_task(self._active.pop(run_id))

    def result(self, result: RunResult) -> None:
        """Handle a finished run (skipped ones are already counted)."""
        if result.run_id in self._active:
            self._progress.remove_task(self._active.pop(result.run_id))
        if result.status != "skipped":
            self._progress.advance(self._sweep)
        if result.status == "failed":
            self.console.print(f"[red]run {result.run_id} failed:[/red] {result.error}")


def _fmt(mean: float, half: float) -> str:
    if not np.isfinite(mean):
        return "-"
    return f"{mean:.4g}" if not np.isfinite(half) else f"{mean:.4g} ± {half:.2g}"


def summary_table(
    results: Sequence[RunResult], headline: str | None = None, title: str = "sweep summary"
) -> Table:
    """One row per setting: runs done/failed, trials, headline mean ± 95 % CI, run time.

    Args:
        results: Results of all runs (skipped ones count as done).
        headline: Summary metric to aggregate; default: the first numeric one found.
        title: Table title.
    """
    if headline is None:
        headline = next(
            (
                k
                for r in results
                for k, v in r.summary.items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)
            ),
            None,
        )
    by_setting: dict[str, list[RunResult]] = defaultdict(list)
    for r in results:
        by_setting[r.setting].append(r)
    table = Table(title=title)
    for col in ("setting", "done", "failed", "trials", f"{headline or '-'} (mean ± 95% CI)", "run time [s]"):
        table.add_column(escape(col), justify="left" if col == "setting" else "right")
    for setting, rows in by_setting.items():
        ok = [r for r in rows if r.status in ("done", "skipped")]
        values = [float(r.summary.get(headline, np.nan)) for r in ok] if headline else []
        mean, half = mean_ci(np.array(values)) if values else (np.nan, np.nan)
        run_s = np.mean([r.run_s for r in ok]) if ok else np.nan
        table.add_row(
            setting,
            str(len(ok)),
            str(len(rows) - len(ok)),
            str(sum(r.n_trials for r in ok)),
            _fmt(float(mean), float(half)),
            f"{run_s:.3g}" if np.isfinite(run_s) else "-",
        )
    return table


def failures_table(results: Sequence[RunResult]) -> Table | None:
    """One row per failed run with its error and run directory, or None if none failed."""
    failed = [r for r in results if r.status == "failed"]
    if not failed:
        return None
    table = Table(title="failed runs (tracebacks in meta.json)")
    for col in ("run", "error", "run dir"):
        table.add_column(escape(col))
    for r in failed:
        table.add_row(r.run_id, r.error or "?", r.run_dir)
    return table
