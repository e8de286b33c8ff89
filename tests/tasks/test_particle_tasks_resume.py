"""Mixing and scooping runs killed mid-way resume after their last trial and equal the
uninterrupted run (every trial's metrics, steps, arrays and the last model).

Scooping's pile persists from trial to trial (``particle_reset="never"``), so its
checkpoint must carry the env's physics state; the trial arrays hold the particles' end
positions, which a resumed run without it would not reproduce (the env-level check that
it can fail is in ``scooping/test_scooping_env.py``). Mixing's env rebuilds its pile at
every reset, so the loop state alone resumes it.
"""

import shutil

import numpy as np
import pytest

from resume_check import assert_same_results, run_killed_after
from trmbrl.lab import checkpoint as checkpoints
from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab.runner import execute, make_task
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.mixing.experiments import MixingRunConfig
from trmbrl.tasks.scooping.experiments import ScoopingRunConfig

TRIALS = 3
LOOP = LoopConfig(trials=TRIALS, max_steps=4, fit_restarts=1, num_frequencies=4)
CASES = {
    "fig3_14": ScoopingRunConfig(num_particles=10, loop=LOOP, iterations=2, reference_transfer=10.0),
    "fig3_6": MixingRunConfig(num_particles=30, loop=LOOP, iterations=2),
}


@pytest.mark.slow  # JIT-compiles each task's pMPC and fit, three runs each: minutes
@pytest.mark.parametrize("name", sorted(CASES))
def test_a_killed_particle_task_run_resumes_to_the_straight_run(tmp_path, name):
    def task(run_dir):
        return make_task(registry.get(name), CASES[name], 2, run_dir, provenance={})

    straight = tmp_path / "straight"
    assert execute(task(straight)).status == "done"
    killed = run_killed_after(task(tmp_path / "killed"), TRIALS)
    saved = checkpoints.latest(killed)
    assert saved.n_trials == TRIALS - 1
    if name == "fig3_14":
        with np.load(saved.directory / checkpoints.RUN_ARRAYS) as arrays:
            assert {"physics", "distances"} <= set(arrays.files)
    resumed = tmp_path / "resumed"
    shutil.copytree(killed, resumed)
    events = []
    assert execute(task(resumed), events.append).status == "done"
    assert [p[0] for kind, _, p in events if kind == "trial"] == [TRIALS - 1]  # only the last
    assert [r["trials"] for r in R.read_json(resumed / R.META)["resumed"]] == [TRIALS - 1]
    assert_same_results(straight, resumed, TRIALS)
    summaries = [R.read_json(d / R.META)["summary"] for d in (straight, resumed)]
    np.testing.assert_equal(summaries[1], summaries[0])  # e.g. scooping's p95 over all trials
