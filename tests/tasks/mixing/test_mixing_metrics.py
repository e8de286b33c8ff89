"""Mixing-task metrics against brute-force computation."""

import math

import numpy as np
import pytest

from trmbrl.errors import ConfigError, ShapeError
from trmbrl.tasks.mixing.metrics import (
    force_metrics,
    location_max_map,
    mean_k_s,
    top_fraction_mean,
    trial_metrics,
)


def _top_mean_by_sorting(values, fraction):
    ordered = sorted(values, reverse=True)
    k = max(1, math.ceil(round(fraction * len(values), 9)))
    return sum(ordered[:k]) / k


@pytest.mark.parametrize("n", [1, 7, 100, 1000])
@pytest.mark.parametrize("fraction", [0.03, 0.05, 0.10, 1.0])
def test_top_fraction_mean_matches_sorting(n, fraction):
    v = np.random.default_rng(n).exponential(2.0, n)
    assert top_fraction_mean(v, fraction) == pytest.approx(_top_mean_by_sorting(list(v), fraction))


def test_top_5_percent_of_100_steps_is_the_mean_of_the_5_largest():
    f = np.arange(100.0)  # largest five: 95..99
    assert top_fraction_mean(f, 0.05) == pytest.approx(97.0)
    m = force_metrics(f)
    assert m["force_top3"] == pytest.approx(98.0) and m["force_top10"] == pytest.approx(94.5)
    assert m["force_max"] == 99.0 and m["force_mean"] == pytest.approx(49.5)


def test_trial_metrics_and_k_s_skip_unplanned_steps():
    m = trial_metrics([0.01, 0.02, 0.015], [0.0, 3.0, 1.0], [np.nan, 0.5, 1.0])
    assert m["tracking_error"] == pytest.approx(0.015) and m["success"]
    assert m["k_s_mean"] == pytest.approx(0.75)
    assert math.isnan(mean_k_s([np.nan, np.nan]))
    assert not trial_metrics([0.03], [1.0], [1.0])["success"]


def test_location_max_map_matches_a_loop_over_cells():
    rng = np.random.default_rng(0)
    center, radius, bins = np.array([0.4, 0.2]), 0.12, 6
    xy = center + rng.uniform(-0.15, 0.15, (500, 2))  # some fall outside the square
    v = rng.uniform(0, 10, 500)
    grid, edges = location_max_map(xy, v, center, radius, bins)
    np.testing.assert_allclose(edges, np.linspace(-radius, radius, bins + 1))
    for i in range(bins):
        for j in range(bins):
            rel = xy - center
            inside = (
                (rel[:, 0] >= edges[i])
                & (rel[:, 0] < edges[i + 1])
                & (rel[:, 1] >= edges[j])
                & (rel[:, 1] < edges[j + 1])
            )
            if inside.any():
                assert grid[i, j] == pytest.approx(v[inside].max())
            else:
                assert np.isnan(grid[i, j])


def test_bad_input():
    with pytest.raises(ConfigError, match="fraction"):
        top_fraction_mean([1.0], 0.0)
    with pytest.raises(ShapeError):
        top_fraction_mean([], 0.05)
    with pytest.raises(ConfigError, match="finite"):
        force_metrics([1.0, np.nan])
    with pytest.raises(ShapeError, match="xy"):
        location_max_map(np.zeros((3, 3)), np.zeros(3), (0, 0), 0.1)
