"""A run killed mid-way resumes from its last trial checkpoint and equals an uninterrupted run.

The reference is the same run executed without a kill: every trial's metrics (bar the
wall-clock plan times), step table, arrays and model file must be equal, and the resumed
attempt must run only the trials after the checkpoint.
"""

import dataclasses
import shutil

import pytest

from resume_check import assert_same_results, run_killed_after
from trmbrl.lab import checkpoint as checkpoints
from trmbrl.lab import registry, store
from trmbrl.lab import results as R
from trmbrl.lab.runner import config_defaults, execute, make_task, task_identity
from trmbrl.lab.sweep import split_finished
from trmbrl.learning.config import LoopConfig
from trmbrl.tasks.toy.experiments import ToyTrackingConfig

CONFIG = ToyTrackingConfig(
    loop=LoopConfig(trials=3, max_steps=20, num_frequencies=16, fit_restarts=1), iterations=5
)
KILL_AFTER = 3  # trials written before the kill; the checkpoint holds 2 (the 3rd has none yet)


def _task(run_dir, seed=1):
    return make_task(registry.get("toy_tracking"), CONFIG, seed, run_dir, provenance={})


@pytest.fixture(scope="module")
def killed_run(tmp_path_factory):
    """A run executed until trial KILL_AFTER - 1 was on disk, then killed."""
    return run_killed_after(_task(tmp_path_factory.mktemp("killed") / "run"), KILL_AFTER)


def _killed(killed_run, run_dir):
    """A copy of the killed run: each test changes its own."""
    shutil.copytree(killed_run, run_dir)
    return run_dir


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("straight") / "run"
    assert execute(_task(run_dir)).status == "done"
    return run_dir


def _same_results(a, b):
    assert_same_results(a, b, CONFIG.loop.trials)


def test_a_killed_run_resumes_after_its_last_checkpoint_and_equals_the_straight_run(
    tmp_path, killed_run, straight
):
    run_dir = _killed(killed_run, tmp_path / "run")
    assert R.run_status(run_dir) == "running"
    assert checkpoints.latest(run_dir).n_trials == KILL_AFTER - 1
    events = []
    result = execute(_task(run_dir), events.append)
    assert result.status == "done", result.error
    ran = [payload[0] for kind, _, payload in events if kind == "trial"]
    assert ran == list(range(KILL_AFTER - 1, CONFIG.loop.trials))  # only the trials after it
    meta = R.read_json(run_dir / R.META)
    assert [r["trials"] for r in meta["resumed"]] == [KILL_AFTER - 1]
    assert not (run_dir / checkpoints.DIR).exists()
    assert store.why_not_done(run_dir) is None  # the manifest holds every file, as written
    _same_results(straight, run_dir)


def _corrupted(killed_run, run_dir):
    run_dir = _killed(killed_run, run_dir)
    state = next(checkpoints.latest(run_dir).directory.glob("datasets.npz"))
    state.write_bytes(state.read_bytes()[:-10])
    return run_dir


def test_a_corrupt_checkpoint_is_not_resumable(tmp_path, killed_run):
    run_dir = _corrupted(killed_run, tmp_path / "run")
    assert checkpoints.latest(run_dir) is None
    assert checkpoints.resumable(run_dir, task_identity(_task(run_dir))) is None


@pytest.mark.slow
def test_a_corrupt_checkpoint_is_redone_whole(tmp_path, killed_run, straight):
    run_dir = _corrupted(killed_run, tmp_path / "run")
    events = []
    assert execute(_task(run_dir), events.append).status == "done"
    assert [p[0] for kind, _, p in events if kind == "trial"] == list(range(CONFIG.loop.trials))
    assert "resumed" not in R.read_json(run_dir / R.META)
    _same_results(straight, run_dir)


def test_a_sweep_keeps_a_resumable_run_in_place_and_moves_the_others(tmp_path, killed_run):
    killed = _killed(killed_run, tmp_path / "killed")
    task = _task(killed)
    _, todo = split_finished([task])
    assert todo == [(task, None)]  # not quarantined: resumed in place
    other = dataclasses.replace(task, seed=2)  # a checkpoint of another run is not this one's
    assert checkpoints.resumable(killed, task_identity(other), config_defaults("toy_tracking")) is None
    meta = R.read_json(killed / R.META)
    R.atomic_write_json(killed / R.META, {**meta, "status": "failed"})  # failed: redone whole
    _, todo = split_finished([task])
    assert todo[0][1] is not None


def test_the_checkpoint_directory_is_part_of_the_run_layout(tmp_path, killed_run):
    run_dir = _killed(killed_run, tmp_path / "run")
    assert store.foreign_files(run_dir) == []
    store.check_writable_run_dir(run_dir)  # no error


def test_per_phase_model_files_are_part_of_the_run_layout(tmp_path, killed_run):
    # A biped run killed after saving trial_008_DS.npz, before its next checkpoint, could not
    # resume: the sweep took its own per-phase model files for foreign ones.
    run_dir = _killed(killed_run, tmp_path / "run")
    for phase in ("DS", "SS"):
        path = R.model_path(run_dir, KILL_AFTER, phase)
        path.parent.mkdir(exist_ok=True)
        path.write_bytes(b"model")
    assert store.foreign_files(run_dir) == []
    store.check_writable_run_dir(run_dir)  # no error
    (run_dir / R.MODELS_DIR / "notes.npz").write_bytes(b"x")  # still foreign
    assert store.foreign_files(run_dir) == [f"{R.MODELS_DIR}/notes.npz"]
