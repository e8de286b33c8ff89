"""The demo stand-in experiment: exact fit, seeded determinism, learning, saved model."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from trmbrl.errors import ConfigError, ModelFileError
from trmbrl.lab import demo_quadratic as D
from trmbrl.lab.recorder import NullRecorder


def test_fit_recovers_an_exact_quadratic():
    rng = np.random.default_rng(0)
    c = np.array([0.3, -0.2])
    xs = rng.uniform(-1, 1, (50, 2))
    fs = 1.7 * np.sum((xs - c) ** 2, axis=1) + 0.4  # a |x|^2 - 2a c.x + a|c|^2 + 0.4
    model = D.fit(xs, fs)
    np.testing.assert_allclose(model.coef, [1.7, -3.4 * c[0], -3.4 * c[1], 1.7 * c @ c + 0.4], atol=1e-12)
    np.testing.assert_allclose(model.minimum, c, atol=1e-12)


def test_model_save_load_round_trip(tmp_path):
    model = D.QuadraticModel(coef=np.array([1.0, 2.0, 3.0, 4.0]))
    model.save(tmp_path / "m.npz")
    np.testing.assert_array_equal(D.QuadraticModel.load(tmp_path / "m.npz").coef, model.coef)
    np.savez(tmp_path / "bad.npz", other=np.zeros(1), version=np.array(1))
    with pytest.raises(ModelFileError, match="bad.npz"):
        D.QuadraticModel.load(tmp_path / "bad.npz")


def _run(seed, **changes):
    rec = NullRecorder()
    D.run(dataclasses.replace(D.DemoQuadraticConfig(), **changes), seed, rec)
    return rec.trials


def test_seed_fully_determines_the_run():
    assert _run(4) == _run(4)
    assert _run(4) != _run(5)


def test_it_learns_across_seeds():
    errors = np.array([[t["final_error"] for t in _run(s)] for s in range(10)])
    # First trial drives to the origin (no model yet); by the last the model knows c.
    assert errors[:, -1].mean() < 0.3 * errors[:, 0].mean()
    successes = np.array([[t["success"] for t in _run(s)] for s in range(10)])
    assert successes[:, -1].mean() >= 0.5 and successes[:, 0].mean() <= 0.2


def test_invalid_config_names_the_value():
    with pytest.raises(ConfigError, match="gain must be in \\(0, 1\\], got 0.0"):
        D.DemoQuadraticConfig(gain=0.0)
