"""Top-view pictures of Figs. 3.14 and 3.15 from recorded scooping runs.

- :func:`exploration_trajectories` (Fig. 3.14): per method, the spoon's top-view path in
  every trial of one run (its lowest seed), the reference (black) and the two containers
  (source dark grey, target light grey), as the thesis draws them;
- :func:`scattered_particles` (Fig. 3.15): per method, where the particles lie after the
  run's 6th successful scoop (or after its last trial if it never gets there), with the
  count of those outside both containers.

The per-trial curves (scattered particles and spread against the trial) are
``trmbrl plot``'s generic ``*_vs_trial.png``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trmbrl.lab import results as R
from trmbrl.lab.plots import new_figure, save_figure
from trmbrl.tasks.scooping.model import (
    FLOOR_Z,
    SOURCE_CENTER,
    TARGET_CENTER,
    WALL_HEIGHT,
    WALL_THICKNESS,
    ScoopingConfig,
    in_container,
)
from trmbrl.tasks.scooping.reference import scoop_reference

_EXTENT = (-0.3, 0.65, -0.6, 0.6)  # x0, x1, y0, y1 of the top view, m (the reach is 0.53 m)


def _containers(ax, config: ScoopingConfig = ScoopingConfig()) -> None:
    import matplotlib.patches as mpatches

    r = 0.5 * config.container_diameter + 0.5 * WALL_THICKNESS
    for centre, grey in ((SOURCE_CENTER, "0.35"), (TARGET_CENTER, "0.7")):
        ax.add_patch(mpatches.Circle(centre, r, fill=False, lw=2.5, color=grey))
    ax.plot([0], [0], "ks", ms=6)
    ax.set(xlim=_EXTENT[:2], ylim=_EXTENT[2:], aspect="equal", xlabel="x [m]", ylabel="y [m]")


def exploration_trajectories(groups: dict, out: Path) -> Path:
    """Fig. 3.14: every trial's spoon path per method (lowest seed), over the reference."""
    ref = scoop_reference().positions
    fig, axes = new_figure(len(groups), width=4.0, height=4.6)
    for ax, (method, runs) in zip(axes, groups.items()):
        steps = R.load_steps(runs[0].path)
        trial = np.asarray(steps["trial"])
        trials = np.unique(trial)
        colors = _cmap()(np.linspace(0, 1, max(len(trials), 2)))
        for c, k in zip(colors, trials):
            m = trial == k
            ax.plot(steps["spoon_0"][m], steps["spoon_1"][m], color=c, lw=0.7, alpha=0.7)
        ax.plot(ref[:, 0], ref[:, 1], "k-", lw=2, label="reference")
        _containers(ax)
        ax.set_title(f"{method}, seed {runs[0].seed}: {len(trials)} trials")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle("Fig. 3.14: top-view spoon trajectories (colour: trial, early → late)")
    return save_figure(fig, out / "fig3_14_trajectories.png")


def _cmap():
    import matplotlib

    return matplotlib.colormaps["viridis"]


def scattered_particles(groups: dict, out: Path, k: int = 6) -> Path:
    """Fig. 3.15: particle positions after the k-th successful scoop per method."""
    cfg = ScoopingConfig()
    fig, axes = new_figure(len(groups), width=4.0, height=4.6)
    for ax, (method, runs) in zip(axes, groups.items()):
        run = runs[0]
        hits = np.flatnonzero(np.cumsum(np.asarray(run.trials["success"], bool)) >= k)
        trial = int(hits[0]) if len(hits) else int(run.trials["trial"][-1])
        p = R.load_arrays(run.path, trial)["particles_end"]
        inside = in_container(p, SOURCE_CENTER, cfg) | in_container(p, TARGET_CENTER, cfg)
        ax.scatter(p[inside, 0], p[inside, 1], s=4, color="0.6")
        ax.scatter(p[~inside, 0], p[~inside, 1], s=8, color="tab:orange")
        _containers(ax, cfg)
        when = (
            f"after success {k} (trial {trial + 1})"
            if len(hits)
            else f"never {k} successes; after trial {trial + 1}"
        )
        x0, x1, y0, y1 = _EXTENT
        beyond = int((~inside & ((p[:, 0] < x0) | (p[:, 0] > x1) | (p[:, 1] < y0) | (p[:, 1] > y1))).sum())
        ax.set_title(
            f"{method}, seed {run.seed}: {int((~inside).sum())} outside ({beyond} beyond this view)\n{when}",
            fontsize=9,
        )
    fig.suptitle("Fig. 3.15: particles outside both containers (orange)")
    return save_figure(fig, out / "fig3_15_scattered.png")


def reference_views(out: Path) -> Path:
    """The reference from the top and from the front (cf. Fig. 3.13), coloured by phase,
    with the spoon pitch against time."""
    from trmbrl.tasks.scooping import kinematics
    from trmbrl.tasks.scooping.reference import PHASES

    ref = scoop_reference()
    t = np.arange(ref.num_steps + 1) * ref.dt
    fig, (top, front, pitch) = new_figure(3, width=4.2, height=4.0)
    colors = _cmap()(np.linspace(0, 1, len(PHASES)))
    for c, (name, t0, t1) in zip(colors, PHASES):
        m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
        p = ref.positions[m]
        top.plot(p[:, 0], p[:, 1], "o-", color=c, ms=3, label=name)
        front.plot(p[:, 1], p[:, 2], "o-", color=c, ms=3)
        pitch.plot(t[m], np.degrees(kinematics.spoon_pitch(ref.joints[m])), "o-", color=c, ms=3)
    _containers(top)
    top.set(xlim=(0.0, 0.45), ylim=(-0.35, 0.35), title="top view")
    top.legend(fontsize=7, loc="center left")
    front.set(xlabel="y [m]", ylabel="z [m]", title="front view (bowl centre)")
    front.axhline(FLOOR_Z + WALL_HEIGHT, color="0.5", ls="--", lw=1, label="container rim")
    front.legend(fontsize=7)
    pitch.set(xlabel="time [s]", ylabel="spoon pitch φ [deg]", title="pitch (nose up > 0)")
    fig.suptitle("Scoop-and-pour reference: 65 steps x 0.2 s")
    return save_figure(fig, Path(out) / "reference_trajectory.png")


def draw_all(groups: dict, out: Path) -> list[Path]:
    """Both pictures for runs grouped by method (:func:`.claims.collect`)."""
    out = Path(out)
    return [exploration_trajectories(groups, out), scattered_particles(groups, out)]
