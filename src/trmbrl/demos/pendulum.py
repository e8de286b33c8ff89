"""Gymnasium's ``Pendulum-v1`` swing-up learnt from scratch, for ``make run`` (issue 17).

It runs the registered ``pendulum`` experiment once, with the experiment's default config
(30 random steps, then at most two 200-step episodes of ahead pMPC on the LGM-FF, box
control space) and one seed, then writes under ``out/pendulum_demo/``:

- ``run/``: the run directory (``trmbrl plot`` / ``trmbrl video`` read it);
- ``pendulum_demo.png``: Gymnasium's cost and |θ| per step against the interactions
  collected since the first reset, the 30 random ones included;
- ``pendulum.mp4`` and ``pendulum_frames.png``: the last episode rendered with the
  rendering-only MuJoCo model, up to 2 s after the pendulum settled (:data:`HOLD_STEPS`;
  the whole episode if it did not), without shadows (software GL renders a frame in
  ~0.1 s instead of ~0.3 s); skipped with a message if no GL backend starts;
- ``key_numbers.json``, also printed: whether the pendulum swung up and stayed upright
  (|θ| < 0.2 rad over the episode's last 50 steps) and from which interaction.

The default seed is :data:`SEED` (7). It was chosen from the 10-seed sweep of
``docs/results/gymnasium/pendulum/``: its first model-based episode starts hanging
(|θ₀| = 2.65 rad), so the demo shows a real swing-up, and the box space solved it there.
Two of the three seeds of that sweep that start hanging stayed stuck; single seeds can move
with the machine's floating-point results, so the demo prints the outcome it measured,
solved or not.

Usage: ``python -m trmbrl.demos.pendulum [--seed 7] [--out out/pendulum_demo]``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

#: The demo's seed (see the module docstring for why).
SEED = 7
#: Steps of the video after the pendulum settled (2 s at 0.05 s a step).
HOLD_STEPS = 40


def render(run_dir: Path, config, out_dir: Path) -> tuple[Path, Path]:
    """The last episode as ``pendulum.mp4`` and a strip of 6 of its frames; returns both."""
    from trmbrl.lab import results as R
    from trmbrl.lab.video import Camera, render_states_to_mp4
    from trmbrl.tasks.gymnasium.frames import video_strip
    from trmbrl.tasks.gymnasium.pendulum.experiments import mujoco_model

    trials = R.load_trials(run_dir)
    last = int(trials["trial"][-1])
    arrays = R.load_arrays(run_dir, last)
    end = len(arrays["qpos"])
    if trials["success"][-1]:
        end = min(end, int(trials["settle_at"][-1] - trials["interactions_before"][-1]) + HOLD_STEPS)
    model = mujoco_model(config)
    model.vis.quality.shadowsize = 0  # no shadow pass: 3x faster on a software renderer
    mp4 = render_states_to_mp4(
        model,
        arrays["qpos"][:end],
        arrays["qvel"][:end],
        path=out_dir / "pendulum.mp4",
        fps=1.0 / float(arrays["dt"]),
        width=480,
        height=360,
        camera=Camera(name="front"),
    )
    return mp4, video_strip(mp4, out_dir / "pendulum_frames.png")


def _interactions(trials: dict, steps: dict) -> np.ndarray:
    """Per recorded step: the interactions collected after it, from the first reset."""
    before = dict(zip(trials["trial"].tolist(), trials["interactions_before"].tolist(), strict=True))
    return np.array([before[int(k)] for k in steps["trial"]]) + np.asarray(steps["step"]) + 1


def plot(run_dir: Path, path: Path, title: str) -> Path:
    """Cost and |θ| per step against interactions, trials marked; returns the PNG's path."""
    from trmbrl.lab import results as R
    from trmbrl.lab.plots import new_figure, save_figure
    from trmbrl.tasks.gymnasium.pendulum.metrics import SUCCESS_ANGLE

    trials, steps = R.load_trials(run_dir), R.load_steps(run_dir)
    x = _interactions(trials, steps)
    fig, (ax_cost, ax_theta) = new_figure(2, width=5.2, height=3.6)
    for ax, y in ((ax_cost, steps["cost"]), (ax_theta, np.abs(steps["theta"]))):
        for k, start, explore in zip(trials["trial"], trials["interactions_before"], trials["exploration"]):
            sel = steps["trial"] == k
            label = "random (trial 0)" if explore else f"model-based episode {k}"
            ax.plot(x[sel], y[sel], lw=1.2, label=label)
            if start > 0:
                ax.axvline(start, color="0.5", lw=0.8, ls=":")
        ax.set_xlabel("interactions since the first reset [env steps of 0.05 s]")
    settle = trials["settle_at"][np.asarray(trials["success"], dtype=bool)]
    if len(settle):
        for ax in (ax_cost, ax_theta):
            ax.axvline(
                settle[0], color="tab:green", lw=1.2, ls="--", label=f"upright for good at {settle[0]:.0f}"
            )
    ax_theta.axhline(SUCCESS_ANGLE, color="k", lw=0.8, ls="--", label=f"success: |θ| < {SUCCESS_ANGLE} rad")
    ax_cost.set(ylabel="cost per step [-]", title="Gymnasium's cost θ² + 0.1 θ̇² + 0.001 u²")
    ax_theta.set(ylabel="|θ| from upright [rad]", title="angle", ylim=(0, math.pi * 1.05))
    ax_theta.legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    return save_figure(fig, path)


def run(out_dir: Path, seed: int = SEED, config=None, *, video: bool = True, quiet: bool = False) -> dict:
    """Learn the swing-up once and write the plot, video and key numbers under ``out_dir``.

    ``config`` defaults to the experiment's own :class:`PendulumConfig` (tests pass a tiny one).
    """
    from trmbrl.lab import commands, registry
    from trmbrl.lab import results as R
    from trmbrl.lab.video import RenderError
    from trmbrl.tasks.gymnasium.pendulum.experiments import PendulumConfig

    config = PendulumConfig() if config is None else config
    out_dir = Path(out_dir)
    started = time.perf_counter()
    run_dir = commands.run_one(
        registry.get("pendulum"), config, seed, out_dir / "run", overwrite=True, quiet=quiet
    )
    learning_s = time.perf_counter() - started
    summary = R.read_json(run_dir / R.META)["summary"]
    trials = R.load_trials(run_dir)
    solved = bool(summary["solved"])
    numbers = {
        "seed": seed,
        "space": config.space,
        "solved": solved,
        "interactions_to_success": float(summary["settle_at"]) if solved else None,
        "interactions_total": int(summary["interactions"]),
        "episodes": int(len(trials["trial"])),
        "theta0_first_model_based_episode_rad": _theta0(run_dir, trials),
        "final_abs_theta_rad": float(trials["final_abs_theta"][-1]),
    }
    outcome = (
        f"swung up and stayed upright from interaction {numbers['interactions_to_success']:.0f}"
        if solved
        else f"not solved within {numbers['interactions_total']} interactions"
    )
    numbers["outcome"] = outcome
    numbers["learning_wall_s"] = round(learning_s, 1)
    numbers["plot"] = str(
        plot(run_dir, out_dir / "pendulum_demo.png", f"Pendulum-v1 from scratch, seed {seed}: {outcome}")
    )
    if video:
        try:
            mp4, strip = render(run_dir, config, out_dir)
            numbers["video"], numbers["frames"] = str(mp4), str(strip)
        except RenderError as exc:  # no GL backend here: the numbers and plot still stand
            numbers["video"] = f"not rendered: {exc}"
    numbers["wall_s"] = round(time.perf_counter() - started, 1)
    R.atomic_write_json(out_dir / "key_numbers.json", numbers)
    print(f"Pendulum-v1 (seed {seed}, {config.space} space, learnt from scratch): {outcome}")
    print(json.dumps(numbers, indent=2))
    return numbers


def _theta0(run_dir: Path, trials: dict) -> float:
    """|θ| at the start of the first model-based episode [rad] (NaN if none ran)."""
    from trmbrl.lab import results as R
    from trmbrl.tasks.gymnasium.pendulum.state import PendulumState

    model_based = [int(k) for k, e in zip(trials["trial"], trials["exploration"]) if not e]
    if not model_based:
        return float("nan")
    states = R.load_arrays(run_dir, model_based[0])["states"]
    return float(abs(PendulumState.angle(states[:1])[0]))


def main(argv=None) -> dict:
    from trmbrl import compilation_cache

    compilation_cache.enable()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--out", type=Path, default=Path("out/pendulum_demo"))
    ap.add_argument("--no-video", action="store_true", help="skip the MuJoCo rendering")
    args = ap.parse_args(argv)
    return run(args.out, args.seed, video=not args.no_video)


if __name__ == "__main__":
    main()
