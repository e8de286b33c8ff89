"""The real-time runner's planning thread: one plan job at a time, results keyed by tick.

The tick thread submits "plan u_{t+n} from x_t" and never waits: :meth:`PlanWorker.submit`
refuses a job while one is running, so work never piles up, and an exception in a job is
kept in :attr:`PlanWorker.error` for the runner to raise, never swallowed.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Hashable

import numpy as np

from trmbrl.learning.step import Observation, Plan

# job(observation, pending (n, U), t) -> (u_{t+n} (U,), Plan); runs on the worker only.
PlanJob = Callable[[Observation, np.ndarray, int], tuple[np.ndarray, Plan]]


class PlanWorker(threading.Thread):
    """Runs one plan job at a time; results are keyed by the tick they are for."""

    def __init__(self, job: PlanJob):
        super().__init__(daemon=True)
        self.job = job
        self.cv = threading.Condition()
        self.request = None
        self.results: dict[int, tuple[Hashable, np.ndarray, Plan]] = {}
        self.latency: list[float] = []
        self.busy = False
        self.stop = False
        self.error: BaseException | None = None

    def submit(self, ob: Observation, pending: np.ndarray, t: int, target: int) -> bool:
        with self.cv:
            if self.busy or self.request is not None:
                return False
            self.request = (ob, pending, t, target)
            self.cv.notify()
            return True

    def run(self):
        while True:
            with self.cv:
                while self.request is None and not self.stop:
                    self.cv.wait()
                if self.stop:
                    return
                ob, pending, t, target = self.request
                self.request, self.busy = None, True
            tic = time.perf_counter()
            try:
                out = self.job(ob, pending, t)
            except BaseException as e:  # surfaced by the runner, never swallowed
                self.error = e
                out = None
            with self.cv:
                self.latency.append(time.perf_counter() - tic)
                if out is not None:
                    self.results[target] = (ob.phase, *out)
                self.busy = False
