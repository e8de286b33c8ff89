"""Median ‖Σ_p‖₂, K_s and fitted σ²_n per trial over a mixing sweep's seeds (issue 15's diagnostics).

‖Σ_p‖₂ is the largest one-step predicted variance of the Eq. 3.8 position entries (sin/cos of
both joints; the belief is diagonal), median over a trial's steps, from each run's saved
``predicted_var``; K_s the median over the trial's steps; σ²_n the largest fitted noise of
those outputs (raw units) in the model that planned the trial (``models/trial_XXX.npz``,
fitted after the trial before). Each column is then
the median over the setting's seeds, with the 10th-90th percentile range.

    python scripts/mixing_variance_by_trial.py runs/bowl_fig3_6 --setting "ln_alpha_s=6.0,ln_alpha_t=6.0"
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from trmbrl.errors import ConfigError

POSITIONS = slice(0, 4)  # sin θ1, cos θ1, sin θ2, cos θ2 (Eq. 3.8)


def per_run(run: Path) -> dict[int, tuple[float, float, float]]:
    """trial -> (median ‖Σ_p‖₂, median K_s, σ²_n of the model planning it) for trials >= 1."""
    out = {}
    for f in sorted((run / "arrays").glob("trial_*.npz")):
        trial = int(f.stem.split("_")[1])
        model = run / "models" / f"trial_{trial:03d}.npz"
        if not model.exists():  # trial 1 (index 0) explores without a model
            continue
        with np.load(f) as a, np.load(model) as m:
            sigma_p = float(np.median(a["predicted_var"][:, POSITIONS].max(axis=1)))
            noise = float(m["predictive.noise_var"][POSITIONS].max())
            out[trial] = (sigma_p, float(np.median(a["k_s"])), noise)
    return out


def _spread(v: np.ndarray) -> str:
    return f"{np.median(v):.1e} ({np.percentile(v, 10):.1e}-{np.percentile(v, 90):.1e})"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--setting", default="ln_alpha_s=6.0,ln_alpha_t=6.0", help="setting directory name")
    args = ap.parse_args(argv)
    runs = sorted((args.sweep / "runs" / args.setting).glob("seed_*"))
    if not runs:
        raise ConfigError(f"no runs under {args.sweep / 'runs' / args.setting}")
    rows = [per_run(r) for r in runs]
    trials = sorted({t for r in rows for t in r})
    print(f"{args.setting}: {len(runs)} seeds")
    print("| trial | seeds | median ‖Σ_p‖₂ (p10-p90) | median K_s | σ²_n, positions (p10-p90) |")
    print("|---|---|---|---|---|")
    for t in trials:
        v = np.array([r[t] for r in rows if t in r])
        sp, ks, sn = v[:, 0], v[:, 1], v[:, 2]
        print(f"| {t + 1} | {len(v)} | {_spread(sp)} | {np.median(ks):.4f} | {_spread(sn)} |")


if __name__ == "__main__":
    main()
