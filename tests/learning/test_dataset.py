"""The sample set grows past its capacity and rejects bad samples by name."""

import numpy as np
import pytest

from trmbrl.errors import NonFiniteError, ShapeError
from trmbrl.learning import Dataset


def test_grows_and_keeps_order():
    ds = Dataset(3, 2, capacity=4)
    rng = np.random.default_rng(0)
    xs, us, ys = rng.normal(size=(10, 3)), rng.normal(size=(10, 2)), rng.normal(size=(10, 3))
    for i in range(10):
        ds.add(xs[i], us[i], ys[i], trial=i // 5)
    assert len(ds) == 10
    np.testing.assert_array_equal(ds.inputs, np.hstack([xs, us]))
    np.testing.assert_array_equal(ds.targets, ys)
    np.testing.assert_array_equal(ds.trials, [0] * 5 + [1] * 5)


def test_rejects_bad_samples():
    ds = Dataset(3, 2)
    with pytest.raises(ShapeError):
        ds.add(np.zeros(2), np.zeros(2), np.zeros(3))
    with pytest.raises(NonFiniteError, match=r"u\[0, 1\]"):
        ds.add(np.zeros(3), np.array([0.0, np.nan]), np.zeros(3))
    assert len(ds) == 0
