"""Fig. 3.8 in the thesis' form: stick force and tip speed maps of settings (1)-(6).

The thesis (§3.3.3, lines 534-577) shows, for six uncertainty-awareness settings, the
maximum stick force (upper half) and the matching stick velocity (lower half) observed at
each location of the bowl over the twelve trials of one learning run, in a top view with
the bowl boundary (solid) and the reference mixing circle (dashed). The settings are

    (1) {α_s, α_t = 0} (standard, contact-unsafe), (2) {0, 6}, (3) {0, 9} (scaling disabled),
    (4) {6, 0}, (5) {9, 0} (translating disabled), (6) {6, 6} (ours),

with ln α written as α (SPEC §6). :func:`draw_fig3_8` draws one row per quantity and one
column per setting, with one colour scale per row (so panels compare), axes in cm from
the bowl centre, and the settings' thesis labels; a fig3_8 sweep's settings that are not
among (1)-(6) (e.g. {9, 9}) are left out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from trmbrl.lab import results as R
from trmbrl.lab.plots import max_per_cell, new_figure, save_figure

#: (ln α_s, ln α_t) of the thesis' settings (1)-(6); None is α = 0.
THESIS_SETTINGS: dict[int, tuple[float | None, float | None]] = {
    1: (None, None),
    2: (None, 6.0),
    3: (None, 9.0),
    4: (6.0, None),
    5: (9.0, None),
    6: (6.0, 6.0),
}
_ROLE = {
    1: "standard (contact-unsafe)",
    2: "scaling disabled",
    3: "scaling disabled",
    4: "translating disabled",
    5: "translating disabled",
    6: "ours",
}
ROWS = (("stick_force", "max stick force [N]"), ("tip_speed", "max stick-tip speed [m/s]"))
CELL_CM = 0.5  # map resolution: 5 mm cells


def setting_label(number: int) -> str:
    """E.g. ``(6) ours: ln α_s = 6, ln α_t = 6``."""
    a_s, a_t = THESIS_SETTINGS[number]

    def fmt(v):
        return "0 (off)" if v is None else f"{v:g}"

    return f"({number}) {_ROLE[number]}\nln α_s = {fmt(a_s)}, ln α_t = {fmt(a_t)}"


def thesis_number(ln_alpha_s, ln_alpha_t) -> int | None:
    """The thesis' number (1)-(6) of a run's (ln α_s, ln α_t), or None."""
    for k, (a_s, a_t) in THESIS_SETTINGS.items():
        if _same(a_s, ln_alpha_s) and _same(a_t, ln_alpha_t):
            return k
    return None


def _same(a, b) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and abs(float(a) - float(b)) < 1e-9)


def collect(runs: Sequence[Path]) -> dict[int, dict[str, np.ndarray]]:
    """Thesis number -> concatenated per-step tip xy, force and speed over its runs' trials."""
    cols = ("tip_0", "tip_1", "stick_force", "tip_speed")
    out: dict[int, list[dict]] = {}
    for run in runs:
        cfg = R.read_json(Path(run) / R.CONFIG).get("config", {})
        space = cfg.get("space", "uncertainty")
        k = 1 if space == "fixed" else None
        if space == "uncertainty":
            k = thesis_number(cfg.get("ln_alpha_s"), cfg.get("ln_alpha_t"))
        steps = R.load_steps(run)
        if k is None or not all(c in steps for c in cols):
            continue
        out.setdefault(k, []).append(steps)
    merged = {}
    for k, v in sorted(out.items()):
        cat = {c: np.concatenate([np.asarray(s[c], dtype=np.float64) for s in v]) for c in cols}
        merged[k] = {
            "tip": np.stack([cat["tip_0"], cat["tip_1"]], axis=1),
            "stick_force": cat["stick_force"],
            "tip_speed": cat["tip_speed"],
        }
    return merged


def draw_fig3_8(
    data: Mapping[int, Mapping[str, np.ndarray]],
    out: Path,
    *,
    bowl_center=(0.40, 0.20),
    bowl_diameter: float = 0.24,
    circle_diameter: float = 0.10,
) -> Path | None:
    """Write ``fig3_8_maps.png``: 2 rows (force, speed) x one column per setting present.

    Args:
        data: thesis number -> {"tip": (N, 2) m, "stick_force": (N,) N, "tip_speed": (N,)
            m/s}, e.g. from :func:`collect`.
        out: directory for the figure.
        bowl_center, bowl_diameter: the bowl, m (the scene's defaults).
        circle_diameter: the reference circle, m (thesis §3.3.2: 0.1 m).
    """
    if not data:
        return None
    half = 0.5 * bowl_diameter * 100 + 1.0  # cm, one beyond the rim
    bins = int(round(2 * half / CELL_CM))
    extent = (-half, half, -half, half)
    numbers = sorted(data)
    fig, axes = new_figure(2 * len(numbers), width=3.0, height=3.0, wrap=len(numbers))
    axes = np.asarray(axes).reshape(2, len(numbers))
    theta = np.linspace(0, 2 * np.pi, 200)
    for row, (col, label) in enumerate(ROWS):
        grids = []
        for k in numbers:
            xy = (np.asarray(data[k]["tip"]) - np.asarray(bowl_center)) * 100.0
            grids.append(max_per_cell(xy[:, 0], xy[:, 1], data[k][col], bins=bins, extent=extent)[0])
        vmax = (
            max(float(np.nanmax(g)) for g in grids if np.isfinite(g).any())
            if any(np.isfinite(g).any() for g in grids)
            else 1.0
        )
        for j, (k, grid) in enumerate(zip(numbers, grids)):
            ax = axes[row, j]
            image = ax.imshow(
                grid,
                origin="lower",
                extent=extent,
                cmap="viridis",
                vmin=0.0,
                vmax=vmax,
                interpolation="nearest",
            )
            r_bowl, r_ref = 50.0 * bowl_diameter, 50.0 * circle_diameter
            ax.plot(r_bowl * np.cos(theta), r_bowl * np.sin(theta), "k-", lw=1.2)
            ax.plot(r_ref * np.cos(theta), r_ref * np.sin(theta), "k--", lw=1.0)
            ax.set(xlim=extent[:2], ylim=extent[2:], aspect="equal")
            if row == len(ROWS) - 1:
                ax.set_xlabel("x from bowl centre [cm]")
            else:
                ax.set_title(setting_label(k), fontsize=9)
            if j == 0:
                ax.set_ylabel("y from bowl centre [cm]")
        fig.colorbar(image, ax=list(axes[row]), label=label, shrink=0.9)
    fig.suptitle(
        "Fig. 3.8: maximum stick force (top) and stick-tip speed (bottom) per location over 12 trials; "
        "bowl boundary solid, reference circle dashed",
        fontsize=10,
    )
    return save_figure(fig, Path(out) / "fig3_8_maps.png")


def report_section(groups: Mapping[str, list[Path]]) -> tuple[list[str], dict]:
    """``PlotSpec.analysis`` hook of ``fig3_8``: the mixing claims section, plus
    ``fig3_8_maps.png`` in the sweep's ``figures/`` (the common parent of its runs)."""
    from trmbrl.tasks.mixing.claims import report_section as claims_section

    lines, result = claims_section(dict(groups))
    runs = [Path(p) for paths in groups.values() for p in paths]
    if not runs:
        return lines, result
    path = draw_fig3_8(collect(runs), R.report_dir(runs) / "figures")
    return lines + ([f"Maps in the thesis' form: figures/{path.name}", ""] if path else []), result
