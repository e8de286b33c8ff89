"""What each ``trmbrl`` subcommand does, as plain functions (``trmbrl.cli`` parses arguments).

Each function takes resolved, typed arguments and prints to a rich console; errors are
:class:`~trmbrl.errors.TrmbrlError` subclasses that the CLI turns into one-line messages.
"""

from __future__ import annotations

import contextlib
import dataclasses
import glob
import inspect
import io
import json
import os
import subprocess
import sys
import time
import typing
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table
from rich.text import Text

from trmbrl.errors import ConfigError, TrmbrlError
from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab.config import config_from_dict, flat_keys, unknown_key_error
from trmbrl.lab.listing import DEFAULT_SEEDS

console = Console()


def _say(text: str) -> None:
    """Print one unwrapped line (paths must survive copy-paste and scripts)."""
    console.print(text, soft_wrap=True, highlight=False, markup=False)


def _stamp() -> str:
    return datetime.now(UTC).strftime("%Y%m%d-%H%M%S")


def parse_grid(exp: registry.Experiment, items: Sequence[str]) -> dict[str, list]:
    """Parse ``KEY=V1,V2,...`` grid items into ``{key: [typed values]}``.

    Each value is parsed by tyro as the field's type, like the ``--KEY`` option (a
    tuple-valued field takes its entries separated by spaces: ``lengths="1 2,3 4"``);
    the config's own validation runs when the sweep builds each setting.

    Raises:
        ConfigError: An item lacks ``=``, a key is not a config field (listing the valid
            keys), a key repeats, or a value does not parse.
    """
    valid = flat_keys(exp.config_cls)
    grid: dict[str, list] = {}
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip().lstrip("-").replace("-", "_")
        if not sep or not values:
            raise ConfigError(f"grid item {item!r} must look like KEY=V1,V2 (e.g. gain=0.25,0.5)")
        if key not in valid:
            raise unknown_key_error(key, valid, f"the grid of {exp.name}")
        if key in grid:
            raise ConfigError(f"grid key {key!r} given twice")
        import tyro

        hint = _field_hint(exp, key)
        holder = dataclasses.make_dataclass("GridValue", [("value", hint)], frozen=True)
        parsed = []
        for text in values.split(","):
            with contextlib.redirect_stderr(io.StringIO()):
                try:
                    parsed.append(tyro.cli(holder, args=["--value", *text.split()]).value)
                except SystemExit:
                    name = getattr(hint, "__name__", None) or str(hint)
                    raise ConfigError(f"grid value {text!r} for {key} does not parse as {name}") from None
        grid[key] = parsed
    return grid


def _field_hint(exp: registry.Experiment, key: str) -> Any:
    cls: Any = exp.config_cls
    for part in key.split("."):
        cls = typing.get_type_hints(cls)[part]
    return cls


def run_one(
    exp: registry.Experiment, config: Any, seed: int, out: Path | None, overwrite: bool, quiet: bool
) -> Path:
    """Execute one run into ``out`` (default ``runs/<exp>/run_seed<S>_<time>``)."""
    from trmbrl.lab import checkpoint as checkpoints
    from trmbrl.lab import store
    from trmbrl.lab.progress import SweepProgress, summary_table
    from trmbrl.lab.runner import execute, make_task, task_identity
    from trmbrl.lab.sweep import check_seeds

    check_seeds([seed])
    run_dir = Path(out or f"runs/{exp.name}/run_seed{seed}_{_stamp()}")
    store.check_writable_run_dir(run_dir)  # refuses a foreign directory before any write
    if R.run_status(run_dir) == "done" and not overwrite:
        raise R.ResultsError(f"{run_dir} already holds a finished run; pass --overwrite to redo it")
    task = make_task(exp, config, seed, run_dir, run_id=f"seed_{seed}")
    if not overwrite and (resume := checkpoints.resumable(run_dir, task_identity(task))) is not None:
        _say(f"{run_dir} was killed after trial {resume.n_trials - 1}: resuming from its checkpoint")
    with SweepProgress(1, enabled=not quiet) as progress:
        result = execute(task, progress.event, replace_done=True, resume=not overwrite)
        progress.result(result)
    console.print(summary_table([result], exp.plot.headline, title=f"{exp.name} run"))
    _say(f"run directory: {run_dir}")
    if result.status == "failed":
        raise TrmbrlError(f"run failed: {result.error} (traceback in {run_dir / R.META})")
    return run_dir


def sweep(
    exp: registry.Experiment,
    base: Any,
    *,
    seeds: int | None,
    seed_start: int,
    grid: Sequence[str],
    workers: int,
    executor: str,
    address: str | None,
    out: Path | None,
    keep_failed: bool,
    quiet: bool,
):
    """Run or resume a sweep; print the summary table and the resume command."""
    from trmbrl.lab import sweep as S
    from trmbrl.lab.executors import make_executor
    from trmbrl.lab.progress import SweepProgress, failures_table, summary_table

    if seeds is None:
        seeds = exp.default_seeds or DEFAULT_SEEDS
    if seeds < 1:
        raise ConfigError(f"--seeds must be >= 1, got {seeds}")
    if not 0 <= seed_start <= S.MAX_SEED - seeds + 1:
        raise ConfigError(
            f"--seed-start must be in [0, {S.MAX_SEED - seeds + 1}] for "
            f"--seeds {seeds} (seeds are at most {S.MAX_SEED}), got {seed_start}"
        )
    if not grid and exp.default_grid:
        grid = exp.default_grid
        _say(f"default grid of {exp.name}: {' '.join(grid)}")
    elif tuple(grid) == ("none",):
        grid = ()
    parsed = parse_grid(exp, grid)
    sweep_dir = Path(out or f"runs/{exp.name}/sweep_{_stamp()}")
    seed_list = list(range(seed_start, seed_start + seeds))
    tasks = S.plan(exp, base, parsed, seed_list, sweep_dir, provenance={})  # validates first
    S.check_sweep_dir(sweep_dir.resolve())
    n_runs, n_finished = len(tasks), len(S.split_finished(tasks, keep_failed)[0])
    _say(f"sweep {exp.name}: {n_runs} runs ({n_finished} finished earlier) -> {sweep_dir}")
    started = time.perf_counter()
    runner = make_executor(executor, workers, address, preload=(exp.module,))
    try:
        with SweepProgress(n_runs, n_finished, enabled=not quiet) as progress:
            result = S.run_sweep(
                exp,
                base,
                seeds=seed_list,
                sweep_dir=sweep_dir,
                executor=runner,
                grid=parsed,
                emit=progress.event,
                on_result=progress.result,
                rerun_failed=not keep_failed,
                started_at=started,
                on_warning=lambda text: console.print(Text("warning: ", "yellow") + Text(text)),
            )
    except KeyboardInterrupt:
        console.print(f"[yellow]interrupted[/yellow]; run the same command with --out {sweep_dir} to resume")
        raise SystemExit(130) from None
    finally:
        runner.close()
    console.print(summary_table(result.results, exp.plot.headline, title=f"{exp.name} sweep"))
    failures = failures_table(result.results)
    if failures is not None:
        console.print(failures)
    console.print(
        f"{len(result.executed)} runs executed, {len(result.results) - len(result.executed)} "
        f"skipped, wall {result.wall_s:.1f} s, overhead {100 * result.overhead:.1f} % "
        f"of {result.workers} worker(s)"
    )
    _say(f"results: {sweep_dir}   (resume: same command with --out {sweep_dir})")
    return result


def plot(directory: Path, out: Path | None) -> list[Path]:
    """Draw a run's or sweep's figures and report.md; print the written paths."""
    from trmbrl.lab.report import make_report

    written = make_report(directory, out)
    for path in written:
        _say(str(path))
    return written


def video(
    run_dir: Path,
    trial: int | None,
    out: Path | None,
    fps: float | None,
    width: int,
    height: int,
    camera: str | None,
) -> Path:
    """Render a recorded trial of a run to MP4 (default ``RUN_DIR/videos/trial_XXX.mp4``)."""
    from trmbrl.lab.video import Camera, render_states_to_mp4

    for name, value in (("--width", width), ("--height", height)):
        if value < 2 or value % 2:
            raise ConfigError(f"{name} must be an even number of pixels >= 2, got {value}")
    if fps is not None and not 0 < fps < float("inf"):
        raise ConfigError(f"--fps must be a positive number, got {fps}")
    if out is not None and Path(out).is_dir():
        raise R.ResultsError(f"--out {out} is a directory; give the path of the .mp4 file")
    cfg = R.read_json(Path(run_dir) / R.CONFIG)
    exp = registry.get(cfg["experiment"])
    if exp.mujoco_model is None:
        raise TrmbrlError(f"experiment {exp.name!r} has no MuJoCo scene to render")
    n = len(R.load_trials(run_dir).get("trial", []))
    if n == 0:
        raise R.ResultsError(f"{run_dir} has no recorded trials yet")
    trial = n - 1 if trial is None else trial
    if not 0 <= trial < n:
        raise ConfigError(f"--trial must be in [0, {n - 1}] for {run_dir}, got {trial}")
    arrays = R.load_arrays(run_dir, trial)
    if "qpos" not in arrays:
        raise R.ResultsError(f"trial {trial} of {run_dir} saved no qpos; keys: {sorted(arrays)}")
    config = config_from_dict(exp.config_cls, cfg["config"])
    if "arrays" in inspect.signature(exp.mujoco_model).parameters:  # a scene per trial
        model = exp.mujoco_model(config, cfg["seed"], arrays=arrays)
    else:
        model = exp.mujoco_model(config, cfg["seed"])
    fps = fps or (1.0 / float(arrays["dt"]) if "dt" in arrays else 30.0)
    path = Path(out or Path(run_dir) / "videos" / f"{R.trial_name(trial)}.mp4")
    render_states_to_mp4(
        model,
        arrays["qpos"],
        arrays.get("qvel"),
        path=path,
        fps=fps,
        width=width,
        height=height,
        camera=Camera(name=camera),
        mocap_pos=arrays.get("mocap_pos"),
    )
    _say(f"video: {path}")
    return path


BENCHMARKS = Path(__file__).resolve().parents[3] / "benchmarks"


def find_benchmarks(pattern: str = "bench_*.py") -> list[Path]:
    """Benchmark scripts matching ``pattern`` in this source checkout's ``benchmarks/``.

    Only that folder is searched (never the current directory's, which may hold anyone's
    scripts), and the pattern is a file-name glob: it cannot reach outside the folder.

    Raises:
        ConfigError: ``pattern`` names a path. ResultsError: no benchmarks/ folder.
    """
    if "/" in pattern or "\\" in pattern or pattern.startswith(".") or ".." in pattern:
        raise ConfigError(
            f"--pattern must be a file-name glob inside benchmarks/ (e.g. 'bench_s*.py'), got {pattern!r}"
        )
    if not BENCHMARKS.is_dir():
        raise R.ResultsError(
            f"no benchmarks/ folder at {BENCHMARKS} (it ships with the source checkout, not the wheel)"
        )
    return sorted(
        p
        for p in map(Path, glob.glob(str(BENCHMARKS / pattern)))
        if p.is_file() and p.suffix == ".py" and p.parent == BENCHMARKS
    )


def bench(pattern: str, as_json: bool, only_list: bool, script_args: Sequence[str], timeout_s: float) -> int:
    """Run every matching benchmark script; print a table (or JSON); return the worst rc."""
    scripts = find_benchmarks(pattern)
    if only_list or not scripts:
        for s in scripts:
            _say(str(s))
        return 0
    rows, outputs, worst = [], {}, 0
    for script in scripts:
        args = [sys.executable, str(script), *script_args, *(["--json"] if as_json else [])]
        start = time.perf_counter()
        try:
            proc = subprocess.run(
                args, capture_output=as_json, text=True, timeout=timeout_s, env=dict(os.environ)
            )
            rc = proc.returncode
        except subprocess.TimeoutExpired:
            proc, rc = None, 124
        rows.append((script.name, rc, time.perf_counter() - start))
        worst = max(worst, rc)
        if as_json and proc is not None:
            try:
                outputs[script.name] = json.loads(proc.stdout)
            except json.JSONDecodeError:
                outputs[script.name] = {"rc": rc, "stdout": proc.stdout[-2000:]}
    if as_json:
        print(json.dumps(outputs, indent=2))
    else:
        table = Table(title="benchmarks")
        for col in ("script", "exit code", "wall [s]"):
            table.add_column(col)
        for name, rc, wall in rows:
            table.add_row(name, str(rc), f"{wall:.1f}")
        console.print(table)
    return worst
