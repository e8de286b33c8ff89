"""Statistics and plot helpers, checked against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from trmbrl.lab import plots, stats


def test_mean_ci_matches_scipy_t_interval_per_column():
    rng = np.random.default_rng(0)
    values = rng.normal(2.0, 0.5, size=(20, 6))
    values[3, 2] = np.nan  # a seed that stopped early
    mean, half = stats.mean_ci(values)
    for k in range(6):
        col = values[:, k][np.isfinite(values[:, k])]
        lo, hi = sps.t.interval(0.95, len(col) - 1, loc=col.mean(), scale=sps.sem(col))
        assert mean[k] == pytest.approx(col.mean(), rel=1e-12)
        assert half[k] == pytest.approx((hi - lo) / 2, rel=1e-10)


def test_mean_ci_coverage_is_about_95_percent():
    # Monte Carlo: the interval should cover the true mean in ~95 % of experiments.
    rng = np.random.default_rng(1)
    samples = rng.normal(1.0, 2.0, size=(5, 4000))  # 4000 experiments of 5 seeds each
    mean, half = stats.mean_ci(samples, axis=0)
    coverage = np.mean(np.abs(mean - 1.0) <= half)
    assert abs(coverage - 0.95) < 4 * np.sqrt(0.95 * 0.05 / 4000)


def test_mean_ci_degenerate_counts():
    mean, half = stats.mean_ci(np.array([[1.0, np.nan], [np.nan, np.nan]]))
    assert mean[0] == 1.0 and np.isnan(half[0]) and np.isnan(mean[1])


def test_step_resample_against_a_loop():
    times = np.array([[10.0, 20.0, 30.0], [5.0, 25.0, np.nan]])
    values = np.array([[1.0, 2.0, 3.0], [7.0, 8.0, np.nan]])
    grid = np.array([0.0, 5.0, 9.9, 10.0, 24.0, 26.0, 40.0])
    got = stats.step_resample(times, values, grid)
    expected = np.full_like(got, np.nan)
    for s in range(2):
        for g, t in enumerate(grid):
            done = [k for k in range(3) if np.isfinite(times[s, k]) and times[s, k] <= t]
            if done:
                expected[s, g] = values[s, max(done)]
    np.testing.assert_array_equal(got, expected)


def test_wilson_matches_scipy():
    for k, n in [(0, 10), (3, 10), (10, 10), (97, 100)]:
        ci = sps.binomtest(k, n).proportion_ci(0.95, method="wilson")
        assert stats.wilson_interval(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_max_per_cell_against_brute_force():
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0, 1, 500), rng.uniform(0, 2, 500)
    v = rng.normal(size=500)
    grid, xe, ye = plots.max_per_cell(x, y, v, bins=(4, 5), extent=(0, 1, 0, 2))
    assert grid.shape == (5, 4)
    for iy in range(5):
        for ix in range(4):
            inx = (x >= xe[ix]) & ((x < xe[ix + 1]) if ix < 3 else (x <= xe[ix + 1]))
            iny = (y >= ye[iy]) & ((y < ye[iy + 1]) if iy < 4 else (y <= ye[iy + 1]))
            sel = v[inx & iny]
            assert grid[iy, ix] == (sel.max() if sel.size else np.nan) or (
                np.isnan(grid[iy, ix]) and sel.size == 0
            )


def test_max_per_cell_empty_cells_are_nan():
    grid, _, _ = plots.max_per_cell([0.0, 1.0], [0.0, 1.0], [5.0, 6.0], bins=2)
    np.testing.assert_array_equal(grid, [[5.0, np.nan], [np.nan, 6.0]])


def test_success_bars_print_rates_above_bars(tmp_path):
    fig, (ax,) = plots.new_figure()
    rates = plots.success_rate_bars(ax, ["a", "b"], [np.array([1, 1, 0, 1], bool), np.zeros(3, bool)])
    np.testing.assert_allclose(rates, [75.0, 0.0])
    texts = [t.get_text() for t in ax.texts]
    assert texts == ["75.0 %\n(3/4)", "0.0 %\n(0/3)"]
    bars = ax.patches
    assert [b.get_height() for b in bars] == [75.0, 0.0]
    path = plots.save_figure(fig, tmp_path / "bars.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mean_ci_curves_draw_the_mean():
    fig, (ax,) = plots.new_figure()
    values = np.array([[1.0, 2.0, 3.0], [3.0, 4.0, 5.0]])
    mean, half = plots.plot_mean_ci(ax, np.arange(3), values, label="s")
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [2.0, 3.0, 4.0])
    assert ax.lines[0].get_label() == "s (n=2)"
    grid, mean_t, _ = plots.plot_mean_ci_vs_time(
        ax, np.array([[1.0, 2.0], [1.5, 3.0]]), values[:, :2], grid=np.array([1.0, 1.5, 2.0, 3.0])
    )
    # At t=1.0 only seed 0 has finished a trial; at t=3.0 both hold their trial-1 values.
    np.testing.assert_allclose(mean_t, [1.0, 2.0, 2.5, 3.0])
