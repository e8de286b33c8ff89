"""Mixing task assembly: the three §3.3.3 control spaces and the thesis parameters."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.planning import UncertaintyAware
from trmbrl.planning.control_spaces import LinearChanging
from trmbrl.tasks.mixing.task import make_mixing, make_space


def _state(var_p=1e-3, vel=(0.5, -0.5)):
    mu = jnp.asarray([0.1, 0.2, 0.9, 0.95, *vel])
    var = jnp.asarray([var_p] * 4 + [1e-4, 1e-4])
    return jnp.concatenate([mu, var])


def test_fixed_space_is_the_unmodified_box():
    b = make_space("fixed", 6.0, 6.0).bounds(_state())
    np.testing.assert_allclose(b.lo, -0.2)
    np.testing.assert_allclose(b.hi, 0.2)


def test_uncertainty_space_matches_eq_3_6_and_3_7_by_hand():
    s = _state()
    b = make_space("uncertainty", 6.0, 6.0).bounds(s)
    norm = math.sqrt(4 * 1e-6)  # ‖Σ_p‖₂ of four variances 1e-3
    k_s = 0.7 * math.exp(-math.exp(6) * norm) + 0.3
    k_t = (1 - math.exp(-math.exp(6) * norm)) * 0.2 * np.array([0.5, -0.5])
    np.testing.assert_allclose(b.lo, np.clip(-0.2 * k_s - k_t, -0.2, 0.2), rtol=1e-6)
    np.testing.assert_allclose(b.hi, np.clip(0.2 * k_s - k_t, -0.2, 0.2), rtol=1e-6)


def test_none_disables_a_mechanism():
    s = _state()
    scaling_only = make_space("uncertainty", 6.0, None)
    translating_only = make_space("uncertainty", None, 6.0)
    assert float(scaling_only.bounds(s).k_s) < 1.0
    np.testing.assert_allclose(scaling_only.bounds(s).k_t, 0.0)
    assert float(translating_only.bounds(s).k_s) == pytest.approx(1.0)
    assert np.all(np.abs(np.asarray(translating_only.bounds(s).k_t)) > 0)


def test_linear_changing_uses_the_sample_count():
    sp = make_space("linear", 6.0, 6.0)
    assert isinstance(sp, LinearChanging)
    k_few = float(sp.with_num_samples(10).bounds(_state()).k_s)
    k_many = float(sp.with_num_samples(10_000).bounds(_state()).k_s)
    assert k_few < k_many <= 1.0
    with pytest.raises(ConfigError, match="unknown control space"):
        make_space("cube", 6.0, 6.0)


def test_make_mixing_uses_the_thesis_parameters():
    task = make_mixing(num_particles=10)
    assert task.loop.num_frequencies == 32  # M = 2n + 1 = 65
    assert task.loop.trials == 12 and task.loop.max_steps == 100
    phase = task.phases["main"]
    assert phase.planner.pmpc.horizon == 3
    assert isinstance(phase.space, UncertaintyAware)
    assert float(phase.space.alpha_s) == pytest.approx(math.exp(6))
    env, objective = task.environment, phase.loss
    assert env.u_max == 0.2 and env.dt == 0.1
    assert objective.circle.diameter == 0.1 and objective.circle.period == 5.0
    assert tuple(objective.circle.center) == tuple(env.config.bowl_center)
