"""A short model demo: learn a pendulum from random samples and propagate a belief.

It fits an LGM-FF (thesis §2.1) to 400 random transitions of a torque-driven damped
pendulum, then propagates an uncertain initial state through 40 steps with exact moment
matching (Eq. 2.14) and compares the predicted mean ± 2σ with Monte Carlo trajectories of
the *true* pendulum. Writes ``out/model_demo.png`` and prints the key numbers.

    python -m trmbrl.demos.model [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from rich.console import Console
from rich.table import Table

from trmbrl.models import LGMFF, rollout

DT = 0.05


def pendulum_step(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """One 50 ms Euler step of θ̈ = -9.81 sin θ - 0.3 θ̇ + u; x (..., 2), u (..., 1)."""
    theta, omega = x[..., 0], x[..., 1]
    omega_next = omega + DT * (-9.81 * np.sin(theta) - 0.3 * omega + u[..., 0])
    return np.stack([theta + DT * omega_next, omega_next], axis=-1)


def run(out_dir: Path, seed: int = 0, console: Console | None = None) -> dict:
    console = console or Console()
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-np.pi, np.pi, 400), rng.uniform(-6, 6, 400), rng.uniform(-3, 3, 400)])
    Y = pendulum_step(X[:, :2], X[:, 2:]) + 0.002 * rng.normal(size=(400, 2))
    with console.status("fitting the LGM-FF (M = 65, float64 evidence maximisation)..."):
        t0 = time.perf_counter()
        model = LGMFF.fit(X, Y, num_frequencies=32, key=jax.random.key(seed))
        fit_s = time.perf_counter() - t0
    horizon = 40
    controls = np.full((horizon, 1), 1.0) * np.sin(np.arange(horizon) * 0.2)[:, None]
    mean0, std0 = np.array([0.8, 0.0]), np.array([0.05, 0.1])
    means, variances = rollout(model, jnp.asarray(mean0), jnp.asarray(std0**2), jnp.asarray(controls))
    means, variances = np.asarray(means), np.asarray(variances)
    samples = mean0 + std0 * rng.standard_normal((2000, 2))
    traj = []
    for u in controls:
        samples = pendulum_step(samples, np.broadcast_to(u, (len(samples), 1)))
        traj.append(samples)
    traj = np.array(traj)  # (H, S, 2)
    mc_mean, mc_std = traj.mean(1), traj.std(1)
    test = np.column_stack(
        [rng.uniform(-np.pi, np.pi, 500), rng.uniform(-6, 6, 500), rng.uniform(-3, 3, 500)]
    )
    rmse = np.sqrt(
        np.mean((np.asarray(model.predict(test)[0]) - pendulum_step(test[:, :2], test[:, 2:])) ** 2, axis=0)
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    png = out_dir / "model_demo.png"
    _plot(png, means, variances, traj, mean0, std0)
    stats = {
        "fit_s": fit_s,
        "rmse_theta": float(rmse[0]),
        "rmse_omega": float(rmse[1]),
        "final_mean_error_theta": float(abs(means[-1, 0] - mc_mean[-1, 0])),
        "final_std_theta_pred": float(np.sqrt(variances[-1, 0])),
        "final_std_theta_mc": float(mc_std[-1, 0]),
        "plot": str(png),
    }
    table = Table(title="LGM-FF model demo (pendulum, 400 samples)")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for k, v in stats.items():
        table.add_row(k, f"{v:.4g}" if isinstance(v, float) else v)
    console.print(table)
    return stats


def _plot(path: Path, means, variances, traj, mean0, std0) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = DT * np.arange(len(means) + 1)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    for j, (ax, label) in enumerate(zip(axes, ["θ [rad]", "θ̇ [rad/s]"])):
        ax.plot(t[1:], traj[:, :60, j], color="0.6", lw=0.5, alpha=0.5)
        m = np.concatenate([[mean0[j]], means[:, j]])
        s = np.concatenate([[std0[j]], np.sqrt(variances[:, j])])
        ax.fill_between(t, m - 2 * s, m + 2 * s, color="tab:blue", alpha=0.25, label="moment matching ±2σ")
        ax.plot(t, m, color="tab:blue", lw=2, label="moment matching mean")
        ax.plot(t[1:], traj[:, :, j].mean(1), "k--", lw=1.5, label="true system, MC mean")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle("Belief propagated through the learnt LGM-FF vs. 2000 true trajectories")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    from trmbrl import compilation_cache

    compilation_cache.enable()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out"), help="output directory")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    run(args.out, args.seed)


if __name__ == "__main__":
    main()
