"""The "No pMPC" baseline on trmbrl/SpringBiped-v0: a video and an energy-exchange plot.

Applies the theoretical velocities of thesis Eq. 4.33-4.36 directly (no planning), as in
Fig. 4.9's "No pMPC" instance, and plots the energy state E = [E_g, E_R, sign(Ṗ_T)E_T, E_S]
over the trial with the DS/SS phases shaded, in the style of Fig. 4.8.

Usage::

    python examples/biped_scripted.py                  # out/biped_scripted.mp4, out/biped_energy.png
    python examples/biped_scripted.py --terrain uneven --max-height 0.015 --seed 3
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

from trmbrl.lab import video  # noqa: I001  (picks a headless GL backend first)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trmbrl.tasks.biped import SpringBipedEnv  # noqa: E402
from trmbrl.tasks.biped.gait import target_energy  # noqa: E402
from trmbrl.tasks.biped.scripted import ScriptedConfig, run_episode  # noqa: E402


def plot_energy(infos: list[dict], e_star: float, path: Path) -> Path:
    """Energy-exchange plot (Fig. 4.8 style): E entries and 1ᵀE against E*, phases shaded."""
    t = np.array([i["time"] for i in infos])
    e = np.array([i["energy"] for i in infos])
    phase = np.array([i["phase"] for i in infos])
    fig, (ax0, ax1) = plt.subplots(
        2, 1, figsize=(8, 5.5), sharex=True, gridspec_kw={"height_ratios": [1, 1.3]}
    )
    ax0.plot(t, e.sum(axis=1), color="k", label=r"$\mathbf{1}^\top\mathbf{E}$")
    ax0.plot(t, e[:, 0], color="tab:green", label=r"$E_g$")
    ax0.axhline(e_star, color="k", ls="--", lw=1, label=rf"$E^*$ = {e_star:.3f} J")
    ax1.plot(t, e[:, 1], color="tab:blue", label=r"$E_R$")
    ax1.plot(t, e[:, 2], color="tab:orange", label=r"sign$(\dot P_T)\,E_T$")
    ax1.plot(t, e[:, 3], color="tab:purple", label=r"$E_S$")
    ax1.axhline(0.0, color="0.6", lw=0.8)
    for ax in (ax0, ax1):
        start = 0
        for k in range(1, len(t) + 1):  # shade single-support stretches
            if k == len(t) or phase[k] != phase[start]:
                if phase[start] == 1:
                    ax.axvspan(t[start], t[min(k, len(t) - 1)], color="0.9", lw=0)
                start = k
        ax.legend(loc="upper right", fontsize=8, ncol=2)
        ax.set_ylabel("energy [J]")
    ax1.set_xlabel("time [s]   (grey: single support, white: double support)")
    end = infos[-1]
    ax0.set_title(
        f"No pMPC on SpringBiped-v0: {end['steps']} steps, {end['distance']:.2f} m, "
        f"ended by {end['termination'] or 'time limit'} at {end['time']:.2f} s"
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--terrain", choices=["flat", "uneven"], default="flat")
    ap.add_argument("--max-height", type=float, default=0.010, help="uneven terrain [m]")
    ap.add_argument("--max-steps", type=int, default=800, help="control steps (40 Hz)")
    ap.add_argument("--tail-s", type=float, default=0.75, help="video time after the end [s]")
    ap.add_argument("--fps", type=float, default=20.0, help="video fps (40 = real time)")
    args = ap.parse_args(argv)
    env = SpringBipedEnv(
        render_mode="rgb_array",
        terrain_seed=args.seed,
        terrain={"kind": args.terrain, "max_height": args.max_height},
    )
    frames = []
    infos = run_episode(
        env,
        ScriptedConfig(),
        seed=args.seed,
        max_steps=args.max_steps,
        record=lambda e: frames.append(e.render()),
    )
    for _ in range(int(args.tail_s / env.config.control_dt)):  # show how it ends
        env.step(np.zeros(4))
        frames.append(env.render())
    env.close()
    mp4 = video.write_mp4(np.stack(frames), args.out / "biped_scripted.mp4", fps=args.fps)
    png = plot_energy(infos, target_energy(), args.out / "biped_energy.png")
    end = infos[-1]
    print(
        f"{len(frames)} frames -> {mp4}\nenergy plot -> {png}\n"
        f"steps={end['steps']} distance={end['distance']:.3f} m time={end['time']:.2f} s "
        f"termination={end['termination']}"
    )


if __name__ == "__main__":
    main()
