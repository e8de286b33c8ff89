"""Statistics across seeds for plots, reports and summary tables.

- :func:`mean_ci`: mean and half-width of the two-sided Student-t confidence interval,
  :math:`\\bar y \\pm t_{n-1, (1+\\ell)/2}\\, s / \\sqrt n`, with the sample standard
  deviation :math:`s` (ddof 1), computed per column over the finite values only (runs
  that stopped early contribute NaN, not zero).
- :func:`step_resample`: puts per-trial values of seeds with different sample times on a
  common time grid (the value of the latest trial finished by each time), as needed for
  curves against collected sample time (thesis Figs. 4.7, 4.9).
- :func:`wilson_interval`: a success rate's confidence interval that stays inside [0, 1].
- :func:`finite_mean`: the mean of the finite entries (NaN when there are none), e.g. of
  K_s over a trial whose exploration steps have no plan.
"""

from __future__ import annotations

import numpy as np

from trmbrl.errors import ShapeError, check_ndim


def finite_mean(values) -> float:
    """Mean of the finite entries of ``values``; NaN if none is finite."""
    v = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(v)
    return float(v[finite].mean()) if finite.any() else float("nan")


def _sps():
    # scipy.stats takes ~1 s to import; sweep workers re-import the CLI's modules, so it
    # is imported only where a statistic is computed.
    from scipy import stats

    return stats


def mean_ci(values, axis: int = 0, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Mean and CI half-width across ``axis`` (seeds), ignoring NaN.

    Args:
        values: Array whose ``axis`` indexes seeds, e.g. shape (n_seeds, n_trials).
        axis: The seed axis.
        level: Confidence level in (0, 1).

    Returns:
        ``(mean, half_width)``, each with ``axis`` removed. ``half_width`` is NaN where
        fewer than two finite values exist; ``mean`` is NaN where none exists.
    """
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    y = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(y)
    n = finite.sum(axis=axis)
    total = np.where(finite, y, 0.0).sum(axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, total / np.maximum(n, 1), np.nan)
        dev = np.where(finite, y - np.expand_dims(mean, axis), 0.0)
        var = (dev**2).sum(axis=axis) / (n - 1)
        t = _sps().t.ppf(0.5 + level / 2.0, np.maximum(n - 1, 1))
        half = np.where(n > 1, t * np.sqrt(var / n), np.nan)
    return mean, half


def step_resample(times, values, grid) -> np.ndarray:
    """Value of the latest finished trial at each grid time, per seed.

    Args:
        times: Cumulative sample time at the end of each trial, shape (n_seeds, n_trials)
            [s], non-decreasing along trials; NaN pads seeds with fewer trials.
        values: Per-trial values, shape (n_seeds, n_trials).
        grid: Query times, shape (G,) [s].

    Returns:
        Shape (n_seeds, G); NaN before a seed's first trial ends, the last trial's value
        after it.
    """
    times = check_ndim("times", times, 2).astype(np.float64)
    values = check_ndim("values", values, 2).astype(np.float64)
    grid = check_ndim("grid", grid, 1).astype(np.float64)
    if times.shape != values.shape:
        raise ShapeError(f"times {times.shape} and values {values.shape} must match")
    out = np.full((times.shape[0], grid.shape[0]), np.nan)
    for s in range(times.shape[0]):
        ok = np.isfinite(times[s])
        t, v = times[s, ok], values[s, ok]
        if np.any(np.diff(t) < 0):
            raise ValueError(f"times of seed row {s} must be non-decreasing, got {t}")
        idx = np.searchsorted(t, grid, side="right") - 1
        out[s] = np.where(idx >= 0, v[np.clip(idx, 0, None)], np.nan) if len(t) else np.nan
    return out


def wilson_interval(successes: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval ``(lo, hi)`` of a success rate ``successes / n``."""
    if n <= 0:
        return (np.nan, np.nan)
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, n={n}], got {successes}")
    z = _sps().norm.ppf(0.5 + level / 2.0)
    p = successes / n
    denom = 1.0 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denom
    return (float(max(0.0, centre - half)), float(min(1.0, centre + half)))


def stack_ragged(rows: list[np.ndarray]) -> np.ndarray:
    """Stack 1-D arrays of different lengths into (len(rows), max_len), NaN-padded."""
    width = max((len(r) for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = np.asarray(r, dtype=np.float64)
    return out
