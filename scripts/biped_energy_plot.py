"""Fig. 4.8-style plot: the energy state of one learnt walk, actual against model-predicted.

Reads one trial of a ``fig4_7``/``fig4_9`` run with the 9-dim energy state (Eq. 4.25,
z = [Θ, θ_T, E]) and draws each entry of E = [E_g, E_R, sign(Ṗ_T) E_T, E_S] (Eq. 4.27)
and 1ᵀE: the measured z_{t+1} (solid) and the phase model's one-step predictive mean made
at t (dashed), with the double-support steps shaded. E* (Eq. 4.28) is drawn on 1ᵀE.

Usage::

    python scripts/biped_energy_plot.py runs/biped_ours_s0              # the longest learnt trial
    python scripts/biped_energy_plot.py runs/biped_ours_s0 --trial 120 --seconds 6

Writes ``<out>`` (default ``<run>/figures/energy_exchange_trial_XXX.png``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.lab.plots import new_figure, save_figure
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped.figures import longest_learnt_trial

#: Entries of E in the 9-dim energy state (Eq. 4.25: Θ 4, θ_T 1, then E 4).
ENERGY = slice(5, 9)
NAMES = ("E_g, gravitational", "E_R, radial kinetic", "sign(Ṗ_T) E_T, tangential kinetic", "E_S, elastic")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--trial", type=int, default=None, help="default: the longest learnt walk")
    ap.add_argument("--seconds", type=float, default=None, help="plot only the first seconds")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    cfg = R.read_json(args.run_dir / "config.json")["config"]
    if cfg.get("state") != "energy":
        raise ConfigError(f"the plot reads the 9-dim energy state; {args.run_dir} used {cfg.get('state')!r}")
    trial = longest_learnt_trial(args.run_dir) if args.trial is None else args.trial
    arrays = R.load_arrays(args.run_dir, trial)
    actual = np.asarray(arrays["next_states"])[:, ENERGY]
    predicted = np.asarray(arrays["predicted_mean"])[:, ENERGY]
    ds = np.asarray(arrays["info.phase"]) == 0
    dist = np.asarray(arrays["info.distance"], np.float64)
    t = (np.arange(len(actual)) + 1) * float(arrays["dt"])
    keep = t <= args.seconds if args.seconds else np.ones(len(t), bool)
    fig, axes = new_figure(5, width=8.0, height=2.0, wrap=1)
    series = [(actual[:, i], predicted[:, i], NAMES[i]) for i in range(4)]
    series.append((actual.sum(1), predicted.sum(1), "1ᵀE, total"))
    for ax, (a, p, name) in zip(axes, series):
        for k in np.flatnonzero(ds & keep):
            ax.axvspan(t[k] - float(arrays["dt"]), t[k], color="0.9", lw=0)
        ax.plot(t[keep], a[keep], color="C0", lw=1.2, label="actual (next state)")
        ax.plot(t[keep], p[keep], color="C1", lw=1.0, ls="--", label="model-predicted mean")
        ax.set_ylabel(f"{name} [J]", fontsize=8)
    axes[-1].axhline(gt.target_energy(), color="k", lw=0.8, ls=":", label="E* (Eq. 4.28)")
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time in the trial [s] (grey: double support)")
    err = np.sqrt(np.nanmean((predicted.sum(1) - actual.sum(1))[keep] ** 2))
    axes[0].set_title(
        f"Energy state of trial {trial} (walked {dist[-1]:.2f} m), actual vs one-step predicted; "
        f"1ᵀE RMSE {err:.2f} J",
        fontsize=9,
    )
    out = args.out or args.run_dir / "figures" / f"energy_exchange_trial_{trial:03d}.png"
    print(save_figure(fig, out))


if __name__ == "__main__":
    main()
