"""CPU pinning shared by the simulator benchmarks (not a benchmark: ``trmbrl bench`` runs
``bench_*.py`` only)."""

from __future__ import annotations

import os


def pin_one_core() -> str:
    """Pin this process to its first allowed CPU, so a real-time factor means one core."""
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        return "pinned to 1 core"
    except (AttributeError, OSError):
        return "not pinned"
