"""Fig. 4.13's alternating mode: the measured CoM speed against distance, the reference over it.

v_p is the CoM speed at the peak of the stride (Eq. 4.28: E* = m|g|L_stan + ½ m v_p²), so
besides the CoM speed Ṗ_x at every step we mark the speed at each single support's apex
(the highest hip), the point the reference speaks of, and draw the reference v_p that the
speed schedule set (``info.v_peak``) as a step line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trmbrl.lab.plots import new_figure, save_figure
from trmbrl.tasks.biped.phases import SS

#: qpos index of the hip height (the model's root_z slide joint).
ROOT_Z = 1


def apex_index(hip_z, phase) -> np.ndarray:
    """The step of the highest hip in each single-support phase."""
    ss = np.flatnonzero(np.asarray(phase) == SS)
    if not len(ss):
        return ss
    runs = np.split(ss, np.flatnonzero(np.diff(ss) > 1) + 1)
    return np.array([r[np.argmax(np.asarray(hip_z)[r])] for r in runs])


def _columns(arrays: dict):
    x = np.asarray(arrays["info.distance"], dtype=np.float64)
    vx = np.asarray(arrays["info.com_vel"], dtype=np.float64)[:, 0]
    top = apex_index(np.asarray(arrays["qpos"], dtype=np.float64)[:, ROOT_Z], arrays["info.phase"])
    return x, vx, np.asarray(arrays["info.v_peak"], dtype=np.float64), top


def speed_profile(arrays: dict, path: Path, title: str) -> Path:
    """Draw one trial's CoM speed and reference against distance from its saved arrays."""
    x, vx, ref, top = _columns(arrays)
    ax_x, ax_v = x[top], vx[top]
    fig, (ax,) = new_figure(1, width=9.0, height=3.8)
    ax.plot(x, vx, color="0.65", lw=0.8, label="CoM speed Ṗ_x, every step")
    ax.plot(ax_x, ax_v, "o", ms=3.5, color="tab:blue", label="Ṗ_x at each single support's apex")
    ax.step(x, ref, where="post", color="tab:red", lw=1.6, label="reference v_p (E*, Eq. 4.28)")
    for mark in np.arange(5.0, max(5.0, float(x.max())), 5.0):
        ax.axvline(mark, color="0.85", lw=0.6, ls=":")
    ax.set(
        xlabel="distance walked P_x [m]",
        ylabel="CoM speed [m/s]",
        title=f"{title}\nmeasured CoM speed against the alternating reference (Fig. 4.13)",
        ylim=(min(-0.1, float(np.nanmin(vx)) - 0.05), max(1.0, float(np.nanmax(vx)) + 0.1)),
    )
    ax.legend(fontsize=7, loc="upper left")
    return save_figure(fig, path)


def tracking(arrays: dict) -> dict:
    """Per reference speed: the apexes' mean speed and its RMS error against v_p [m/s]."""
    x, vx, ref, top = _columns(arrays)
    out = {}
    for v in sorted(set(ref[top].tolist())):
        sel = top[ref[top] == v]
        out[f"{v:g}"] = {
            "apexes": int(len(sel)),
            "apex_speed_mean": float(np.mean(vx[sel])),
            "apex_speed_rmse": float(np.sqrt(np.mean((vx[sel] - v) ** 2))),
            "distance_m": [float(x[sel].min()), float(x[sel].max())],
        }
    return out


__all__ = ["apex_index", "speed_profile", "tracking"]
