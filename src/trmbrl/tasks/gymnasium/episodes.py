"""The learning run that every Gymnasium experiment shares: Algorithm 1 with each trial
recorded, interactions counted from scratch, and an optional stop at the first success.

An experiment supplies its task, its seeded loop settings and a ``trial_record(log,
trial, before) -> (metrics, steps, arrays)`` that turns one trial's log into what the
recorder keeps, given the interactions taken before it; ``metrics`` must hold
``"interactions"`` (after the trial) and ``"success"``. :func:`learn_recorded` runs the
loop and returns the recorded per-trial metrics; :func:`first_success_of` reads the first
success from them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from trmbrl.lab.recorder import Recorder
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.gymnasium.interactions import first_success

TrialRecord = Callable[[Any, int, int], tuple[dict, dict, dict]]


def learn_recorded(
    task,
    loop: LoopConfig,
    rec: Recorder,
    trial_record: TrialRecord,
    *,
    stop_on_success: bool = False,
    fit: Callable | None = None,
) -> list[dict]:
    """Run :func:`trmbrl.learning.learn` on ``task``, recording every trial through ``rec``.

    Args:
        task: the :class:`~trmbrl.learning.Task`.
        loop: its loop settings, seed included.
        rec: the run's recorder (told to expect ``loop.trials`` trials).
        trial_record: ``(log, trial, interactions_before) -> (metrics, steps, arrays)``.
        stop_on_success: end the run after the first trial whose ``metrics["success"]``.
        fit: passed to ``learn`` (``None``: its default refit).

    Returns:
        The recorded per-trial metrics (``rec.trials``).
    """
    from trmbrl.learning import learn

    rec.expect_trials(loop.trials)
    done = {"interactions": 0, "success": False}

    def on_trial_end(trial, log, models):
        m, steps, arrays = trial_record(log, trial, done["interactions"])
        done["interactions"], done["success"] = m["interactions"], bool(m["success"])
        rec.callback(trial, m, steps=steps, arrays=arrays, model=models.get("main"))

    def stop(trial, log):  # learn calls it after on_trial_end: it reads that trial's success
        return done["success"]

    learn(task, loop, on_trial_end=on_trial_end, fit=fit, stop=stop if stop_on_success else None)
    return rec.trials


def first_success_of(trials: list[dict], event: str) -> tuple[int | None, float]:
    """(trial, interactions from scratch) of the first successful trial, (None, nan) if
    none; ``event`` is the per-trial metric holding the interaction of the success."""
    return first_success(
        [t["success"] for t in trials],
        [t["interactions_before"] for t in trials],
        [t[event] - t["interactions_before"] for t in trials],
    )
