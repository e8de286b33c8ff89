"""The run directory as a store that neither destroys nor forges: ownership, lock, manifest.

Three rules keep results safe (issue 16):

- **Ownership.** trmbrl only ever deletes files it wrote. A directory is ours if it holds
  our lock file, or (written before lock files existed) only names of the run layout
  (:mod:`trmbrl.lab.results`). A non-empty directory that is not ours is refused, and an
  owned one holding anything else is refused too, naming the foreign files.
- **One writer.** The writer of a run holds an exclusive ``flock`` on ``.trmbrl-lock`` in
  its directory for the whole run, and writes a random token into it. The kernel drops
  the lock when the process dies, however it dies, so a killed run never blocks a
  resume; a live writer (an orphaned worker, a second sweep) does. Before each write the
  writer checks that the lock file at the path still holds its token, so a writer whose
  directory was moved away or replaced stops instead of writing into the new one.
- **Manifest.** ``meta.json`` of a finished run lists every file of the run with its
  SHA-256; ``done`` is written only after the files on disk were checked against it, and
  a resume skips a run only if they still match. Anything else is redone, and its old
  directory is moved to ``quarantine/`` of the sweep (never deleted) with a warning.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import shutil
import socket
import uuid
from pathlib import Path
from typing import Any

from trmbrl.lab import results as R
from trmbrl.lab.config import same_config

LOCK = ".trmbrl-lock"
QUARANTINE = "quarantine"
# Derived outputs that `trmbrl plot` and `trmbrl video` write into a run directory.
DERIVED_DIRS = ("figures", "videos")
_TMP = re.compile(r"^\..+\.tmp\d+(\.\w+)?$")
_TRIAL_FILE = {
    R.STEPS_DIR: re.compile(r"^trial_\d+\.parquet$"),
    R.ARRAYS_DIR: re.compile(r"^[\w.-]+\.npz$"),
    # trial_XXX.npz, or trial_XXX_<phase>.npz for a per-phase model (results.model_path)
    R.MODELS_DIR: re.compile(r"^trial_\d+(_[\w-]+)?\.npz$"),
}


class RunLockedError(R.ResultsError):
    """Another live process is writing the run (or sweep) directory."""


def sha256_file(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _read_holder(path: Path) -> dict[str, Any]:
    try:
        holder = json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        return {}
    return holder if isinstance(holder, dict) else {}


class DirLock:
    """An exclusive, non-blocking ``flock`` on ``DIR/.trmbrl-lock`` with an owner token.

    Args:
        directory: The run or sweep directory (created if missing).
        what: Word for messages (``run`` or ``sweep``).
    """

    def __init__(self, directory: str | os.PathLike, what: str = "run"):
        self.directory, self.what = Path(directory), what
        self.path = self.directory / LOCK
        self.token: str | None = None
        self._fd: int | None = None

    def acquire(self) -> DirLock:
        """Take the lock, or raise :class:`RunLockedError` naming the live holder."""
        self.directory.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            h = _read_holder(self.path)
            raise RunLockedError(
                f"{self.directory} is being written by pid {h.get('pid', '?')} on "
                f"{h.get('host', '?')} (since {h.get('since', '?')}); two writers may not "
                f"share a {self.what} directory: wait for it, or stop that process"
            ) from None
        self.token = uuid.uuid4().hex
        text = json.dumps(
            {"token": self.token, "pid": os.getpid(), "host": socket.gethostname(), "since": R.now_iso()}
        )
        os.ftruncate(fd, 0)
        os.pwrite(fd, text.encode(), 0)
        self._fd = fd
        return self

    def owns(self) -> bool:
        """True while the lock file at the path still holds this writer's token."""
        return self.token is not None and _read_holder(self.path).get("token") == self.token

    def check(self) -> None:
        """Raise :class:`RunLockedError` if the directory was moved away or taken over."""
        if not self.owns():
            raise RunLockedError(
                f"{self.directory} was moved or taken over by another writer during this "
                f"{self.what}; stopped writing into it"
            )

    def release(self) -> None:
        """Drop the lock (the file stays: it marks the directory as trmbrl's)."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> DirLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def _is_tmp(name: str) -> bool:
    return bool(_TMP.match(name))


def foreign_files(run_dir: str | os.PathLike) -> list[str]:
    """Entries of a run directory that are not part of the run layout (relative paths)."""
    run_dir = Path(run_dir)
    foreign = []
    for entry in sorted(run_dir.iterdir()):
        name = entry.name
        if name in (R.CONFIG, R.META, R.TRIALS, LOCK) and entry.is_file() or _is_tmp(name):
            continue
        if name in _TRIAL_FILE and entry.is_dir():
            foreign += [
                f"{name}/{p.name}"
                for p in sorted(entry.iterdir())
                if not (_TRIAL_FILE[name].match(p.name) or _is_tmp(p.name)) or not p.is_file()
            ]
            continue
        if name in (*DERIVED_DIRS, R.CHECKPOINT_DIR) and entry.is_dir():
            continue
        foreign.append(name + ("/" if entry.is_dir() else ""))
    return foreign


def _legacy_run(run_dir: Path) -> bool:
    # A run written before lock files existed: config.json and meta.json of a run.
    try:
        cfg = R.read_json(run_dir / R.CONFIG)
    except R.ResultsError:
        return False
    return {"experiment", "seed"} <= set(cfg) and (run_dir / R.META).is_file()


def check_writable_run_dir(run_dir: str | os.PathLike) -> None:
    """Raise ResultsError unless ``run_dir`` is missing, empty, or a run directory of ours.

    Nothing is written or deleted; the message names what makes the directory foreign.
    """
    run_dir = Path(run_dir)
    if not run_dir.exists():
        return
    if not run_dir.is_dir():
        raise R.ResultsError(f"{run_dir} is a file, not a directory; choose another --out")
    entries = [p.name for p in run_dir.iterdir()]
    if not entries:
        return
    if R.SWEEP in entries:
        raise R.ResultsError(
            f"{run_dir} is a sweep directory, not a run directory; choose a new or empty --out"
        )
    owned = LOCK in entries or _legacy_run(run_dir)
    foreign = foreign_files(run_dir)
    if not owned or foreign:
        listed = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
        raise R.ResultsError(
            f"{run_dir} is not empty and holds files trmbrl did not write ({listed}); "
            f"refusing to overwrite it: choose a new or empty --out"
        )


def clear_own(run_dir: str | os.PathLike) -> None:
    """Delete the run's own files (never its lock, never a foreign file) before a redo."""
    run_dir = Path(run_dir)
    check_writable_run_dir(run_dir)
    for entry in run_dir.iterdir():
        if entry.name == LOCK:
            continue
        if entry.is_dir():
            shutil.rmtree(entry)
        else:
            entry.unlink()


def verify_files(run_dir: str | os.PathLike, files: dict[str, str]) -> list[str]:
    """Problems of a run's files against its manifest: missing, or a changed checksum."""
    run_dir = Path(run_dir)
    problems = []
    for name, digest in sorted(files.items()):
        path = run_dir / name
        if not path.is_file():
            problems.append(f"{name} is missing")
        elif sha256_file(path) != digest:
            problems.append(f"{name} does not match its checksum")
    return problems


def why_not_done(
    run_dir: str | os.PathLike, expect: dict[str, Any] | None = None, defaults: dict | None = None
) -> str | None:
    """None if the run is finished and intact; else why it must be redone.

    ``expect`` (``experiment``, ``seed``, ``config``) must equal its config.json, so that a
    directory holding another run is never taken for this one; with ``defaults`` (the
    config class's defaults as a dict) a field added since the run was written matches
    when it holds its default (:func:`~trmbrl.lab.config.same_config`).
    """
    run_dir = Path(run_dir)
    try:
        meta = R.read_json(run_dir / R.META)
        if meta.get("status") != "done":
            return f"its status is {meta.get('status', 'unknown')!r}"
        if "files" not in meta:  # written before manifests existed: check what we can
            return _legacy_problem(run_dir, meta)
        if not isinstance(meta["files"], dict):
            return "its meta.json has a corrupt file manifest"
        problems = verify_files(run_dir, meta["files"])
        if problems:
            return "; ".join(problems[:3]) + (" ..." if len(problems) > 3 else "")
        if expect is not None:
            return holds_other_task(run_dir, expect, defaults)
    except R.ResultsError as exc:
        return str(exc)
    return None


def holds_other_task(
    run_dir: str | os.PathLike, expect: dict[str, Any], defaults: dict | None = None
) -> str | None:
    """None if the run's config.json holds ``expect`` (see :func:`why_not_done`), else why not."""
    try:
        cfg = R.read_json(Path(run_dir) / R.CONFIG)
    except R.ResultsError as exc:
        return str(exc)
    for key, value in expect.items():
        same = (
            same_config(cfg.get(key), value, defaults)
            if key == "config" and defaults is not None
            else cfg.get(key) == value
        )
        if not same:
            return f"its config.json has a different {key}"
    return None


def _legacy_problem(run_dir: Path, meta: dict[str, Any]) -> str | None:
    """Completeness of a run without a manifest: a readable trial table with n_trials rows
    and, per trial folder the run has, one file for each trial (no checksums)."""
    n = meta.get("n_trials")
    rows = len(R.load_trials(run_dir).get("trial", []))
    if not isinstance(n, int) or rows != n:
        return f"its trials.parquet has {rows} rows but meta.json says {n!r} trials"
    for folder, suffix in ((R.STEPS_DIR, ".parquet"), (R.ARRAYS_DIR, ".npz"), (R.MODELS_DIR, ".npz")):
        if (run_dir / folder).is_dir():
            for trial in range(n):
                name = f"{folder}/{R.trial_name(trial)}{suffix}"
                if not (run_dir / name).is_file():
                    return f"{name} is missing"
    return None


def quarantine(run_dir: str | os.PathLike, sweep_dir: str | os.PathLike) -> Path:
    """Move a run directory to ``SWEEP/quarantine/<its path below runs>.<n>``; return it.

    The run's lock is held while it moves, so a live writer makes this fail with
    :class:`RunLockedError` instead of losing the directory under it.
    """
    run_dir, sweep_dir = Path(run_dir), Path(sweep_dir)
    rel = run_dir.relative_to(sweep_dir / "runs")
    base = sweep_dir / QUARANTINE / rel
    with DirLock(run_dir):
        base.parent.mkdir(parents=True, exist_ok=True)
        n = 0
        while (target := base.with_name(f"{base.name}.{n}")).exists():
            n += 1
        os.rename(run_dir, target)
    return target
