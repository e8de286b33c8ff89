"""Fig. 4.13's speed plot: one alternating-speed walk's CoM speed against distance.

Reads one trial of a ``fig4_13`` run with ``--speed alternating`` and draws the CoM speed
Ṗ_x at every step, the speed at each single support's apex (where v_p is defined,
Eq. 4.28) and the reference v_p the schedule set, switching at the first DS past each 5 m
mark (``trmbrl.tasks.biped.speed_figure``). It also writes, per reference speed, the
apexes' mean speed and RMS error against v_p.

Usage::

    python scripts/biped_speed_plot.py runs/fig4_13/runs/speed=alternating/seed_000

Writes ``<out>/speed_profile_trial_XXX.png`` and ``.json`` (default ``<run>/figures``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.tasks.biped import speed_figure
from trmbrl.tasks.biped.figures import longest_learnt_trial


def main(argv=None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--trial", type=int, default=None, help="default: the longest learnt walk")
    ap.add_argument("--out", type=Path, default=None, help="default: RUN_DIR/figures")
    args = ap.parse_args(argv)
    cfg = R.read_json(args.run_dir / R.CONFIG)["config"]
    if cfg.get("speed") != "alternating":
        raise ConfigError(
            f"the plot reads an alternating-speed run; {args.run_dir} has speed={cfg.get('speed')!r}"
        )
    trial = longest_learnt_trial(args.run_dir) if args.trial is None else args.trial
    arrays = R.load_arrays(args.run_dir, trial)
    out = args.out or args.run_dir / "figures"
    name = f"speed_profile_{R.trial_name(trial)}"
    title = f"{args.run_dir.name}, trial {trial}: {float(np.asarray(arrays['info.distance'])[-1]):.1f} m"
    path = speed_figure.speed_profile(arrays, out / f"{name}.png", title)
    summary = {"run": str(args.run_dir), "trial": trial, **speed_figure.tracking(arrays)}
    R.atomic_write_json(out / f"{name}.json", summary)
    print(f"{path}")
    return path


if __name__ == "__main__":
    main()
