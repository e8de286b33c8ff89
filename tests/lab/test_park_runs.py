"""scripts/park_runs.py: an unfinished run parked on one machine resumes on another.

The reference is the same run executed without a kill (tests/resume_check.py): a run killed
mid-way, parked, restored into a fresh sweep directory and resumed must equal it, and must
run only the trials after its checkpoint.
"""

import json
import shutil

import pytest

from resume_check import assert_same_results, run_killed_after
from support import SCRIPTS, load_module
from trmbrl.lab import checkpoint as checkpoints
from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab.runner import execute, make_task
from trmbrl.lab.sweep import split_finished
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.toy.experiments import ToyTrackingConfig

CONFIG = ToyTrackingConfig(
    loop=LoopConfig(trials=3, max_steps=20, num_frequencies=16, fit_restarts=1), iterations=5
)
KILL_AFTER = 3  # trials on disk at the kill; the checkpoint holds 2
REL = "runs/demo/seed_001"


@pytest.fixture(scope="module")
def parking():
    return load_module(SCRIPTS / "park_runs.py")


def _task(run_dir):
    return make_task(registry.get("toy_tracking"), CONFIG, 1, run_dir, provenance={})


@pytest.fixture(scope="module")
def killed_sweep(tmp_path_factory):
    """A sweep directory whose one run was killed with trial KILL_AFTER - 1 on disk."""
    sweep = tmp_path_factory.mktemp("machine_a") / "sweep"
    run_killed_after(_task(sweep / REL), KILL_AFTER)
    R.atomic_write_json(sweep / R.SWEEP, {"experiment": "toy_tracking"})
    return sweep


def test_a_parked_run_resumes_in_a_fresh_sweep_and_equals_the_straight_run(tmp_path, parking, killed_sweep):
    straight = tmp_path / "straight"
    assert execute(_task(straight)).status == "done"
    parked = tmp_path / "repo" / "parked"
    assert parking.park(killed_sweep, parked) == {REL: KILL_AFTER - 1}
    # only what the checkpoint holds: the killed trial's files are not parked
    assert not (parked / REL / R.STEPS_DIR / f"{R.trial_name(KILL_AFTER - 1)}.parquet").exists()
    assert (killed_sweep / REL / R.STEPS_DIR / f"{R.trial_name(KILL_AFTER - 1)}.parquet").exists()
    fresh = tmp_path / "machine_b" / "sweep"
    restored, kept = parking.restore(parked, fresh)
    assert restored == {REL: KILL_AFTER - 1} and kept == []
    assert json.loads((fresh / R.SWEEP).read_text()) == {"experiment": "toy_tracking"}
    task = _task(fresh / REL)
    assert split_finished([task])[1] == [(task, None)]  # resumed in place, not redone
    events = []
    assert execute(task, events.append).status == "done"
    ran = [payload[0] for kind, _, payload in events if kind == "trial"]
    assert ran == list(range(KILL_AFTER - 1, CONFIG.loop.trials))
    assert_same_results(straight, fresh / REL, CONFIG.loop.trials)


def test_finished_and_uncheckpointed_runs_are_not_parked(tmp_path, parking, killed_sweep):
    sweep = tmp_path / "sweep"
    shutil.copytree(killed_sweep, sweep)
    never = sweep / "runs" / "demo" / "seed_002"
    shutil.copytree(sweep / REL, never)
    shutil.rmtree(never / checkpoints.DIR)
    done = sweep / "runs" / "demo" / "seed_003"
    shutil.copytree(sweep / REL, done)
    R.atomic_write_json(done / R.META, {**R.read_json(done / R.META), "status": "done"})
    assert parking.park(sweep, tmp_path / "parked") == {REL: KILL_AFTER - 1}


def test_a_broken_checkpoint_is_not_parked(tmp_path, parking, killed_sweep):
    sweep = tmp_path / "sweep"
    shutil.copytree(killed_sweep, sweep)
    state = next(checkpoints.latest(sweep / REL).directory.glob("datasets.npz"))
    state.write_bytes(state.read_bytes()[:-10])
    assert parking.park(sweep, tmp_path / "parked") == {}


def test_restore_leaves_a_run_the_sweep_already_holds(tmp_path, parking, killed_sweep):
    parked = tmp_path / "parked"
    parking.park(killed_sweep, parked)
    sweep = tmp_path / "sweep"
    (sweep / REL).mkdir(parents=True)
    (sweep / REL / R.META).write_text("newer work")
    assert parking.restore(parked, sweep) == ({}, [REL])
    assert (sweep / REL / R.META).read_text() == "newer work"


def test_restore_refuses_a_folder_with_no_parked_runs(tmp_path, parking):
    with pytest.raises(parking.ParkError, match="no parked runs"):
        parking.restore(tmp_path / "empty", tmp_path / "sweep")


def test_park_refuses_to_replace_a_folder_that_is_not_a_parked_run(tmp_path, parking, killed_sweep):
    parked = tmp_path / "parked"
    (parked / REL).mkdir(parents=True)
    (parked / REL / "notes.txt").write_text("mine")
    with pytest.raises(parking.ParkError, match="not a parked run"):
        parking.park(killed_sweep, parked)
    assert (parked / REL / "notes.txt").read_text() == "mine"
    shutil.rmtree(parked / REL)
    parking.park(killed_sweep, parked)
    assert parking.park(killed_sweep, parked) == {REL: KILL_AFTER - 1}  # a re-park supersedes
