"""What ``LGMFF.update`` costs in model quality against a full refit (issue 12, item 5).

A biped run refits each phase's model after every trial (``tasks.biped.task.Refitter``): a
full evidence refit, warm-started, once the phase's data has grown by ``--growth`` (50 %)
since the last full fit, and an exact ``LGMFF.update`` (hyperparameters and input/output
normalisation kept) otherwise. This script replays that schedule on a finished run's
recorded trials. At the stalest points (the trial just before a full refit is due) it also
fits a full model on the same data, warm-started as the Refitter would. Both models are then
scored on the next ``--horizon`` trials of that phase, the data they will be planning on:

* SMSE: mean over state entries of MSE / variance of the held-out targets;
* NLPD: mean negative log predictive density per entry (σ²_n included);
* for the 9-dim energy state, the RMSE of 1ᵀE (the DS loss reads it, Eq. 4.30).

Writes ``<out>/refit_quality.json`` atomically and prints a table::

    python scripts/biped_refit_quality.py runs/biped_ours_s0_120 --out docs/results/biped/refit_quality
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import jax
import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.lab import results as R
from trmbrl.models import LGMFF, FitOptions
from trmbrl.tasks.biped.task import BIPED_LOOP, make_biped

ENERGY_ENTRIES = slice(5, 9)  # E of the 9-dim energy state, Eq. 4.25


def phase_data(run_dir: Path, labels: list[str], widths: dict[str, int]) -> list[dict[str, tuple]]:
    """Per trial: phase -> (X, Y) with X = [x_t, u_t] (the phase's own control width)."""
    out = []
    for f in sorted((run_dir / "arrays").glob("trial_*.npz")):
        a = np.load(f)
        trial = {}
        for i, label in enumerate(labels):
            m = a["phases"] == i
            u = a["controls"][m][:, : widths[label]]
            trial[label] = (np.concatenate([a["states"][m], u], axis=1), a["next_states"][m])
        out.append(trial)
    return out


def scores(model: LGMFF, X: np.ndarray, Y: np.ndarray, state: str) -> dict:
    mean, var = (np.asarray(v, dtype=np.float64) for v in model.predict(X, include_noise=True))
    err = Y - mean
    out = {
        "smse": float(np.mean(np.mean(err**2, axis=0) / np.maximum(Y.var(axis=0), 1e-12))),
        "nlpd": float(np.mean(0.5 * np.log(2 * np.pi * var) + 0.5 * err**2 / var)),
    }
    if state == "energy":
        out["sum_e_rmse_j"] = float(np.sqrt(np.mean(err[:, ENERGY_ENTRIES].sum(axis=1) ** 2)))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--growth", type=float, default=0.5, help="full refit once the data grew by this")
    ap.add_argument("--horizon", type=int, default=10, help="held-out trials after a checkpoint")
    ap.add_argument("--checkpoints", type=int, default=4, help="stalest points per phase")
    ap.add_argument("--min-samples", type=int, default=100, help="skip checkpoints with fewer")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    con = Console(width=160)
    cfg = R.read_json(args.run_dir / "config.json")["config"]
    task = make_biped(state=cfg["state"], space=cfg["space"])
    labels = list(task.labels)
    widths = {k: task.phases[k].control_dim for k in labels}
    trials = phase_data(args.run_dir, labels, widths)
    opts = FitOptions(restarts=BIPED_LOOP.fit_restarts)
    n_freq = BIPED_LOOP.num_frequencies
    rows = []
    for label in labels:
        sizes = np.cumsum([len(t[label][0]) for t in trials])
        # replay the Refitter: which trials end with a full fit
        full_at, n_full = [], 0
        for i, n in enumerate(sizes):
            if n and (n_full == 0 or n >= (1 + args.growth) * n_full):
                full_at.append(i)
                n_full = n
        stale = [i - 1 for i in full_at[1:] if sizes[i - 1] >= args.min_samples]
        stale = [i for i in stale if i + 1 < len(trials)][-args.checkpoints :]
        con.print(f"{label}: full fits after trials {full_at}; checkpoints {stale}")
        model, last_full, seen = None, None, 0
        for i in range(len(trials)):
            X = np.concatenate([t[label][0] for t in trials[: i + 1]])
            Y = np.concatenate([t[label][1] for t in trials[: i + 1]])
            if not len(X):
                continue
            if i in full_at:
                tic = time.perf_counter()
                model = LGMFF.fit(
                    X, Y, num_frequencies=n_freq, key=jax.random.key(i), options=opts, init=model
                )
                last_full = model
            elif len(X) > seen:
                tic = time.perf_counter()
                model = model.update(X[seen:], Y[seen:])
                update_s = time.perf_counter() - tic
            seen = len(X)
            if i not in stale:
                continue
            future = [t[label] for t in trials[i + 1 : i + 1 + args.horizon]]
            Xt = np.concatenate([f[0] for f in future])
            Yt = np.concatenate([f[1] for f in future])
            tic = time.perf_counter()
            refit = LGMFF.fit(
                X, Y, num_frequencies=n_freq, key=jax.random.key(i), options=opts, init=last_full
            )
            refit_s = time.perf_counter() - tic
            row = {
                "phase": label,
                "after_trial": i,
                "samples": int(len(X)),
                "samples_at_last_full_fit": int(sizes[max(j for j in full_at if j <= i)]),
                "held_out_samples": int(len(Xt)),
                "updated": scores(model, Xt, Yt, cfg["state"]),
                "refit": scores(refit, Xt, Yt, cfg["state"]),
                "update_s": update_s,
                "refit_s": refit_s,
            }
            rows.append(row)
            con.print(row)
            if args.out is not None:
                R.atomic_write_json(args.out / "refit_quality.json", {"run": str(args.run_dir), "rows": rows})
    table = Table(title=f"update vs full refit, {args.run_dir} (held out: the next {args.horizon} trials)")
    for c in (
        "phase",
        "after trial",
        "N (at last full fit)",
        "held out",
        "SMSE upd / refit",
        "NLPD upd / refit",
        "1ᵀE RMSE upd / refit [J]",
        "update / refit [s]",
    ):
        table.add_column(escape(c))
    for r in rows:
        u, f = r["updated"], r["refit"]
        e = f"{u['sum_e_rmse_j']:.2f} / {f['sum_e_rmse_j']:.2f}" if "sum_e_rmse_j" in u else "–"
        table.add_row(
            r["phase"],
            str(r["after_trial"]),
            f"{r['samples']} ({r['samples_at_last_full_fit']})",
            str(r["held_out_samples"]),
            f"{u['smse']:.3f} / {f['smse']:.3f}",
            f"{u['nlpd']:.2f} / {f['nlpd']:.2f}",
            e,
            f"{r['update_s']:.2f} / {r['refit_s']:.0f}",
        )
    con.print(table)


if __name__ == "__main__":
    main()
