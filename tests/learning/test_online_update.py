"""Loop features beyond the thesis: online posterior updates within a trial and a short
exploration trial (``LoopConfig.online_every``, ``LoopConfig.exploration_steps``)."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, learn
from trmbrl.tasks.toy.task import make_toy

_TOY = make_toy(iterations=2)
UPDATES: list[np.ndarray] = []  # the inputs each update received, in order


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class CountingModel:
    """Predicts every state entry as the number of samples it holds (so logs reveal it)."""

    count: jax.Array

    def propagate(self, mean, var, u):
        return jnp.zeros_like(mean) + self.count, var

    def update(self, X, Y):
        UPDATES.append(np.array(X))
        return CountingModel(self.count + len(X))


def counting_fit(X, Y, key):
    return CountingModel(jnp.asarray(float(len(X))))


def test_online_updates_add_exactly_the_new_samples_every_k_steps():
    UPDATES.clear()
    cfg = LoopConfig(trials=2, max_steps=11, exploration_steps=5, online_every=3)
    res = learn(_TOY, cfg, fit=counting_fit)
    assert [t.steps for t in res.trials] == [5, 11]  # the short exploration trial
    log = res.trials[1]
    held = 5 + 3 * (np.arange(11) // 3)  # the model at step t holds the samples before it
    np.testing.assert_array_equal(log.predicted_mean[:, 0], held)
    assert [len(x) for x in UPDATES] == [3, 3, 3]  # steps 0-2, 3-5, 6-8; 9-10 never added
    np.testing.assert_array_equal(np.concatenate(UPDATES), res.dataset.inputs[5:14])


def test_without_online_updates_the_model_is_fixed_within_a_trial():
    UPDATES.clear()
    res = learn(_TOY, LoopConfig(trials=2, max_steps=6), fit=counting_fit)
    np.testing.assert_array_equal(res.trials[1].predicted_mean[:, 0], 6.0)
    assert UPDATES == []


@pytest.mark.parametrize("field", ["online_every", "exploration_steps"])
def test_negative_settings_are_rejected_by_name(field):
    with pytest.raises(ConfigError, match=field):
        LoopConfig(**{field: -1})
