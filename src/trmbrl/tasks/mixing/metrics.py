"""Per-trial metrics of the contact-safe mixing task (thesis §3.3.3, Figs. 3.6-3.8).

Pure NumPy functions of one trial's per-step records:

- mean tracking error ‖p* - p^ee‖₂ (m), the thesis' learning-efficiency measure (a trial
  has "acquired" the task below 2 cm);
- the mean of the top 3 %, 5 % and 10 % stick forces (N), the contact-intensity measure of
  Figs. 3.6-3.7; the per-step force is the maximum over the step's physics substeps;
- mean K_s (Eq. 3.6), Fig. 3.7's middle panel;
- per-location maxima of the stick force and tip speed over the bowl, Fig. 3.8's maps.
"""

from __future__ import annotations

import math

import numpy as np

from trmbrl.errors import ConfigError, ShapeError
from trmbrl.lab.stats import finite_mean

TOP_FRACTIONS = (0.03, 0.05, 0.10)


def _vector(name: str, x) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or a.size == 0:
        raise ShapeError(f"{name} must be a non-empty 1-D array, got shape {a.shape}")
    return a


def top_fraction_mean(values, fraction: float) -> float:
    """Mean of the largest ``ceil(fraction * n)`` values (at least one).

    Args:
        values: per-step values (n,), e.g. stick forces in N; must be finite.
        fraction: in (0, 1], e.g. 0.05 for "top 5 %".
    """
    v = _vector("values", values)
    if not 0.0 < fraction <= 1.0:
        raise ConfigError(f"fraction must be in (0, 1], got {fraction!r}")
    if not np.all(np.isfinite(v)):
        raise ConfigError("values must be finite")
    k = max(1, math.ceil(fraction * v.size - 1e-9))
    return float(np.mean(np.partition(v, v.size - k)[v.size - k :]))


def force_metrics(stick_force) -> dict[str, float]:
    """Top-3/5/10 % means, maximum and mean of a trial's per-step stick forces (n,), N."""
    f = _vector("stick_force", stick_force)
    out = {f"force_top{round(100 * q)}": top_fraction_mean(f, q) for q in TOP_FRACTIONS}
    out["force_max"] = float(f.max())
    out["force_mean"] = float(f.mean())
    return out


def mean_k_s(k_s) -> float:
    """Mean K_s over a trial's planned steps (n,); NaN entries (no plan, e.g. the random
    exploration trial) are skipped, and an all-NaN trial gives NaN."""
    return finite_mean(_vector("k_s", k_s))


def trial_metrics(tracking_error, stick_force, k_s, success_error: float = 0.02) -> dict:
    """All per-trial numbers of Figs. 3.6-3.7.

    Args:
        tracking_error: per-step ‖p* - p^ee‖₂ (n,), m.
        stick_force: per-step stick force (n,), N.
        k_s: per-step K_s (n,), NaN where not planned.
        success_error: acquisition threshold on the mean tracking error, m (thesis: 2 cm).
    """
    e = _vector("tracking_error", tracking_error)
    err = float(e.mean())
    return {
        "tracking_error": err,
        "success": bool(err < success_error),
        **force_metrics(stick_force),
        "k_s_mean": mean_k_s(k_s),
    }


def location_max_map(xy, values, center, radius: float, bins: int = 24):
    """Maximum of ``values`` per cell of a square grid over the bowl (Fig. 3.8).

    Args:
        xy: positions (n, 2), m (e.g. the stick tip's).
        values: value at each position (n,), e.g. force in N or speed in m/s.
        center: bowl centre (2,), m.
        radius: half-width of the mapped square, m (the bowl's radius).
        bins: cells per side.

    Returns:
        (grid (bins, bins) indexed [ix, iy], NaN where nothing was observed;
        edges (bins + 1,) relative to the centre along either axis, m). Points outside the
        square are dropped.
    """
    p = np.asarray(xy, dtype=np.float64)
    v = _vector("values", values)
    if p.ndim != 2 or p.shape != (v.size, 2):
        raise ShapeError(f"xy must have shape ({v.size}, 2), got {p.shape}")
    if not (radius > 0 and isinstance(bins, int) and bins >= 1):
        raise ConfigError(f"need radius > 0 and an int bins >= 1, got {radius!r}, {bins!r}")
    edges = np.linspace(-radius, radius, bins + 1)
    rel = p - np.asarray(center, dtype=np.float64)
    idx = np.floor((rel + radius) / (2 * radius) * bins).astype(int)
    idx = np.where(rel == radius, bins - 1, idx)  # the far edge belongs to the last cell
    keep = np.all((idx >= 0) & (idx < bins), axis=1) & np.isfinite(v)
    grid = np.full((bins, bins), -np.inf)
    np.maximum.at(grid, (idx[keep, 0], idx[keep, 1]), v[keep])
    grid[np.isneginf(grid)] = np.nan
    return grid, edges
