"""Scooping-v0 speed and particle physics.

Target (issue 14): >= 3x real time on one core with the default particles. The real-time
factor (RTF) is simulated time / time spent in ``env.step`` (20 physics substeps, the
per-substep wrist-force maximum, ``obs``/``info`` with the particle counts), for two
65-step trials per case:

- **replay:** the true-model replay of the reference (it digs through the pile, carries
  particles and pours them), which also gives the particles transferred and scattered;
- **random:** a first learning trial's exploration, u uniform in [-0.2, 0.2] rad/s per step,
  which drives the spoon into walls, pile and table.

RTF is reported against wall time and against the process's CPU time: on a shared
machine the wall-time RTF is lowered by contention, the CPU-time one much less (the
load average at the start is printed). Baselines in the same run: the same particles
with conservative solver settings (5 ms, 100 CG iterations), and the variants we did not
choose (slide joints, frictionless particles, smaller and more particles).

Usage::

    python benchmarks/bench_scooping.py            # table
    python benchmarks/bench_scooping.py --json     # machine-readable

The process is pinned to one CPU where the OS allows it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

import mujoco
import numpy as np
from rich.console import Console
from rich.table import Table

from _cpu import pin_one_core  # benchmarks/_cpu.py, next to this script
from trmbrl.tasks.scooping.env import ScoopingEnv
from trmbrl.tasks.scooping.model import ScoopingConfig
from trmbrl.tasks.scooping.replay import ReplayController

SPEED_TARGET = 3.0

CASES = (
    ("default", ScoopingConfig()),
    ("baseline: 5 ms, 100 CG iterations", ScoopingConfig(timestep=0.005, iterations=100)),
    ("slide joints (no rotation)", ScoopingConfig(particle_dofs=3)),
    ("frictionless particle-particle", ScoopingConfig(particle_condim=1)),
    ("400 x 10 mm particles", ScoopingConfig(num_particles=400, particle_diameter=0.01)),
)


def _trial(env: ScoopingEnv, policy) -> dict:
    obs, info = env.reset(seed=0, options={"reset_particles": True})
    start_target = info["particles_target"]
    wall_s = cpu_s = 0.0
    ncon, vmax = [], 0.0
    for k in range(env.max_steps):
        u = policy(obs, k)
        w0, c0 = time.perf_counter(), time.process_time()
        obs, _, _, _, info = env.step(u)
        wall_s += time.perf_counter() - w0
        cpu_s += time.process_time() - c0
        ncon.append(env.data.ncon)
        vmax = max(vmax, float(np.abs(env.data.qvel[4:]).max(initial=0.0)))
    sim = env.max_steps * env.dt
    return {
        "rtf_wall": sim / wall_s,
        "rtf_cpu": sim / cpu_s,
        "contacts": float(np.mean(ncon)),
        "transferred": info["particles_target"] - start_target,
        "scattered": info["particles_outside"],
        "max_particle_dof_speed": vmax,
        "finite": bool(np.isfinite(env.data.qpos).all()),
    }


def measure(name: str, config: ScoopingConfig) -> dict:
    tic = time.perf_counter()
    env = ScoopingEnv(config=config)
    env.reset(seed=0)
    settle_s = time.perf_counter() - tic
    replay = ReplayController(env.reference)
    rng = np.random.default_rng(0)
    rep = _trial(env, replay.act)
    rnd = _trial(env, lambda obs, k: rng.uniform(-0.2, 0.2, 4))
    return {"case": name, **dataclasses.asdict(config), "settle_s": settle_s, "replay": rep, "random": rnd}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--only-default", action="store_true", help="measure the default only")
    args = ap.parse_args(argv)
    pin = pin_one_core()
    load = os.getloadavg()[0]
    cases = CASES[:1] if args.only_default else CASES
    rows = [measure(name, cfg) for name, cfg in cases]
    base = rows[0]
    for r in rows:
        r["speedup_vs_default_cpu"] = r["replay"]["rtf_cpu"] / base["replay"]["rtf_cpu"]
    slowest = min(rows[0]["replay"]["rtf_cpu"], rows[0]["random"]["rtf_cpu"])
    rows[0]["meets_target"] = slowest >= SPEED_TARGET
    out = {
        "cpu": pin,
        "load_average_1min": load,
        "cores": os.cpu_count(),
        "mujoco": mujoco.__version__,
        "speed_target_rtf": SPEED_TARGET,
        "rows": rows,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return out
    t = Table(
        title=f"Scooping-v0 real-time factor ({pin}; load average {load:.1f} on "
        f"{os.cpu_count()} cores; 65-step trials; target >= {SPEED_TARGET:g}x "
        f"for the default)"
    )
    for col in (
        "case",
        "particles",
        "d [mm]",
        "dofs",
        "condim",
        "dt [ms]",
        "iters",
        "contacts (replay)",
        "replay RTF wall",
        "replay RTF cpu",
        "random RTF wall",
        "random RTF cpu",
        "cpu ratio",
        "transferred",
        "scattered",
        "finite",
    ):
        t.add_column(col)
    for r in rows:
        rp, rn = r["replay"], r["random"]
        t.add_row(
            r["case"],
            str(r["num_particles"]),
            f"{1e3 * r['particle_diameter']:g}",
            str(r["particle_dofs"]),
            str(r["particle_condim"]),
            f"{1e3 * r['timestep']:g}",
            str(r["iterations"]),
            f"{rp['contacts']:.0f}",
            f"{rp['rtf_wall']:.2f}x",
            f"{rp['rtf_cpu']:.2f}x",
            f"{rn['rtf_wall']:.2f}x",
            f"{rn['rtf_cpu']:.2f}x",
            f"{r['speedup_vs_default_cpu']:.2f}",
            str(rp["transferred"]),
            str(rp["scattered"]),
            str(rp["finite"] and rn["finite"]),
        )
    Console(width=200).print(t)
    verdict = "met" if rows[0]["meets_target"] else "MISSED"
    print(
        f"default: {verdict} (min CPU-time RTF of replay and random = "
        f"{min(rows[0]['replay']['rtf_cpu'], rows[0]['random']['rtf_cpu']):.2f}x)"
    )
    return out


if __name__ == "__main__":
    main()
