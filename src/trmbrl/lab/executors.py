"""Where runs execute: in this process, on a local process pool (default), or on Ray.

All executors take the same picklable :class:`~trmbrl.lab.runner.RunTask` list
and yield :class:`~trmbrl.lab.runner.RunResult` objects as runs finish (in
completion order), forwarding the runs' progress events to ``emit`` meanwhile. Because a
run is fully determined by its task, the executor never changes a result, only where and
when it is computed (the Ray test checks this).

- ``inline`` (``workers=1``): runs one after another in this process.
- ``local``: a process pool started from a ``forkserver`` (``spawn`` where there is none;
  plain fork is unsafe once JAX has started threads): a clean server process imports the
  runner and the experiment module once, and each worker is a fork of it. Workers start
  when the executor is built and are reused, so process start is paid once per sweep.
  ``TRMBRL_START_METHOD=spawn`` forces spawned workers. Workers start with
  ``OMP/OPENBLAS/MKL_NUM_THREADS = cores // workers`` unless those are set already, so
  that K workers do not each run a full BLAS thread pool on the same cores.
  A worker that dies (segfault, out-of-memory kill) marks its run failed; the runs the
  broken pool took down with it are resubmitted to a fresh pool. Each worker watches the
  driver's pid and exits within ``WATCH_S`` once the driver is gone, so a ``kill`` of the
  driver alone never leaves workers running queued runs.
- ``ray``: one Ray task per run (``pip install 'trmbrl[ray]'``); ``address`` connects
  to a running cluster, whose nodes must see the output directory (a shared filesystem)
  and have trmbrl installed. At most ``workers`` runs are in flight at once. A run whose
  worker or node is lost is retried (``RAY_RETRIES``) on another node; Ray ends a dead
  driver's tasks itself.
"""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing as mp
import os
import queue as queue_mod
import signal
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any, Protocol

from trmbrl.errors import ConfigError, TrmbrlError
from trmbrl.lab import results as R
from trmbrl.lab.runner import EventSink, RunResult, RunTask, execute_in_sweep

EXECUTORS = ("local", "ray")
# How often progress events are forwarded [s]; results are picked up as soon as they land.
POLL_S = 0.2


class Executor(Protocol):
    """Runs tasks and yields their results as they finish."""

    name: str
    workers: int

    def run(self, tasks: Sequence[RunTask], emit: EventSink) -> Iterator[RunResult]: ...

    def close(self) -> None: ...


def _died(task: RunTask, why: str) -> RunResult:
    """Record a run whose worker died before it could write its own failure."""
    meta_path = Path(task.run_dir) / R.META
    try:
        meta = R.read_json(meta_path) if meta_path.exists() else {"start": None}
        meta.update(status="failed", end=R.now_iso(), error=why, traceback=why)
        R.atomic_write_json(meta_path, meta)
    except (OSError, TrmbrlError):
        pass  # the result below still reports the failure; on disk the run reads unfinished
    return RunResult(task.run_id, task.setting, task.seed, task.run_dir, "failed", error=why)


def retry_result(result: RunResult, retried: bool) -> RunResult:
    """A resubmitted run that finds itself finished was finished by its own first attempt,
    whose result the broken pool lost: it is ``done`` in this sweep, not ``skipped``."""
    if retried and result.status == "skipped":
        return dataclasses.replace(result, status="done")
    return result


class InlineExecutor:
    """Runs every task in this process, one after another."""

    name, workers = "inline", 1

    def run(self, tasks: Sequence[RunTask], emit: EventSink) -> Iterator[RunResult]:
        """Yield each task's result in order."""
        for task in tasks:
            yield execute_in_sweep(task, emit)

    def close(self) -> None:
        """Nothing to release."""


THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def _temporary_env(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables while worker processes start, then restore them."""
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


_WORKER_QUEUE: Any = None
# How often a pool worker checks that its driver is still alive [s].
WATCH_S = 0.2


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by someone else (the pid was reused)
        return False
    return True


def _watch_driver(driver: int) -> None:
    """Exit this worker once the driver is gone (killed with -9 or not, in any order)."""
    while _alive(driver):
        time.sleep(WATCH_S)
    os._exit(70)  # the run in progress stays unfinished, and its lock dies with us


def _init_worker(events: Any, driver: int) -> None:
    global _WORKER_QUEUE
    _WORKER_QUEUE = events
    # Events are only progress: never let a worker's exit block on flushing them.
    events.cancel_join_thread()
    # A worker's parent is the forkserver, not the driver: watch the driver itself.
    threading.Thread(target=_watch_driver, args=(driver,), daemon=True, name="trmbrl-driver-watch").start()


def _warm(modules: tuple[str, ...]) -> int:
    """Import ``modules`` in a worker (before the first run arrives); return its pid."""
    import importlib

    for module in modules:
        importlib.import_module(module)
    return os.getpid()


def _pool_execute(task: RunTask) -> RunResult:
    return execute_in_sweep(task, _WORKER_QUEUE.put)


class LocalExecutor:
    """A pool of ``workers`` spawned processes on this machine, started at construction.

    Args:
        workers: Number of processes.
        preload: Modules each worker imports as soon as it starts (e.g. the experiment's).
    """

    name = "local"

    def __init__(self, workers: int, preload: tuple[str, ...] = ("trmbrl.lab.runner",)):
        if workers < 1:
            raise ConfigError(f"workers must be >= 1, got {workers}")
        self.workers = workers
        method = os.environ.get("TRMBRL_START_METHOD") or (
            "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        )
        self._ctx = mp.get_context(method)
        if method == "forkserver":
            # The server imports these once; each worker is a cheap fork of it. Leaving out
            # __main__ means a worker never re-runs the user's script.
            self._ctx.set_forkserver_preload(list(preload))
        self._pool: ProcessPoolExecutor | None = None
        # K workers with a full BLAS thread pool each would oversubscribe the cores.
        threads = str(max(1, (os.cpu_count() or 1) // workers))
        with _temporary_env({k: threads for k in THREAD_VARS if k not in os.environ}):
            self._fresh_pool()
            # Start the workers now, so that their start overlaps the sweep's planning.
            for _ in range(workers):
                self._pool.submit(_warm, preload)

    def _fresh_pool(self) -> ProcessPoolExecutor:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
        # A fresh queue too: a worker killed mid-put may hold the old queue's write lock.
        self._events = self._ctx.Queue()
        self._pool = ProcessPoolExecutor(
            self.workers,
            mp_context=self._ctx,
            initializer=_init_worker,
            initargs=(self._events, os.getpid()),
        )
        return self._pool

    def _crashed_workers(self) -> dict[int, int]:
        """``{pid: exit code}`` of workers that died on their own (not terminated by the pool)."""
        procs = getattr(self._pool, "_processes", None) or {}  # private, but stable since 3.8
        codes = {pid: p.exitcode for pid, p in dict(procs).items()}
        return {pid: c for pid, c in codes.items() if c not in (None, 0, -signal.SIGTERM)}

    def _reap_old_workers(self, timeout: float = 10.0) -> None:
        # A surviving worker still holds its run directory's lock until it exits; a redo
        # submitted before that would find the directory in use and fail.
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        for p in procs:
            if p.exitcode is None:
                p.terminate()
        deadline = time.monotonic() + timeout
        for p in procs:
            p.join(max(0.0, deadline - time.monotonic()))

    @staticmethod
    def _crash_reason(task: RunTask, crashed: dict[int, int]) -> str | None:
        if R.run_status(task.run_dir) != "running":
            return None
        pid = R.read_json(Path(task.run_dir) / R.META).get("pid")  # status read it just now
        if crashed and pid not in crashed:
            return None
        code = crashed.get(pid, "unknown")
        return f"worker process {pid} died (exit code {code}) during this run"

    def _drain(self, emit: EventSink, wait_for: set[str] | None = None, timeout: float = 1.0) -> None:
        """Forward queued events; with ``wait_for``, wait (up to ``timeout``) for their ends."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                event = self._events.get(timeout=0.02) if wait_for else self._events.get_nowait()
            except queue_mod.Empty:
                if not wait_for or time.monotonic() > deadline:
                    return
                continue
            if wait_for and event[0] == "end":
                wait_for.discard(event[1])
            emit(event)

    def run(self, tasks: Sequence[RunTask], emit: EventSink) -> Iterator[RunResult]:
        """Yield results in completion order; a dead worker fails only its own run."""
        pool = self._pool or self._fresh_pool()
        pending = {pool.submit(_pool_execute, t): t for t in tasks}
        ended: set[str] = set()
        retried: set[str] = set()
        outer_emit = emit

        def emit(event):
            if event[0] == "end":
                ended.add(event[1])
            outer_emit(event)

        while pending:
            done, _ = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
            self._drain(emit)
            broken: list[RunTask] = []
            for future in done:
                task = pending.pop(future)
                try:
                    yield retry_result(future.result(), task.run_id in retried)
                except BrokenProcessPool:
                    broken.append(task)
            if broken:
                for future, task in list(pending.items()):  # finished since wait(): keep it
                    if future.done() and future.exception() is None:
                        del pending[future]
                        yield retry_result(future.result(), task.run_id in retried)
                broken += list(pending.values())
                crashed = self._crashed_workers()
                self._reap_old_workers()
                pool = self._fresh_pool()
                pending = {}
                for task in broken:
                    why = self._crash_reason(task, crashed)
                    if why is not None:
                        ended.add(task.run_id)  # it never sends its "end" event
                        yield _died(task, why)
                    else:  # queued, or killed only because another worker crashed: redo it
                        pending[pool.submit(_pool_execute, task)] = task
                        retried.add(task.run_id)
        # A worker's events travel apart from its result and may arrive just after it.
        self._drain(emit, wait_for={t.run_id for t in tasks} - ended)

    def close(self) -> None:
        """Shut the pool down (cancelling queued runs)."""
        if self._pool is not None:
            self._drain(lambda event: None)  # a full pipe would block the workers' exit
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


RAY_RETRIES = 3  # attempts after a lost worker or node, before the run is marked failed


def _ray_execute(task: RunTask, events: Any) -> RunResult:
    return execute_in_sweep(task, events.put)


class RayExecutor:
    """Runs each task as a Ray task on a local instance or on the cluster at ``address``."""

    name = "ray"

    def __init__(self, workers: int, address: str | None = None):
        try:
            import ray
            from ray.util.queue import Queue
        except ImportError as exc:
            raise TrmbrlError("--executor ray needs Ray: pip install 'trmbrl[ray]'") from exc
        if workers < 1:
            raise ConfigError(f"workers must be >= 1, got {workers}")
        self.workers, self.address, self._ray = workers, address, ray
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no network calls from sweeps
        self._owns = not ray.is_initialized()
        if self._owns:
            ray.init(
                address=address,
                num_cpus=None if address else workers,
                include_dashboard=False,
                log_to_driver=False,
                logging_level="WARNING",
            )
        # The progress queue lives on the driver's node, so losing a worker node loses no
        # more than that node's runs.
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        here = NodeAffinitySchedulingStrategy(ray.get_runtime_context().get_node_id(), soft=False)
        self._events = Queue(actor_options={"num_cpus": 0, "scheduling_strategy": here})
        # Ray retries a task only when its worker or node died (never on a run's own error,
        # which execute records), so a run on a lost node is redone elsewhere from scratch.
        self._remote = ray.remote(num_cpus=1, max_retries=RAY_RETRIES)(_ray_execute)

    def _drain(self, emit: EventSink) -> None:
        size = self._events.qsize()
        if size:
            for event in self._events.get_nowait_batch(size):
                emit(event)

    def run(self, tasks: Sequence[RunTask], emit: EventSink) -> Iterator[RunResult]:
        """Yield results in completion order, with at most ``workers`` runs in flight."""
        ray = self._ray
        todo = list(tasks)[::-1]
        in_flight: dict[Any, RunTask] = {}
        while todo or in_flight:
            while todo and len(in_flight) < self.workers:
                task = todo.pop()
                in_flight[self._remote.remote(task, self._events)] = task
            done, _ = ray.wait(list(in_flight), num_returns=1, timeout=POLL_S)
            self._drain(emit)
            for ref in done:
                task = in_flight.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:  # the worker died, not the run function
                    yield _died(task, f"Ray task failed: {type(exc).__name__}: {exc}")
        self._drain(emit)

    def close(self) -> None:
        """Shut down the Ray instance if this executor started it."""
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()


def make_executor(
    kind: str, workers: int, address: str | None = None, preload: tuple[str, ...] = ()
) -> Executor:
    """Build the executor for ``--executor kind --workers K [--address A]``.

    ``local`` with one worker runs in this process (no pool); ``preload`` names modules
    (e.g. the experiment's) that pool workers import as soon as they start.

    Raises:
        ConfigError: ``kind`` is unknown, or ``address`` is given for a local executor.
    """
    if kind not in EXECUTORS:
        raise ConfigError(f"unknown executor {kind!r}; valid executors: {', '.join(EXECUTORS)}")
    if kind == "local":
        if address is not None:
            raise ConfigError("--address is only used with --executor ray")
        if workers == 1:
            return InlineExecutor()
        return LocalExecutor(workers, ("trmbrl.lab.runner", *preload))
    return RayExecutor(workers, address)
