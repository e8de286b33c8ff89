"""A biped learning run killed mid-way resumes from its checkpoint and equals the straight
run: the per-phase models, the refitter's bookkeeping and the sample count all come back.
Models are saved every 5 s of samples here (60 s in the experiments), so the killed run
already holds per-phase model files (``models/trial_XXX_DS.npz``) when it resumes.

Slow (two short biped runs; 1,184 s on 2 cores beside two sweeps):
``pytest -m slow tests/tasks/biped/test_resume.py``.
"""

import numpy as np
import pytest

from resume_check import run_killed_after
from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab.runner import execute, make_task
from trmbrl.tasks.biped import experiments
from trmbrl.tasks.biped.experiments import CONTROL_DT, BipedRunConfig

pytestmark = pytest.mark.slow
CONFIG = BipedRunConfig(sample_budget_s=30.0, iterations=5)
KILL_AFTER = 4  # trials on disk at the kill: exploration, then learnt trials with both models


def _task(run_dir):
    return make_task(registry.get("fig4_7"), CONFIG, 2, run_dir, provenance={})


def test_a_killed_biped_run_resumes_and_equals_the_straight_run(tmp_path, monkeypatch):
    monkeypatch.setattr(experiments, "MODEL_EVERY", int(round(5.0 / CONTROL_DT)))
    straight = tmp_path / "straight"
    assert execute(_task(straight)).status == "done"
    n = len(R.load_trials(straight)["trial"])
    assert n > KILL_AFTER, f"the budget gives only {n} trials"
    killed = run_killed_after(_task(tmp_path / "killed"), KILL_AFTER)
    saved = sorted(p.name for p in (killed / R.MODELS_DIR).glob("trial_*_*.npz"))
    assert saved, "no per-phase model was saved before the kill"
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
    models = sorted(p.name for p in (straight / R.MODELS_DIR).iterdir())
    assert models == sorted(p.name for p in (killed / R.MODELS_DIR).iterdir())
    for name in models:
        with np.load(straight / R.MODELS_DIR / name) as ma, np.load(killed / R.MODELS_DIR / name) as mb:
            assert ma.files == mb.files
            for k in ma.files:
                np.testing.assert_array_equal(ma[k], mb[k], err_msg=f"{name} {k}")
