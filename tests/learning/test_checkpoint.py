"""Algorithm 1 resumed from a saved LoopState makes the trials of an uninterrupted run.

The independent reference is the same learn() call that never stopped: every logged array
of the resumed trials, the samples and the final models must equal it bit for bit.
"""

import dataclasses
import json

import jax
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, learn
from trmbrl.learning.checkpoint import CheckpointError, load_loop_state, save_loop_state
from trmbrl.learning.dataset import Dataset
from trmbrl.learning.loop import WarmStartFit
from trmbrl.models import LGMFF
from trmbrl.tasks.biped.task import Refitter
from trmbrl.tasks.toy.task import make_toy

_TOY = make_toy(iterations=6)
_LOOP = LoopConfig(trials=4, max_steps=25, num_frequencies=16, fit_restarts=1, seed=3)
LOG_FIELDS = ("states", "controls", "next_states", "predicted_mean", "predicted_var", "lo", "hi", "actions")


def _learn(**kwargs):
    logs = []
    res = learn(_TOY, _LOOP, on_trial_end=lambda i, log, m: logs.append(log), **kwargs)
    return logs, res


def _model_arrays(model):
    return {k: np.asarray(v) for k, v in vars(model).items() if hasattr(v, "shape")}


@pytest.fixture(scope="module")
def checkpointed():
    """One uninterrupted run that hands out its state after every trial."""
    states = []
    logs, res = _learn(on_checkpoint=states.append)
    assert [s.trial for s in states] == [1, 2, 3]
    return logs, res, states


def test_a_run_resumed_from_disk_equals_the_uninterrupted_run(tmp_path, checkpointed):
    straight, full, states = checkpointed
    save_loop_state(states[1], tmp_path / "state", _TOY.labels)  # after one exploring, one learnt trial
    state = load_loop_state(tmp_path / "state", _TOY.labels)
    assert len(state.datasets["main"]) == sum(log.steps for log in straight[:2])
    resumed, res = _learn(resume=state)
    assert len(resumed) == 2
    for a, b in zip(straight[2:], resumed):
        for name in LOG_FIELDS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(full.dataset.inputs, res.dataset.inputs)
    np.testing.assert_array_equal(full.dataset.trials, res.dataset.trials)
    for k, v in _model_arrays(full.model).items():
        np.testing.assert_array_equal(v, _model_arrays(res.model)[k], err_msg=k)


def test_without_the_fit_state_the_resumed_run_differs(checkpointed):
    """The check above can fail: dropping the warm start (the fit's state) changes the
    next fit, so the comparison is sensitive to what the state holds."""
    straight, _, states = checkpointed
    resumed, _ = _learn(resume=dataclasses.replace(states[2], fits={"phase_0": ({}, {})}))
    assert not np.array_equal(straight[3].predicted_mean, resumed[0].predicted_mean)


def test_a_fit_without_checkpoint_methods_is_refused_by_name():
    def lstsq(X, Y, key):
        raise AssertionError("never fitted: refused before the first trial")

    with pytest.raises(ConfigError, match="lstsq"):
        learn(_TOY, _LOOP, fit=lstsq, on_checkpoint=lambda s: None)


def test_a_state_saved_for_other_phases_or_corrupt_is_refused(tmp_path, checkpointed):
    save_loop_state(checkpointed[2][-1], tmp_path / "s", _TOY.labels)
    with pytest.raises(CheckpointError, match="'DS'"):
        load_loop_state(tmp_path / "s", ("DS", "SS"))
    header = json.loads((tmp_path / "s" / "state.json").read_text())
    header["classes"] = {k: "pickle:loads" for k in header["classes"]}
    (tmp_path / "s" / "state.json").write_text(json.dumps(header))
    with pytest.raises(CheckpointError, match="pickle:loads"):
        load_loop_state(tmp_path / "s", _TOY.labels)
    (tmp_path / "s" / "datasets.npz").write_bytes(b"not an npz")
    with pytest.raises(CheckpointError, match="cannot read"):
        load_loop_state(tmp_path / "s", _TOY.labels)


def _data(n, width, seed):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, width))
    return X, np.sin(X[:, :3]) + 0.01 * rng.normal(size=(n, 3))


@pytest.mark.parametrize("n_next", [50, 70])  # an exact update, then a full refit
def test_the_biped_refitter_restored_from_its_checkpoint_fits_as_the_original(tmp_path, n_next):
    config = LoopConfig(num_frequencies=8, fit_restarts=1)
    X, Y = _data(70, 5, 0)
    original = Refitter(config, growth=0.5)
    original(X[:40], Y[:40], jax.random.key(0))
    js, models = original.checkpoint()
    for name, m in models.items():
        m.save(tmp_path / f"{name}.npz")
    restored = Refitter(config, growth=0.5)
    restored.restore(json.loads(json.dumps(js)), {k: LGMFF.load(tmp_path / f"{k}.npz") for k in models})
    a = original(X[:n_next], Y[:n_next], jax.random.key(1))
    b = restored(X[:n_next], Y[:n_next], jax.random.key(1))
    assert original.full_fits == restored.full_fits == (1 if n_next == 50 else 2)
    for k, v in _model_arrays(a).items():
        np.testing.assert_array_equal(v, _model_arrays(b)[k], err_msg=k)


def test_warm_start_fit_restores_its_last_model():
    fit = WarmStartFit(LoopConfig(num_frequencies=8, fit_restarts=1))
    assert fit.checkpoint() == ({}, {})
    X, Y = _data(30, 5, 1)
    model = fit(X, Y, jax.random.key(0))
    other = WarmStartFit(fit.config)
    other.restore(*fit.checkpoint())
    assert other.last is model


def test_dataset_from_arrays_keeps_every_sample_and_its_trial():
    data = Dataset(2, 1)
    for t in range(3):
        data.extend(np.full((t + 1, 2), t), np.ones((t + 1, 1)), np.zeros((t + 1, 2)), trial=t)
    back = Dataset.from_arrays(data.inputs, data.targets, data.trials, 1, phase="p")
    np.testing.assert_array_equal(back.inputs, data.inputs)
    np.testing.assert_array_equal(back.trials, [0, 1, 1, 2, 2, 2])
    assert (back.state_dim, back.control_dim, back.phase) == (2, 1, "p")
