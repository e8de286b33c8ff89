"""Where in its control space does the learnt biped planner act? (issue 12, diagnosis)

For each planned step of a learning run the trial arrays hold the chosen control u and the
bounds [lo, hi] of its space at the observation: for ours u*(s) ± δ (Eq. 4.37-4.38), so the
normalised offset (u - mid) / half-width is 0 where pMPC agrees with No pMPC's u* and ±1
at the space's edges. Per run and trial this prints the mean offset of the DS kick φ̇_sup
(> 0: softer than u*, as u* < 0 kicks), the mean |offset| of each control, the share of DS
steps at an edge (|offset| > 0.95), the distance and the one-step 1ᵀE error, then the same
averaged over the trials started after ``--after`` s of samples, split by success.

Usage::

    python scripts/biped_control_use.py runs/fig4_9_walk/runs/space=energy/seed_000 --after 60

Writes ``<out>/control_use.json`` (atomically) when ``--out`` is given.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.lab import results as R

EDGE = 0.95


def trial_use(arrays) -> dict:
    """Offsets of one trial's controls within their space (module docstring)."""
    u, lo, hi, phase = arrays["controls"], arrays["lo"], arrays["hi"], arrays["phases"]
    half = 0.5 * (hi - lo)
    off = np.where(half > 1e-9, (u - 0.5 * (lo + hi)) / np.maximum(half, 1e-9), 0.0)
    ds, ss = phase == 0, phase == 1
    return {
        "ds_offset": float(off[ds, 0].mean()) if ds.any() else float("nan"),
        "ds_abs": float(np.abs(off[ds, 0]).mean()) if ds.any() else float("nan"),
        "ds_edge": float((np.abs(off[ds, 0]) > EDGE).mean()) if ds.any() else float("nan"),
        "ss_phi_abs": float(np.abs(off[ss, 0]).mean()) if ss.any() else float("nan"),
        "ss_psi_abs": float(np.abs(off[ss, 1]).mean()) if ss.any() else float("nan"),
    }


def run_use(run_dir: Path) -> list[dict]:
    """One row per planned (non-exploration) trial of a run."""
    trials = R.load_trials(run_dir)
    rows = []
    for i, tid in enumerate(trials.get("trial", [])):
        path = run_dir / "arrays" / f"trial_{int(tid):03d}.npz"
        if not path.exists():
            continue
        with np.load(path) as a:
            if bool(a["exploration"]):
                continue
            use = trial_use(a)
        rows.append(
            {
                "trial": int(tid) + 1,
                "start_s": float(trials["sample_time_start"][i]),
                "distance": float(trials["distance"][i]),
                "success": bool(trials["success"][i]),
                "energy_err_1step": float(trials["energy_err_1step"][i]),
                **use,
            }
        )
    return rows


KEYS = ("ds_offset", "ds_abs", "ds_edge", "ss_phi_abs", "ss_psi_abs", "energy_err_1step")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories (with arrays/)")
    ap.add_argument("--after", type=float, default=60.0, help="summary over trials started after this [s]")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    con = Console(width=160)
    result = {}
    for run in args.runs:
        rows = run_use(run)
        result[str(run)] = rows
        table = Table(title=f"{run}: control offsets within u* ± δ (0 = u*, ±1 = edge)")
        for col in (
            "trial",
            "start [s]",
            "distance [m]",
            "DS offset",
            "|DS|",
            "DS at edge",
            "|SS φ̇|",
            "|SS ψ̇|",
            "1ᵀE err [J]",
        ):
            table.add_column(escape(col))
        for r in rows:
            table.add_row(
                str(r["trial"]),
                f"{r['start_s']:.0f}",
                f"{r['distance']:.2f}",
                *(f"{r[k]:.2f}" for k in KEYS),
            )
        con.print(table)
        late = [r for r in rows if r["start_s"] >= args.after]
        for name, sel in (
            ("walked 20 m", [r for r in late if r["success"]]),
            ("fell", [r for r in late if not r["success"]]),
        ):
            if sel:
                means = {k: float(np.nanmean([r[k] for r in sel])) for k in KEYS}
                con.print(
                    f"  after {args.after:g} s, {name} (n = {len(sel)}): "
                    + ", ".join(f"{k} {v:.2f}" for k, v in means.items())
                )
    if args.out is not None:
        R.atomic_write_json(args.out / "control_use.json", result)


if __name__ == "__main__":
    main()
