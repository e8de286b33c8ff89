"""Sweep overhead: share of a K-worker sweep's wall time spent outside the runs themselves.

Target (issue 4): a 20-seed toy sweep on 2 workers spends <= 5 % of its wall time on
process start, I/O and progress. Two measures are reported:

- **in-sweep accounting**: ``1 - sum(run_s) / (K * wall)``, where ``run_s`` is each run's
  time inside its run function minus the recorder's writes, measured in the worker. This
  is the target's definition: everything else a worker does (spawn, imports, config
  and meta files, results I/O, events, idling at the end) counts as overhead.
- **vs bare baseline** (measured in the same invocation): the same runs executed
  back to back in this process with a NullRecorder (no files at all), divided by K,
  against the sweep's wall time. This also charges the sweep for the CPU contention of
  running K runs at once, so on a shared machine it is the pessimistic number.

Usage::

    python benchmarks/bench_sweep.py                      # 20 seeds, 2 workers, demo_quadratic
    python benchmarks/bench_sweep.py --experiment toy_tracking --baseline none \
        --set trials=2 iterations=10 fit_restarts=1           # ~5 min on 2 cores
    python benchmarks/bench_sweep.py --json

For ``demo_quadratic`` the per-run work is calibrated so that one run lasts about
``--run-s`` seconds (its defaults take milliseconds, which no real experiment does).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.lab import registry
from trmbrl.lab import sweep as S
from trmbrl.lab.commands import parse_grid
from trmbrl.lab.config import replace_fields
from trmbrl.lab.executors import make_executor
from trmbrl.lab.progress import SweepProgress
from trmbrl.lab.recorder import NullRecorder

TARGET = 0.05


def bare_run_s(exp: registry.Experiment, config, seed: int) -> float:
    """Seconds of one run with no files written (the baseline's unit of work)."""
    start = time.perf_counter()
    exp.run(config, seed, NullRecorder())
    return time.perf_counter() - start


def calibrate(exp: registry.Experiment, config, run_s: float):
    """Set demo_quadratic's ``work`` so that one bare run takes about ``run_s`` seconds."""
    probe = dataclasses.replace(config, work=200)
    per_unit = bare_run_s(exp, probe, 0) / (200 * config.trials)
    return dataclasses.replace(config, work=max(1, int(run_s / (per_unit * config.trials))))


def measure(args) -> dict:
    exp = registry.get(args.experiment)
    overrides = {k: v[0] for k, v in parse_grid(exp, args.set).items()}  # typed like the CLI
    config = replace_fields(exp.config_cls(), overrides)
    if args.experiment == "demo_quadratic" and args.calibrate:
        config = calibrate(exp, config, args.run_s)
    seeds = list(range(args.seeds))

    n_base = {"all": len(seeds), "sample": min(4, len(seeds)), "none": 0}[args.baseline]
    baseline = [bare_run_s(exp, config, s) for s in seeds[:n_base]]
    bare_per_run = sum(baseline) / len(baseline) if baseline else float("nan")

    first_start: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        console = Console(file=io.StringIO(), force_terminal=True, width=120)  # drawn, not shown
        t0 = time.perf_counter()
        executor = make_executor("local", args.workers, preload=(exp.module,))
        try:
            with SweepProgress(len(seeds), console=console) as progress:

                def emit(event):
                    if event[0] == "start" and not first_start:
                        first_start.append(time.perf_counter() - t0)
                    progress.event(event)

                result = S.run_sweep(
                    exp,
                    config,
                    seeds=seeds,
                    sweep_dir=Path(tmp) / "sweep",
                    executor=executor,
                    emit=emit,
                    on_result=progress.result,
                    started_at=t0,
                )
        finally:
            executor.close()
        wall = time.perf_counter() - t0
    failed = [r for r in result.results if r.status != "done"]
    if failed:
        raise SystemExit(f"{len(failed)} runs failed, e.g. {failed[0].error}")
    k = args.workers
    run_s = sum(r.run_s for r in result.results)
    io_s = sum(r.io_s for r in result.results)
    bare_total = bare_per_run * len(seeds)
    return {
        "experiment": exp.name,
        "seeds": len(seeds),
        "workers": k,
        "config": dataclasses.asdict(config),
        "bare_run_s_mean": bare_per_run,
        "baseline_runs": len(baseline),
        "sweep_wall_s": wall,
        "sum_run_s": run_s,
        "sum_io_s": io_s,
        "first_run_start_s": first_start[0] if first_start else None,
        "overhead_in_sweep": 1.0 - run_s / (k * wall),
        "overhead_vs_bare": 1.0 - (bare_total / k) / wall,
        "io_share": io_s / (k * wall),
        "target": TARGET,
        "met": 1.0 - run_s / (k * wall) <= TARGET,
    }


def print_table(m: dict) -> None:
    table = Table(title=f"sweep overhead: {m['experiment']}, {m['seeds']} seeds, {m['workers']} workers")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = [
        ("bare run (baseline, this process, no files) [s]", f"{m['bare_run_s_mean']:.3f}"),
        ("sweep wall time [s]", f"{m['sweep_wall_s']:.2f}"),
        ("sum of in-run times [s]", f"{m['sum_run_s']:.2f}"),
        ("sum of results I/O [s]", f"{m['sum_io_s']:.3f}"),
        ("first run started after [s] (pool spawn)", f"{m['first_run_start_s']:.2f}"),
        ("I/O share of worker time", f"{100 * m['io_share']:.2f} %"),
        ("overhead, in-sweep accounting (target <= 5 %)", f"{100 * m['overhead_in_sweep']:.2f} %"),
        ("overhead vs bare baseline / K (incl. contention)", f"{100 * m['overhead_vs_bare']:.2f} %"),
        ("target met", "yes" if m["met"] else "NO"),
    ]
    for name, value in rows:
        table.add_row(escape(name), value)
    Console().print(table)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--experiment", default="demo_quadratic")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--run-s", type=float, default=1.5, help="target bare run length [s] (demo)")
    parser.add_argument("--no-calibrate", dest="calibrate", action="store_false")
    parser.add_argument("--set", nargs="*", default=[], help="config overrides KEY=VALUE")
    parser.add_argument(
        "--baseline",
        choices=["all", "sample", "none"],
        default="all",
        help="bare baseline over every seed, the first 4, or none (slow experiments)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    m = measure(args)
    if args.json:
        print(json.dumps(m, indent=2))
    else:
        print_table(m)
    return 0


if __name__ == "__main__":
    sys.exit(main())
