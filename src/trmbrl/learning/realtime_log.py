"""What a real-time trial reports per tick and per plan job (:class:`RealTimeLog`).

Deadline misses, tick jitter (actual - scheduled tick time) and plan latency are the
figures of a real-time run (issue 12, item 8); :meth:`RealTimeLog.summary` gives them in ms.
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: The columns of :attr:`RealTimeLog.jobs`, one row per paced plan job.
JOB_FIELDS = ("tick", "starts", "budget_s", "predicted_s", "iterations", "seconds")


@dataclasses.dataclass
class RealTimeLog:
    """Per-tick timing of a real-time trial; T ticks.

    Attributes:
        scheduled: scheduled tick times, s since the start, (T,).
        actual: when each tick actually ran, s since the start, (T,).
        controls: applied pMPC controls, (T, U) (NaN-padded to the widest phase).
        fallback: whether tick t applied the safe control (a deadline miss), (T,).
        states: x_t at each tick, (T, D).
        plan_latency: seconds of each finished plan job, (J,).
        skipped_jobs: ticks whose job was not queued because the worker was still busy.
        jobs: one row per paced job, in order (empty for a custom job or ``pace=False``):
            ``tick`` (the tick it was asked at), ``starts`` (it started a phase),
            ``budget_s`` (time left to its tick less the reserve, when it began),
            ``predicted_s`` (its pacer's T(k)), ``iterations`` (k) and ``seconds`` (taken).
    """

    scheduled: np.ndarray
    actual: np.ndarray
    controls: np.ndarray
    fallback: np.ndarray
    states: np.ndarray
    plan_latency: np.ndarray
    skipped_jobs: int
    jobs: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    @property
    def jitter(self) -> np.ndarray:
        """actual - scheduled tick time, s, (T,)."""
        return self.actual - self.scheduled

    @property
    def deadline_misses(self) -> int:
        """Ticks whose planned control was not ready (the initial n ticks excluded)."""
        return int(self.fallback.sum())

    def summary(self) -> dict[str, float]:
        """Misses, jitter (mean/p99/max, ms) and plan latency (p50/p99/max, ms)."""
        j = np.abs(self.jitter) * 1e3
        lat = self.plan_latency * 1e3 if self.plan_latency.size else np.zeros(1)
        return {
            "ticks": int(self.scheduled.size),
            "deadline_misses": self.deadline_misses,
            "skipped_jobs": int(self.skipped_jobs),
            "jitter_mean_ms": float(j.mean()),
            "jitter_p99_ms": float(np.percentile(j, 99)),
            "jitter_max_ms": float(j.max()),
            "plan_p50_ms": float(np.percentile(lat, 50)),
            "plan_p99_ms": float(np.percentile(lat, 99)),
            "plan_max_ms": float(lat.max()),
        }
