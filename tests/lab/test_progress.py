"""Progress bars follow the runs' events; the summary table aggregates independently checked numbers."""

from __future__ import annotations

import io

import numpy as np
from rich.console import Console
from scipy import stats as sps

from trmbrl.lab.progress import SweepProgress, failures_table, summary_table
from trmbrl.lab.runner import RunResult


def _result(run_id, setting, seed, status="done", err=0.1, error=None):
    return RunResult(
        run_id,
        setting,
        seed,
        f"/r/{run_id}",
        status,
        n_trials=3,
        summary={"final_error": err},
        run_s=1.0,
        error=error,
    )


def _render(renderable) -> str:
    buf = io.StringIO()
    Console(file=buf, width=200).print(renderable)
    return buf.getvalue()


def test_progress_counts_runs_and_trials():
    console = Console(file=io.StringIO(), width=120)
    with SweepProgress(3, n_finished=1, console=console) as progress:
        progress.event(("start", "a", None))
        progress.event(("trial", "a", (0, 4)))
        progress.event(("trial", "a", (1, 4)))
        tasks = {t.description.strip(): t for t in progress._progress.tasks}
        assert tasks["run a"].completed == 2 and tasks["run a"].total == 4
        # 2 runs still to run, each assumed to expect 4 trials until it starts.
        assert tasks["trials (all runs)"].total == 8 and tasks["trials (all runs)"].completed == 2
        progress.event(("end", "a", "done"))
        progress.result(_result("a", "base", 0))
        progress.event(("trial", "late", (0, 4)))  # an event after its run ended is ignored
        sweep = next(t for t in progress._progress.tasks if t.description.startswith("sweep"))
        assert sweep.completed == 2 and sweep.total == 3
        assert [t.description for t in progress._progress.tasks][2:] == []


def test_summary_table_mean_and_ci():
    errs = [0.1, 0.2, 0.4]
    results = [_result(f"s/{i}", "s", i, err=e) for i, e in enumerate(errs)]
    results.append(_result("s/9", "s", 9, status="failed", error="RuntimeError: boom"))
    results.append(_result("t/0", "t", 0, status="skipped", err=0.3))
    text = _render(summary_table(results, "final_error"))
    lo, hi = sps.t.interval(0.95, 2, loc=np.mean(errs), scale=sps.sem(errs))
    assert f"{np.mean(errs):.4g} ± {(hi - lo) / 2:.2g}" in text
    row_s = next(line for line in text.splitlines() if "│ s " in line)
    assert "│    3 │      1 │" in row_s  # 3 done, 1 failed
    assert "0.3" in next(line for line in text.splitlines() if "│ t " in line)
    assert "run time [s]" in text  # a unit in brackets is not taken for rich markup
    failures = _render(failures_table(results))
    assert "RuntimeError: boom" in failures and "s/9" in failures
    assert failures_table(results[:3]) is None
