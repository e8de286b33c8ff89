"""Mixing-v0 speed and particle physics.

Target (issue 5): 900 particles at >= 1x real time on one core. The real-time factor (RTF)
is simulated time / time spent in ``env.step`` (10 physics substeps, per-substep force and
tip-speed maxima, ``obs``/``info``), under the random-exploration actions of a first
learning trial (uniform in [-0.2, 0.2] rad/s per step, so the stick also hits the wall).
It is reported both against wall time and against the process's CPU time: on a shared
machine the wall-time RTF is inflated by contention, the CPU-time one much less.

Baselines, measured in the same run: the same 900 particles on free joints (the previous
default), and on free joints with conservative solver settings (5 ms timestep, 100 CG
iterations), i.e. what one would pick without tuning.
Each row also reports the physics health over the run: the deepest particle penetration
into the bowl's wall and bottom, and the fastest particle.

Usage::

    python benchmarks/bench_mixing.py            # table
    python benchmarks/bench_mixing.py --json     # machine-readable
    python benchmarks/bench_mixing.py --sim-s 10 --counts 900 400 100

The process is pinned to one CPU where the OS allows it.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np
from rich.console import Console
from rich.table import Table

from _cpu import pin_one_core  # benchmarks/_cpu.py, next to this script
from trmbrl.tasks.mixing.env import MixingConfig, MixingEnv
from trmbrl.tasks.mixing.scene import BOTTOM_Z, particle_velocities

SPEED_TARGET = 1.0


def _health(env: MixingEnv) -> tuple[float, float, float]:
    p = env.particle_positions()
    if len(p) == 0:
        return 0.0, 0.0, 0.0
    rad = 0.5 * env.config.particle_diameter
    r = np.hypot(p[:, 0] - env.config.bowl_center[0], p[:, 1] - env.config.bowl_center[1])
    wall = float((r + rad - 0.5 * env.config.bowl_diameter).max())
    bottom = float((BOTTOM_Z - p[:, 2] + rad).max())
    speed = float(np.linalg.norm(particle_velocities(env.config, env.data.qvel), axis=1).max())
    return wall, bottom, speed


def measure(name: str, config: MixingConfig, sim_s: float) -> dict:
    """Settle (timed once), then run ``sim_s`` s of random exploration."""
    start = time.perf_counter()
    env = MixingEnv(config=config)
    env.reset(seed=0)
    settle_s = time.perf_counter() - start
    rng = np.random.default_rng(0)
    steps = int(round(sim_s / env.dt))
    wall_s = cpu_s = 0.0
    worst = [0.0, 0.0, 0.0]
    ncon = []
    for _ in range(steps):
        action = rng.uniform(-0.2, 0.2, 2)
        w0, c0 = time.perf_counter(), time.process_time()
        env.step(action)
        wall_s += time.perf_counter() - w0
        cpu_s += time.process_time() - c0
        worst = [max(a, b) for a, b in zip(worst, _health(env))]
        ncon.append(env.data.ncon)
    sim = steps * env.dt
    return {
        "case": name,
        "num_particles": config.num_particles,
        "timestep_s": config.timestep,
        "iterations": config.iterations,
        "settle_s": settle_s,
        "rtf_wall": sim / wall_s,
        "rtf_cpu": sim / cpu_s,
        "ms_per_control_step": 1e3 * wall_s / steps,
        "mean_contacts": float(np.mean(ncon)),
        "max_wall_penetration_m": worst[0],
        "max_bottom_penetration_m": worst[1],
        "max_particle_speed_mps": worst[2],
        "finite": bool(np.isfinite(env.data.qpos).all()),
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim-s", type=float, default=5.0, help="simulated seconds per case")
    ap.add_argument("--counts", type=int, nargs="+", default=[900, 400, 100])
    ap.add_argument("--no-baseline", action="store_true", help="skip the conservative baseline")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args(argv)
    pin = pin_one_core()
    rows = [
        measure(f"default, {n} particles", MixingConfig(num_particles=n), args.sim_s) for n in args.counts
    ]
    if not args.no_baseline:
        rows.append(
            measure(
                "baseline: free joints, 40 CG iterations, 900",
                MixingConfig(particle_dofs=6, iterations=40),
                args.sim_s,
            )
        )
        rows.append(
            measure(
                "baseline: free joints, 5 ms, 100 CG iterations, 900",
                MixingConfig(timestep=0.005, iterations=100, particle_dofs=6),
                args.sim_s,
            )
        )
    for r in rows:
        r["meets_target"] = r["rtf_cpu"] >= SPEED_TARGET if r["num_particles"] == 900 else None
    out = {
        "cpu": pin,
        "mujoco": mujoco.__version__,
        "speed_target_rtf": SPEED_TARGET,
        "sim_s": args.sim_s,
        "rows": rows,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return out
    t = Table(
        title=f"Mixing-v0 real-time factor ({pin}, {args.sim_s:g} s random exploration; "
        f"target >= {SPEED_TARGET:g}x at 900 particles)"
    )
    for col in (
        "case",
        "dt [ms]",
        "iters",
        "contacts",
        "settle [s]",
        "RTF wall",
        "RTF cpu",
        "ms / step",
        "wall pen. [mm]",
        "bottom pen. [mm]",
        "max v [m/s]",
        "target",
    ):
        t.add_column(col)
    for r in rows:
        target = {True: "met", False: "MISSED", None: "-"}[r["meets_target"]]
        t.add_row(
            r["case"],
            f"{1e3 * r['timestep_s']:g}",
            str(r["iterations"]),
            f"{r['mean_contacts']:.0f}",
            f"{r['settle_s']:.1f}",
            f"{r['rtf_wall']:.2f}x",
            f"{r['rtf_cpu']:.2f}x",
            f"{r['ms_per_control_step']:.0f}",
            f"{1e3 * r['max_wall_penetration_m']:.1f}",
            f"{1e3 * r['max_bottom_penetration_m']:.1f}",
            f"{r['max_particle_speed_mps']:.2f}",
            target,
        )
    Console().print(t)
    return out


if __name__ == "__main__":
    main()
