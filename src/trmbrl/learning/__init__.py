"""The MBRL loop (thesis §2.3, Algorithm 1), its tasks, samples and the real-time runner.

Public API::

    from trmbrl.learning import Task, Phase, LoopConfig, learn, run_trial, TrialLog, Dataset
    from trmbrl.learning import RealTimeRunner, ControlStep

Names are imported on first use, so ``trmbrl.learning.config`` (the plain settings
dataclass an experiment config holds) loads without JAX.
"""

import importlib

_EXPORTS = {
    "LoopConfig": "config",
    "Dataset": "dataset",
    "LearningResult": "loop",
    "LoopState": "checkpoint",
    "TrialLog": "loop",
    "WarmStartFit": "loop",
    "default_fit": "loop",
    "learn": "loop",
    "planning_models": "loop",
    "run_trial": "loop",
    "RealTimeLog": "realtime_log",
    "RealTimeRunner": "realtime",
    "ControlStep": "step",
    "Observation": "step",
    "Plan": "step",
    "Phase": "task",
    "Task": "task",
}


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = sorted(_EXPORTS)
