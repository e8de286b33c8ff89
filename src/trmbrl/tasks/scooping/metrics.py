"""Per-trial metrics of the scooping task (thesis §3.3.4, Figs. 3.14-3.15; issue 14).

Pure NumPy functions of one trial's per-step readings (:class:`~.env.ScoopingEnv`'s
``info`` dicts):

- exploration spread around the reference (Fig. 3.14): the top-view (xy) distance of the
  spoon's bowl centre to the reference at the same time index, its mean and 95th
  percentile, and the number of 1 cm x 1 cm top-view cells the spoon visited;
- mess (Fig. 3.15): particles outside both containers (and the spoon) at the trial's end;
- task success: particles transferred (the rise of the target container's count over the
  trial); a trial is a *successful scoop* if it transfers at least half of what the
  reference replay transfers;
- contact intensity: the mean of the top 5 % and the maximum of the per-step wrist force
  (each step's value is the maximum over its physics substeps), as mixing's stick force.
"""

from __future__ import annotations

import numpy as np

from trmbrl.errors import ConfigError, ShapeError
from trmbrl.tasks.mixing.metrics import top_fraction_mean

CELL_M = 0.01
SUCCESS_SHARE = 0.5


def _xy(name: str, points) -> np.ndarray:
    a = np.asarray(points, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] not in (2, 3) or len(a) == 0:
        raise ShapeError(f"{name} must have shape (T, 2) or (T, 3), got {a.shape}")
    return a[:, :2]


def top_view_distance(spoon, reference) -> np.ndarray:
    """‖p_xy - p*_xy‖₂ per step (T,), m, for spoon and reference positions (T, 2|3)."""
    s, r = _xy("spoon", spoon), _xy("reference", reference)
    if s.shape != r.shape:
        raise ShapeError(f"spoon {s.shape} and reference {r.shape} must have the same length")
    return np.linalg.norm(s - r, axis=1)


def cells_visited(spoon, cell: float = CELL_M) -> int:
    """Number of distinct top-view cells of side ``cell`` m that the spoon entered."""
    if not cell > 0:
        raise ConfigError(f"cell must be > 0, got {cell!r}")
    idx = np.floor(_xy("spoon", spoon) / cell).astype(np.int64)
    return int(len(np.unique(idx, axis=0)))


def is_success(transferred: float, reference_transfer: float, share: float = SUCCESS_SHARE) -> bool:
    """A successful scoop moves at least ``share`` of the reference replay's transfer."""
    if not reference_transfer > 0:
        raise ConfigError(f"reference_transfer must be > 0, got {reference_transfer!r}")
    return bool(transferred >= share * reference_transfer)


def trial_metrics_from_arrays(
    spoon,
    reference,
    force,
    *,
    target_start: int,
    target_end: int,
    outside_end: int,
    spoon_end: int,
    reference_transfer: float,
) -> dict:
    """All per-trial metrics from one trial's arrays.

    Args:
        spoon: bowl-centre positions p_k (T, 3), m, at the time indices k of ``reference``.
        reference: p*_k (T, 3), m, the same time indices.
        force: per-step wrist force (maximum over each step's substeps), (S,), N.
        target_start, target_end: particles in the target container before and after.
        outside_end, spoon_end: particles outside both containers / in the spoon at the end.
        reference_transfer: particles that the reference replay transfers (> 0).

    Returns:
        ``distance_mean``/``distance_p95`` (m), ``cells_visited``, ``transferred``,
        ``scattered`` (outside both containers and the spoon, at the end), ``in_spoon``,
        ``success`` (bool), ``force_top5``/``force_max`` (N).
    """
    d = top_view_distance(spoon, reference)
    f = np.asarray(force, dtype=np.float64)
    transferred = int(target_end - target_start)
    return {
        "distance_mean": float(d.mean()),
        "distance_p95": float(np.percentile(d, 95)),
        "cells_visited": cells_visited(spoon),
        "transferred": transferred,
        "scattered": int(outside_end),
        "in_spoon": int(spoon_end),
        "success": is_success(transferred, reference_transfer),
        "force_top5": top_fraction_mean(f, 0.05),
        "force_max": float(f.max()),
    }


def trial_metrics(infos, reference_positions, reference_transfer: float) -> dict:
    """:func:`trial_metrics_from_arrays` from a trial's infos [info_0 (reset), ..., info_T].

    ``reference_positions`` holds p*_k (≥ T + 1, 3); row k is compared with info_k.
    """
    if len(infos) < 2:
        raise ShapeError(f"infos must hold the reset info and at least one step, got {len(infos)}")
    spoon = np.stack([i["spoon_pos"] for i in infos])
    ref = np.asarray(reference_positions, dtype=np.float64)
    if len(ref) < len(spoon):
        raise ShapeError(f"reference has {len(ref)} poses, the trial {len(spoon)}")
    return trial_metrics_from_arrays(
        spoon,
        ref[: len(spoon)],
        [i["wrist_force_max"] for i in infos[1:]],
        target_start=infos[0]["particles_target"],
        target_end=infos[-1]["particles_target"],
        outside_end=infos[-1]["particles_outside"],
        spoon_end=infos[-1]["particles_spoon"],
        reference_transfer=reference_transfer,
    )
