"""The results layout on disk, atomic writes and readers.

One run directory::

    RUN_DIR/
      config.json              {"experiment", "seed", "config": {...full resolved config}}
      meta.json                status (running|done|failed), git SHA, package versions,
                               host, start/end times, timings, summary, traceback on failure
      trials.parquet           one row per trial: "trial" + the run's per-trial metrics
      steps/trial_000.parquet  one row per step of trial 0: "trial", "step" + step columns
      arrays/trial_000.npz     the trial's arrays (e.g. qpos (T, nq), dt)
      models/trial_000.npz     the model after trial 0 (``model.save(path)``)

A sweep directory holds ``sweep.json`` (experiment, base config, grid, seeds),
``runs/<setting>/seed_<k>/`` run directories and ``summary.parquet``.

Every file is written to a temporary name in the same directory, flushed to disk and
renamed into place (``os.replace`` is atomic on POSIX), so a killed process leaves either
the old file or the new one, never a torn one. Set ``TRMBRL_FSYNC=1`` to also flush each
file to disk before the rename (durable across power loss, slower). A run counts as finished only once its
``meta.json`` says ``"done"``, which is written last.
"""

from __future__ import annotations

import contextlib
import fnmatch
import hashlib
import io
import json
import os
import platform
import socket
import subprocess
import zipfile
from collections.abc import Iterator
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from trmbrl.errors import TrmbrlError

CONFIG, META, TRIALS = "config.json", "meta.json", "trials.parquet"
STEPS_DIR, ARRAYS_DIR, MODELS_DIR = "steps", "arrays", "models"
SWEEP, SUMMARY = "sweep.json", "summary.parquet"
QUARANTINE = "quarantine"
CHECKPOINT_DIR = "checkpoint"  # an unfinished run's trial-level checkpoints (lab/checkpoint.py)
TRACKED_PACKAGES = (
    "trmbrl",
    "numpy",
    "scipy",
    "jax",
    "jaxlib",
    "optax",
    "mujoco",
    "gymnasium",
    "pyarrow",
    "matplotlib",
    "tyro",
    "rich",
    "ray",
)


# The rename alone is atomic against a killed process, which is what resuming needs; an
# fsync per file also survives a power loss but costs milliseconds per write.
FSYNC = os.environ.get("TRMBRL_FSYNC", "0") == "1"


class ResultsError(TrmbrlError):
    """A results directory is missing a file or does not match what was asked."""


def error_text(exc: BaseException) -> str:
    """One line for an error: ``No space left on device: /path`` for an OSError."""
    if isinstance(exc, OSError):
        return f"{exc.strerror or exc}" + (f": {exc.filename}" if exc.filename else "")
    return str(exc)


def trial_name(trial: int) -> str:
    """File stem of a trial, e.g. ``trial_007`` (zero-padded so names sort)."""
    return f"trial_{trial:03d}"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path with the same suffix as ``path``; rename it over ``path`` on exit.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        yield tmp
        if FSYNC:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON: {value!r}")


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented JSON atomically (NumPy scalars and arrays allowed)."""
    text = json.dumps(obj, indent=2, sort_keys=True, default=_json_default, allow_nan=True)
    return atomic_write_bytes(path, (text + "\n").encode())


def write_result(out_dir: str | os.PathLike, stem: str, result: Any, lines: list[str]) -> Path:
    """Write ``STEM.json`` (``result``) and ``STEM.md`` (``lines``) atomically into
    ``out_dir``, print the markdown, and return the ``.md`` path."""
    out_dir = Path(out_dir)
    atomic_write_json(out_dir / f"{stem}.json", result)
    text = "\n".join(lines) + "\n"
    print(text)
    return atomic_write_bytes(out_dir / f"{stem}.md", text.encode())


def atomic_write_parquet(path: str | os.PathLike, table: pa.Table) -> Path:
    """Write a pyarrow table to a parquet file atomically."""
    buf = io.BytesIO()
    pq.write_table(table, buf)
    return atomic_write_bytes(path, buf.getvalue())


def atomic_write_npz(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> Path:
    """Write arrays to an (uncompressed) npz file atomically."""
    buf = io.BytesIO()
    np.savez(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    return atomic_write_bytes(path, buf.getvalue())


def read_json(path: str | os.PathLike) -> dict[str, Any]:
    """Read a JSON object, raising a ResultsError that names the path if it is missing,
    unreadable or corrupt."""
    path = Path(path)
    if not path.exists():
        raise ResultsError(f"{path} does not exist")
    try:
        obj = json.loads(path.read_bytes())
    except OSError as exc:
        raise ResultsError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except ValueError as exc:  # JSONDecodeError and UnicodeDecodeError
        raise ResultsError(f"{path} is corrupt (not JSON: {exc})") from exc
    if not isinstance(obj, dict):
        raise ResultsError(f"{path} is corrupt (a JSON {type(obj).__name__}, not an object)")
    return obj


@contextlib.contextmanager
def _reading(path: Path, what: str) -> Iterator[None]:
    """Turn a reader's parse or I/O error into a ResultsError naming the file."""
    try:
        yield
    except ResultsError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, pa.ArrowException) as exc:
        raise ResultsError(
            f"{path} is corrupt or unreadable ({what}: {type(exc).__name__}: "
            f"{exc}); resume the sweep to redo its run"
        ) from exc


def now_iso() -> str:
    """Current UTC time as ISO 8601 with seconds, e.g. ``2026-12-13T21:30:00.123+00:00``."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def run_status(run_dir: str | os.PathLike) -> str:
    """Return ``"done"``, ``"failed"``, ``"running"`` (started, unfinished), ``"missing"``,
    or ``"corrupt"`` (meta.json unreadable)."""
    meta = Path(run_dir) / META
    if not meta.exists():
        return "missing"
    try:
        return str(read_json(meta).get("status", "running"))
    except ResultsError:
        return "corrupt"


def is_run_dir(path: str | os.PathLike) -> bool:
    """True if ``path`` holds a run's ``config.json``."""
    return (Path(path) / CONFIG).is_file()


def is_sweep_dir(path: str | os.PathLike) -> bool:
    """True if ``path`` holds a sweep's ``sweep.json``."""
    return (Path(path) / SWEEP).is_file()


def report_dir(runs) -> Path:
    """The sweep directory that holds ``runs`` (or their common parent), where ``trmbrl
    plot`` writes its ``figures/`` by default."""
    base = Path(os.path.commonpath([str(p) for p in runs]))
    return next((d for d in (base, *base.parents) if is_sweep_dir(d)), base)


def find_runs(path: str | os.PathLike) -> list[Path]:
    """Return the run directories at or below ``path``, sorted by path."""
    path = Path(path)
    if is_run_dir(path):
        return [path]
    # Runs moved aside on resume (quarantine/) are kept for inspection, not results.
    return sorted(p.parent for p in path.rglob(CONFIG) if QUARANTINE not in p.relative_to(path).parts)


def finished_runs(paths) -> list[Path]:
    """The finished (``"done"``) runs at or below each of ``paths``, in order.

    A sweep still in flight holds started runs whose tables are partial; an analysis that
    read them would mix a run's first trials with other runs' whole learning curves.
    """
    return [run for path in paths for run in find_runs(path) if run_status(run) == "done"]


def load_trials(run_dir: str | os.PathLike) -> dict[str, np.ndarray]:
    """Per-trial metrics of a run as ``{column: array (n_trials,)}``; empty if none yet."""
    path = Path(run_dir) / TRIALS
    if not path.exists():
        return {}
    with _reading(path, "trial table"):
        return {k: np.asarray(v) for k, v in pq.read_table(path).to_pydict().items()}


def load_steps(run_dir: str | os.PathLike, trial: int | None = None) -> dict[str, np.ndarray]:
    """Per-step metrics of one trial, or of all trials concatenated, as ``{column: array}``."""
    steps = Path(run_dir) / STEPS_DIR
    files = (
        [steps / f"{trial_name(trial)}.parquet"]
        if trial is not None
        else sorted(steps.glob("trial_*.parquet"))
    )
    if trial is not None and not files[0].exists():
        raise ResultsError(f"{files[0]} does not exist")
    if not files:
        return {}
    tables = []
    for f in files:
        with _reading(f, "step table"):
            tables.append(pq.read_table(f))
    table = pa.concat_tables(tables, promote_options="default")
    return {k: np.asarray(v) for k, v in table.to_pydict().items()}


def load_arrays(run_dir: str | os.PathLike, trial: int) -> dict[str, np.ndarray]:
    """The arrays a run saved for ``trial``."""
    path = Path(run_dir) / ARRAYS_DIR / f"{trial_name(trial)}.npz"
    if not path.exists():
        raise ResultsError(f"{path} does not exist")
    with _reading(path, "arrays"), np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def model_path(run_dir: str | os.PathLike, trial: int, phase: str | None = None) -> Path:
    """Where the model after ``trial`` is saved (``trial_XXX_<phase>.npz`` for one phase's)."""
    suffix = "" if phase is None else f"_{phase}"
    return Path(run_dir) / MODELS_DIR / f"{trial_name(trial)}{suffix}.npz"


def newest_model_files(run_dir: str | os.PathLike) -> tuple[int | None, list[Path]]:
    """The newest trial a run saved models after, and those files (one per phase, or one);
    ``(None, [])`` when it saved none."""
    files = sorted((Path(run_dir) / MODELS_DIR).glob("trial_*.npz"))
    trials = [int(f.name.split("_")[1].removesuffix(".npz")) for f in files]
    if not trials:
        return None, []
    newest = max(trials)  # by number: a name sort puts trial_1000 before trial_999
    return newest, [f for f, t in zip(files, trials, strict=True) if t == newest]


def load_model(run_dir: str | os.PathLike, trial: int, model_cls: type, phase: str | None = None) -> Any:
    """Load the model saved after ``trial`` (of ``phase``, if per phase) with ``model_cls.load``."""
    path = model_path(run_dir, trial, phase)
    if not path.exists():
        raise ResultsError(f"{path} does not exist")
    return model_cls.load(path)


def fingerprint(run_dir: str | os.PathLike, ignore: tuple[str, ...] | None = None) -> str:
    """SHA-256 over a run's results: config, seed, trial and step tables, arrays and models.

    Times, host and process ids (meta.json) are left out, and so are the columns and
    arrays matching the glob patterns ``ignore`` (default: the experiment's registered
    ``wall_clock_keys``), so two runs with the same config and seed have the same
    fingerprint wherever and whenever they ran.
    """
    run_dir = Path(run_dir)
    digest = hashlib.sha256()
    cfg = read_json(run_dir / CONFIG)
    if ignore is None:
        from trmbrl.lab import registry

        try:
            ignore = registry.get(cfg["experiment"]).wall_clock_keys
        except TrmbrlError:
            ignore = ()

    def keep(name: str) -> bool:
        return not any(fnmatch.fnmatchcase(name, pattern) for pattern in ignore)

    digest.update(json.dumps([cfg["experiment"], cfg["seed"], cfg["config"]], sort_keys=True).encode())
    digest.update(json.dumps(read_json(run_dir / META).get("status")).encode())
    tables = [run_dir / TRIALS] + sorted((run_dir / STEPS_DIR).glob("*.parquet"))
    npzs = sorted((run_dir / ARRAYS_DIR).glob("*.npz")) + sorted((run_dir / MODELS_DIR).glob("*.npz"))
    for path in tables:
        if path.exists():
            digest.update(path.relative_to(run_dir).as_posix().encode())
            for name, column in pq.read_table(path).to_pydict().items():
                if not keep(name):
                    continue
                arr = np.asarray(column)
                # Object columns (nulls, strings) would hash memory addresses; use their repr.
                data = repr(column).encode() if arr.dtype == object else arr.tobytes()
                digest.update(name.encode() + data)
    for path in npzs:
        digest.update(path.relative_to(run_dir).as_posix().encode())
        with np.load(path) as data:
            for name in sorted(n for n in data.files if keep(n)):
                digest.update(name.encode() + str(data[name].dtype).encode() + data[name].tobytes())
    return digest.hexdigest()


def _git(*args: str) -> str | None:
    root = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


#: Environment variables that change the numbers a run produces: XLA's thread settings
#: change the summation order of its dot products, so a seed's results depend on them.
NUMERICS_ENV = ("XLA_FLAGS", "JAX_ENABLE_X64", "JAX_DEFAULT_MATMUL_PRECISION", "JAX_PLATFORMS")


def provenance() -> dict[str, Any]:
    """Code version and machine: git SHA and dirty flag, package versions, host, Python,
    and the :data:`NUMERICS_ENV` variables that are set."""
    versions = {}
    for name in TRACKED_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "git_sha": _git("rev-parse", "HEAD"),
        "git_dirty": None if status is None else bool(status),
        "versions": versions,
        "python": platform.python_version(),
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "numerics_env": {k: os.environ[k] for k in NUMERICS_ENV if k in os.environ},
    }
