"""Reusable matplotlib helpers in the forms of the thesis figures.

- :func:`plot_mean_ci`: mean ± 95 % CI across seeds against the trial (Figs. 3.6, 3.7).
- :func:`plot_mean_ci_vs_time`: the same against collected sample time, for seeds whose
  trials end at different times (Figs. 4.7, 4.9).
- :func:`success_rate_bars`: success-rate bars with the rate printed above each bar
  (Figs. 4.12, 4.13).
- :func:`workspace_heatmap`: maximum value per workspace cell (Fig. 3.8), computed by
  :func:`max_per_cell`.

The helpers draw on a given ``Axes`` and return what they drew, so figures compose. They
use ``matplotlib.figure.Figure`` directly (no pyplot state, no GUI backend needed);
:func:`save_figure` writes a PNG atomically.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from trmbrl.errors import ShapeError, check_ndim
from trmbrl.lab.results import atomic_path
from trmbrl.lab.stats import mean_ci, step_resample, wilson_interval


def new_figure(
    ncols: int = 1, *, width: float = 5.0, height: float = 3.5, wrap: int | None = None
) -> tuple[Figure, list[Axes]]:
    """A figure with ``ncols`` axes (each ``width`` x ``height`` inches), side by side or,
    with ``wrap``, in rows of at most ``wrap`` (unused cells of the last row hidden)."""
    cols = ncols if wrap is None else min(ncols, wrap)
    rows = -(-ncols // cols)
    fig = Figure(figsize=(width * cols, height * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[ncols:]:
        ax.set_visible(False)
    return fig, list(axes[:ncols])


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write ``fig`` to a PNG at ``path`` atomically and return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path


def plot_mean_ci(ax: Axes, x, values, *, label: str | None = None, color=None, level: float = 0.95):
    """Draw the mean across seeds with a shaded CI band.

    Args:
        ax: Target axes.
        x: Abscissa, shape (K,), e.g. trial indices.
        values: Per-seed values, shape (n_seeds, K); NaN marks missing entries.
        label: Legend label (the seed count is appended).
        color: Matplotlib colour (default: next in the cycle).
        level: Confidence level of the band.

    Returns:
        ``(mean, half_width)``, each of shape (K,).
    """
    values = check_ndim("values", values, 2)
    x = check_ndim("x", x, 1)
    if values.shape[1] != x.shape[0]:
        raise ShapeError(f"values {values.shape} must have len(x) = {x.shape[0]} columns")
    mean, half = mean_ci(values, axis=0, level=level)
    n = values.shape[0]
    text = f"{label} (n={n})" if label else f"n={n}"
    (line,) = ax.plot(x, mean, color=color, label=text, marker="o" if len(x) < 30 else None, ms=3)
    band = np.nan_to_num(half)
    ax.fill_between(x, mean - band, mean + band, color=line.get_color(), alpha=0.25, lw=0)
    return mean, half


def plot_mean_ci_vs_time(
    ax: Axes,
    times,
    values,
    *,
    grid=None,
    n_grid: int = 200,
    label: str | None = None,
    color=None,
    level: float = 0.95,
):
    """Draw mean ± CI against collected sample time, each seed held at its latest trial.

    Args:
        ax: Target axes.
        times: Cumulative sample time at the end of each trial, shape (n_seeds, n_trials) [s].
        values: Per-trial values, shape (n_seeds, n_trials).
        grid: Query times, shape (G,) [s]; default: ``n_grid`` points from the earliest
            first-trial end to the latest end.
        n_grid: Grid size if ``grid`` is None.
        label: Legend label.
        color: Matplotlib colour.
        level: Confidence level.

    Returns:
        ``(grid, mean, half_width)``.
    """
    times = np.asarray(times, dtype=np.float64)
    if grid is None:
        grid = np.linspace(np.nanmin(times[:, 0]), np.nanmax(times), n_grid)
    resampled = step_resample(times, values, grid)
    mean, half = plot_mean_ci(ax, np.asarray(grid), resampled, label=label, color=color, level=level)
    return np.asarray(grid), mean, half


def success_rate_bars(
    ax: Axes,
    labels: Sequence[str],
    successes: Sequence,
    *,
    show_ci: bool = True,
    level: float = 0.95,
    color="tab:blue",
):
    """Draw one bar per setting with its success rate [%] printed above it.

    Args:
        ax: Target axes.
        labels: Setting names, length B.
        successes: B boolean arrays (one entry per seed or trial).
        show_ci: Draw Wilson confidence intervals as error bars.
        level: Confidence level.
        color: Bar colour.

    Returns:
        Success rates in percent, shape (B,).
    """
    if len(labels) != len(successes):
        raise ShapeError(f"{len(labels)} labels for {len(successes)} success arrays")
    counts = [(int(np.sum(s)), int(np.size(s))) for s in successes]
    rates = np.array([100.0 * k / n if n else np.nan for k, n in counts])
    pos = np.arange(len(labels))
    err = None
    if show_ci:
        intervals = np.array([wilson_interval(k, n, level) for k, n in counts]) * 100.0
        err = np.abs(intervals.T - rates)
    bars = ax.bar(pos, rates, color=color, yerr=err, capsize=4)
    ax.bar_label(
        bars, labels=[f"{r:.1f} %\n({k}/{n})" for r, (k, n) in zip(rates, counts)], padding=3, fontsize=8
    )
    ax.set_xticks(pos, labels, rotation=20 if max(map(len, labels), default=0) > 8 else 0)
    ax.set_ylim(0, 125)  # room for the labels above 100 %
    ax.set_ylabel("success rate [%]")
    return rates


def max_per_cell(x, y, values, *, bins: int | tuple[int, int] = 40, extent=None):
    """Maximum of ``values`` over the samples in each cell of a regular 2-D grid.

    Args:
        x: Sample x positions, shape (N,) [m].
        y: Sample y positions, shape (N,) [m].
        values: Sample values, shape (N,).
        bins: Cells per axis, or ``(nx, ny)``.
        extent: ``(xmin, xmax, ymin, ymax)``; default: the samples' bounding box.

    Returns:
        ``(grid, x_edges, y_edges)`` with ``grid`` of shape (ny, nx) (rows = y), NaN in
        empty cells.
    """
    x, y, v = (np.asarray(a, dtype=np.float64).ravel() for a in (x, y, values))
    if not (x.shape == y.shape == v.shape):
        raise ShapeError(f"x {x.shape}, y {y.shape} and values {v.shape} must match")
    nx, ny = (bins, bins) if isinstance(bins, int) else bins
    if extent is None:
        extent = (x.min(), x.max(), y.min(), y.max())
    x_edges = np.linspace(extent[0], extent[1], nx + 1)
    y_edges = np.linspace(extent[2], extent[3], ny + 1)
    ix = np.clip(np.searchsorted(x_edges, x, side="right") - 1, 0, nx - 1)
    iy = np.clip(np.searchsorted(y_edges, y, side="right") - 1, 0, ny - 1)
    inside = (x >= extent[0]) & (x <= extent[1]) & (y >= extent[2]) & (y <= extent[3])
    grid = np.full(ny * nx, -np.inf)
    np.maximum.at(grid, iy[inside] * nx + ix[inside], v[inside])
    grid[np.isneginf(grid)] = np.nan
    return grid.reshape(ny, nx), x_edges, y_edges


def workspace_heatmap(
    ax: Axes,
    x,
    y,
    values,
    *,
    bins: int | tuple[int, int] = 40,
    extent=None,
    vmin=None,
    vmax=None,
    cmap: str = "viridis",
    label: str | None = None,
):
    """Draw the maximum value per workspace cell (empty cells blank) with a colour bar.

    Arguments as in :func:`max_per_cell`; ``vmin``/``vmax`` share one colour scale across
    panels. Returns the ``AxesImage``.
    """
    grid, xe, ye = max_per_cell(x, y, values, bins=bins, extent=extent)
    image = ax.imshow(
        grid,
        origin="lower",
        extent=(xe[0], xe[-1], ye[0], ye[-1]),
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        aspect="equal",
        interpolation="nearest",
    )
    ax.figure.colorbar(image, ax=ax, label=label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return image
