"""A biped learning run killed mid-way resumes from its checkpoint and equals the straight
run: the per-phase models, the refitter's bookkeeping and the sample count all come back.

Slow (two short biped runs, ~5 min on 2 cores): ``pytest -m slow tests/tasks/biped/test_resume.py``.
"""

import numpy as np
import pytest

from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab.recorder import Recorder
from trmbrl.lab.runner import execute, make_task
from trmbrl.tasks.biped.experiments import BipedRunConfig

pytestmark = pytest.mark.slow
CONFIG = BipedRunConfig(sample_budget_s=30.0, iterations=5)
KILL_AFTER = 4  # trials on disk at the kill: exploration, then learnt trials with both models


def _task(run_dir):
    return make_task(registry.get("fig4_7"), CONFIG, 2, run_dir, provenance={})


def test_a_killed_biped_run_resumes_and_equals_the_straight_run(tmp_path, monkeypatch):
    straight = tmp_path / "straight"
    assert execute(_task(straight)).status == "done"
    n = len(R.load_trials(straight)["trial"])
    assert n > KILL_AFTER, f"the budget gives only {n} trials"
    original = Recorder.log_trial

    def log_then_die(self, *args, **kwargs):
        trial = original(self, *args, **kwargs)
        if trial == KILL_AFTER - 1:
            raise KeyboardInterrupt
        return trial

    killed = tmp_path / "killed"
    with monkeypatch.context() as m:
        m.setattr(Recorder, "log_trial", log_then_die)
        with pytest.raises(KeyboardInterrupt):
            execute(_task(killed))
    events = []
    assert execute(_task(killed), events.append).status == "done"
    assert [p[0] for kind, _, p in events if kind == "trial"][0] == KILL_AFTER - 1
    a, b = R.load_trials(straight), R.load_trials(killed)
    for col in (c for c in a if not c.startswith("plan_time")):
        np.testing.assert_array_equal(a[col], b[col], err_msg=col)
    for trial in range(n):
        xa, xb = R.load_arrays(straight, trial), R.load_arrays(killed, trial)
        assert xa.keys() == xb.keys()
        for k in (k for k in xa if k != "plan_time"):
            np.testing.assert_array_equal(xa[k], xb[k], err_msg=f"trial {trial} {k}")
