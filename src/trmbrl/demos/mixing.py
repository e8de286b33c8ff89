"""Short contact-safe MBRL demo on the mixing task (thesis §3.3.3), for ``make run``.

It runs the ``fig3_7`` experiment at a reduced size (3 trials, one seed) for the "fixed"
control space (contact-unsafe MBRL) and ours (uncertainty-aware,
ln α_s = ln α_t = 6), then writes next to the raw results:

- the standard ``trmbrl plot`` figures and ``report.md``;
- ``mixing_maps.png``: Fig. 3.8-style maps of the maximum stick force and tip speed per
  location over the bowl, with the bowl's rim and the reference circle;
- a video of the last trial of ours, particles included;
- ``key_numbers.json``, also printed: per setting, the last trial's tracking error, the
  mean top-5 % stick force over all trials and in trial 2, and mean K_s.

It keeps the thesis' 900 particles: the difference between the control spaces is in trial 2,
the first one driven by a model, and with 200 particles the pile is so shallow that the
model is already certain there (K_s ≈ 1, no difference to see). The numbers it prints are
in ``key_numbers.json``; the README quotes a measured run.

Usage: ``python -m trmbrl.demos.mixing [--particles 900] [--trials 3] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np

SETTINGS = ("fixed", "uncertainty")


def _maps(sweep_dir: Path, center, radius: float, reference_radius: float) -> Path:
    from trmbrl.lab import results as R
    from trmbrl.lab.plots import new_figure, save_figure
    from trmbrl.tasks.mixing.metrics import location_max_map

    fig, axes = new_figure(len(SETTINGS), width=4.2, height=3.6)
    fig2, axes2 = new_figure(len(SETTINGS), width=4.2, height=3.6)
    data = {}
    for setting in SETTINGS:
        steps = [R.load_steps(r) for r in R.find_runs(sweep_dir / "runs" / f"space={setting}")]
        xy = np.concatenate([np.column_stack([s["tip_0"], s["tip_1"]]) for s in steps])
        data[setting] = (
            xy,
            np.concatenate([s["stick_force"] for s in steps]),
            np.concatenate([s["tip_speed"] for s in steps]),
        )
    fmax = max(np.max(d[1]) for d in data.values()) or 1.0
    vmax = max(np.max(d[2]) for d in data.values()) or 1.0
    angle = np.linspace(0, 2 * np.pi, 200)
    for (ax, ax2), setting in zip(zip(axes, axes2), SETTINGS):
        xy, force, speed = data[setting]
        for a, values, top, label in (
            (ax, force, fmax, "max stick force [N]"),
            (ax2, speed, vmax, "max tip speed [m/s]"),
        ):
            grid, edges = location_max_map(xy, values, center, radius, bins=24)
            image = a.imshow(
                grid.T,
                origin="lower",
                extent=(edges[0], edges[-1]) * 2,
                vmin=0.0,
                vmax=top,
                cmap="magma",
                interpolation="nearest",
            )
            a.figure.colorbar(image, ax=a, label=label)
            a.plot(radius * np.cos(angle), radius * np.sin(angle), "k-", lw=1.5)
            a.plot(reference_radius * np.cos(angle), reference_radius * np.sin(angle), "k--", lw=1)
            a.set(title=setting, xlabel="x - bowl centre [m]", ylabel="y - bowl centre [m]", aspect="equal")
    save_figure(fig, sweep_dir / "mixing_force_map.png")
    return save_figure(fig2, sweep_dir / "mixing_speed_map.png")


def main(argv=None) -> dict:
    from trmbrl import compilation_cache

    compilation_cache.enable()
    from trmbrl.lab import commands, registry
    from trmbrl.lab import results as R
    from trmbrl.lab.stats import finite_mean
    from trmbrl.tasks.mixing.experiments import MixingRunConfig
    from trmbrl.tasks.mixing.scene import MixingConfig
    from trmbrl.tasks.mixing.task import MIXING_LOOP

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=int, default=900)
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("out/mixing_demo"))
    ap.add_argument(
        "--resume",
        action="store_true",
        help="keep finished runs of an earlier demo (default: start afresh, so "
        "the demo always shows the installed code)",
    )
    args = ap.parse_args(argv)
    exp = registry.get("fig3_7")
    loop = dataclasses.replace(MIXING_LOOP, trials=args.trials, fit_restarts=1)
    base = MixingRunConfig(loop=loop, num_particles=args.particles, record_qpos=True)
    sweep_dir = args.out.resolve()
    if not args.resume and R.is_sweep_dir(sweep_dir):
        shutil.rmtree(sweep_dir)  # only an earlier demo's sweep directory is removed
    commands.sweep(
        exp,
        base,
        seeds=1,
        seed_start=0,
        grid=(f"space={','.join(SETTINGS)}",),
        workers=args.workers,
        executor="local",
        address=None,
        out=sweep_dir,
        keep_failed=False,
        quiet=False,
    )
    written = commands.plot(sweep_dir, None)
    env_cfg = MixingConfig()
    _maps(sweep_dir, env_cfg.bowl_center, 0.5 * env_cfg.bowl_diameter, 0.05)
    ours = R.find_runs(sweep_dir / "runs" / "space=uncertainty")[0]
    video = commands.video(ours, None, None, None, 640, 480, "side")
    numbers = {}
    for setting in SETTINGS:
        trials = R.load_trials(R.find_runs(sweep_dir / "runs" / f"space={setting}")[0])
        numbers[setting] = {
            "last_tracking_error_m": float(trials["tracking_error"][-1]),
            "best_tracking_error_m": float(np.min(trials["tracking_error"])),
            "mean_force_top5_N": float(np.mean(trials["force_top5"])),
            # the first model-driven trial, where the control spaces differ most
            "trial2_force_top5_N": float(trials["force_top5"][1]) if args.trials > 1 else None,
            "max_force_N": float(np.max(trials["force_max"])),
            "mean_k_s": finite_mean(trials["k_s_mean"]),
            "particles_stayed_in_bowl": bool(np.all(trials["particles_in_bowl"])),
        }
    out = {
        "particles": args.particles,
        "trials": args.trials,
        "settings": numbers,
        "figures": [str(p) for p in written],
        "video": str(video),
    }
    R.atomic_write_json(sweep_dir / "key_numbers.json", out)
    print(json.dumps(numbers, indent=2))
    return out


if __name__ == "__main__":
    main()
