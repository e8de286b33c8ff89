"""The ``trmbrl`` command line's types and dispatch: typed, frozen dataclasses parsed by tyro.

Every experiment's config fields become ``--field`` options of ``run`` and ``sweep`` (their
docstrings are the help text, their defaults the thesis settings); only the experiment a
command line names is imported. An unknown or misspelled option is an error that suggests
the closest option and lists all valid ones.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, Union

import tyro

from trmbrl.lab import registry


@dataclass(frozen=True)
class ListCmd:
    """List the registered experiments and environments."""

    verbose: bool = False
    """Also show every experiment's config fields, defaults and descriptions."""


@dataclass(frozen=True)
class PlotCmd:
    """Draw the figures of a run or sweep directory and write report.md next to them."""

    directory: Annotated[tyro.conf.Positional[Path], tyro.conf.arg(metavar="RUN_OR_SWEEP_DIR")]
    """A run directory (holding config.json) or a sweep directory (holding sweep.json)."""
    out: Path | None = None
    """Where to write figures and report.md (default: DIRECTORY/figures)."""


@dataclass(frozen=True)
class VideoCmd:
    """Render a recorded trial of a run to MP4 (headless MuJoCo: EGL, else OSMesa)."""

    run_dir: Annotated[tyro.conf.Positional[Path], tyro.conf.arg(metavar="RUN_DIR")]
    """The run directory."""
    trial: int | None = None
    """Trial to render (default: the last recorded one)."""
    out: Path | None = None
    """Output file (default: RUN_DIR/videos/trial_XXX.mp4)."""
    fps: float | None = None
    """Frames per second (default: real time, 1 / dt of the trial)."""
    width: int = 640
    """Frame width [px] (even)."""
    height: int = 480
    """Frame height [px] (even)."""
    camera: str | None = None
    """Name of an MJCF camera (default: a free camera over the whole model)."""


@dataclass(frozen=True)
class BenchCmd:
    """Run the benchmark scripts in benchmarks/ (each prints a table, or JSON with --json)."""

    pattern: str = "bench_*.py"
    """Glob of the scripts to run, inside benchmarks/."""
    json: bool = False
    """Pass --json to every script and print their results as one JSON object."""
    list: bool = False
    """Only list the scripts that would run."""
    script_args: tuple[str, ...] = ()
    """Extra arguments passed to every script."""
    timeout_s: float = 1800.0
    """Per-script time limit [s]; a script that exceeds it reports exit code 124."""


RUN_OPTIONS = [
    ("seed", int, 0, "Seed of the run; with the config it fully determines the run."),
    ("out", Path | None, None, "Run directory (default: runs/EXPERIMENT/run_seedS_TIME)."),
    ("overwrite", bool, False, "Redo a finished run; redo a killed one from scratch."),
    ("quiet", bool, False, "No progress bars."),
]
SWEEP_OPTIONS = [
    (
        "seeds",
        int | None,
        None,
        "Seeds per setting (SEED_START ... SEED_START+N-1); default: the experiment's, else 20.",
    ),
    ("seed_start", int, 0, "First seed."),
    (
        "grid",
        tuple[str, ...],
        (),
        "Grid items KEY=V1,V2,... (Cartesian product); default: the experiment's figure grid "
        "(see `trmbrl list --verbose`); `--grid none` runs the base config only.",
    ),
    ("workers", int, 2, "Parallel workers (1: run in this process)."),
    ("executor", Literal["local", "ray"], "local", "local process pool, or Ray (trmbrl[ray])."),
    ("address", str | None, None, "Ray cluster address (default: start a local Ray)."),
    (
        "out",
        Path | None,
        None,
        "Sweep directory (default: runs/EXPERIMENT/sweep_TIME); an existing sweep there is resumed.",
    ),
    ("keep_failed", bool, False, "Keep failed runs of an earlier invocation instead of redoing them."),
    ("quiet", bool, False, "No progress bars."),
]


@dataclass(frozen=True)
class _NoExperiment:
    """Hidden placeholder: a Union of one type collapses, and tyro would drop the subcommand."""


def _experiment_union(names: list[str]) -> object:
    choices = []
    for name in names:
        exp = registry.get(name)
        choices.append(Annotated[exp.config_cls, tyro.conf.subcommand(name, description=exp.description)])
    if len(choices) == 1:
        choices.append(Annotated[_NoExperiment, tyro.conf.subcommand("_none"), tyro.conf.Suppress])
    return Union[tuple(choices)]  # noqa: UP007 (a Union built at run time)


def _command_class(name: str, doc: str, options: list, names: list[str]) -> type:
    fields = [("experiment", Annotated[_experiment_union(names), tyro.conf.arg(name="")])]
    for opt, tp, default, help_ in options:
        fields.append((opt, Annotated[tp, tyro.conf.arg(help=help_)], dataclasses.field(default=default)))
    cls = dataclasses.make_dataclass(name, fields, frozen=True)
    cls.__doc__ = doc
    return cls


def experiment_name(argv: list[str]) -> str | None:
    """The experiment a ``run``/``sweep`` command line names (its first non-option word)."""
    if len(argv) < 2 or argv[0] not in ("run", "sweep"):
        return None
    words = [t for t in argv[1:] if not t.startswith("-")]
    known = set(registry.EXPERIMENTS)
    if not any(w in known for w in words):
        known = set(registry.names())  # experiments from entry points
    return next((w for w in words if w in known), words[0] if words else None)


def build_parser_type(name: str | None = None) -> object:
    """The tyro type of the command line; with ``name``, only that experiment is imported."""
    names = [name] if name is not None else registry.names()
    run_cls = _command_class(
        "RunCmd", "Run one run of an experiment into a run directory.", RUN_OPTIONS, names
    )
    sweep_cls = _command_class(
        "SweepCmd", "Run (or resume) a seed x grid sweep of an experiment.", SWEEP_OPTIONS, names
    )
    commands = {
        "list": ListCmd,
        "run": run_cls,
        "sweep": sweep_cls,
        "plot": PlotCmd,
        "video": VideoCmd,
        "bench": BenchCmd,
    }
    union = Union[  # noqa: UP007 (a Union built at run time)
        tuple(
            Annotated[cls, tyro.conf.subcommand(name, description=cls.__doc__)]
            for name, cls in commands.items()
        )
    ]
    return tyro.conf.CascadeSubcommandArgs[union]


def check_option_names(argv: list[str]) -> None:
    """Reject unknown ``--options`` of ``run``/``sweep`` with the list of valid ones.

    tyro already rejects them, but only suggests similar names; users of a thesis config
    with 30 fields want the full list.
    """
    from trmbrl.lab.config import flat_keys, unknown_key_error

    name = experiment_name(argv)
    if name is None:
        return
    if name not in registry.EXPERIMENTS and name not in registry.names():
        raise unknown_key_error(name, registry.names(), "the experiment registry")
    exp = registry.get(name)
    options = RUN_OPTIONS if argv[0] == "run" else SWEEP_OPTIONS
    valid = [k.replace("_", "-") for k in flat_keys(exp.config_cls)] + [
        o[0].replace("_", "-") for o in options
    ]
    # tyro negates a flag at its last name: --no-quiet, but --loop.no-belief-noise
    negated = {f"{head}{dot}no-{leaf}" for head, dot, leaf in (k.rpartition(".") for k in valid)}
    accepted = set(valid) | negated | {"help", "h"}
    for token in argv[2:]:
        if token.startswith("--") and token != "--":
            key = token[2:].split("=", 1)[0].replace("_", "-")
            if key not in accepted:
                where = f"trmbrl {argv[0]} {name}"
                raise unknown_key_error(key, valid, where)


def _dispatch(cmd: object, name: str | None) -> int:
    from trmbrl.lab import commands as C

    if isinstance(cmd, ListCmd):
        from trmbrl.lab.listing import list_experiments

        list_experiments(cmd.verbose)
    elif isinstance(cmd, PlotCmd):
        C.plot(cmd.directory, cmd.out)
    elif isinstance(cmd, VideoCmd):
        C.video(cmd.run_dir, cmd.trial, cmd.out, cmd.fps, cmd.width, cmd.height, cmd.camera)
    elif isinstance(cmd, BenchCmd):
        return C.bench(cmd.pattern, cmd.json, cmd.list, cmd.script_args, cmd.timeout_s)
    elif type(cmd).__name__ == "RunCmd":
        exp = registry.get(name)
        C.run_one(exp, cmd.experiment, cmd.seed, cmd.out, cmd.overwrite, cmd.quiet)
    else:
        exp = registry.get(name)
        result = C.sweep(
            exp,
            cmd.experiment,
            seeds=cmd.seeds,
            seed_start=cmd.seed_start,
            grid=cmd.grid,
            workers=cmd.workers,
            executor=cmd.executor,
            address=cmd.address,
            out=cmd.out,
            keep_failed=cmd.keep_failed,
            quiet=cmd.quiet,
        )
        # The sweep ran to the end, but a script should notice runs that failed.
        return 1 if any(r.status == "failed" for r in result.results) else 0
    return 0


def run(argv: list[str]) -> int:
    """Parse ``argv`` and run the command; TrmbrlErrors propagate to ``trmbrl.cli.main``."""
    check_option_names(argv)
    name = experiment_name(argv)
    cmd = tyro.cli(
        build_parser_type(name),
        args=argv,
        prog="trmbrl",
        description="Task-relevant model-based RL: experiments, sweeps, plots, videos.",
    )
    return _dispatch(cmd, name)
