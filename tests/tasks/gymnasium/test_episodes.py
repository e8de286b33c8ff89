"""The shared Gymnasium run: interactions accumulate from scratch, the stop reads the trial
just recorded, and the first success is read from the recorded metrics."""

import types

import numpy as np
import pytest

import trmbrl.learning
from trmbrl.lab.recorder import Recorder
from trmbrl.learning import LoopConfig
from trmbrl.tasks.gymnasium.episodes import first_success_of, learn_recorded


def _fake_learn(successes, steps):
    """A stand-in for ``learn`` that replays trials: on_trial_end, then stop, like the loop."""
    calls = {"trials": 0, "stop": None, "fit": None}

    def learn(task, loop, *, on_trial_end=None, fit=None, stop=None):
        calls["stop"], calls["fit"] = stop, fit
        for trial in range(loop.trials):
            log = types.SimpleNamespace(success=successes[trial], steps=steps[trial])
            on_trial_end(trial, log, {"main": None})
            calls["trials"] += 1
            if stop is not None and stop(trial, log):
                break

    return learn, calls


def _record(log, trial, before):
    m = {
        "success": log.success,
        "interactions_before": before,
        "interactions": before + log.steps,
        "event": float(before + 2) if log.success else float("nan"),
    }
    return m, {"x": np.zeros(log.steps)}, {"dt": np.asarray(0.1)}


@pytest.mark.parametrize("stop_on_success, ran", [(True, 3), (False, 4)])
def test_interactions_accumulate_and_the_run_stops_at_the_first_success(
    tmp_path, monkeypatch, stop_on_success, ran
):
    learn, calls = _fake_learn([False, False, True, True], [30, 200, 200, 200])
    monkeypatch.setattr(trmbrl.learning, "learn", learn)
    loop = LoopConfig(trials=4)
    trials = learn_recorded(object(), loop, Recorder(tmp_path), _record, stop_on_success=stop_on_success)
    assert calls["trials"] == ran and len(trials) == ran
    assert (calls["stop"] is None) == (not stop_on_success)
    assert [t["interactions_before"] for t in trials] == [0, 30, 230, 430][:ran]
    assert [t["interactions"] for t in trials] == [30, 230, 430, 630][:ran]
    assert first_success_of(trials, "event") == (2, 232.0)


def test_fit_is_passed_on_and_no_success_reads_as_none(tmp_path, monkeypatch):
    learn, calls = _fake_learn([False, False], [5, 8])
    monkeypatch.setattr(trmbrl.learning, "learn", learn)
    fit = object()
    trials = learn_recorded(object(), LoopConfig(trials=2), Recorder(tmp_path), _record, fit=fit)
    assert calls["fit"] is fit and calls["trials"] == 2
    k, at = first_success_of(trials, "event")
    assert k is None and np.isnan(at)
