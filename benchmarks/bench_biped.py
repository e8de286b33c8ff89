"""SpringBiped-v0 speed and contact physics.

Targets (issue 6):

* **Speed**: ≥ 20x real time on one core at 40 Hz control with physics substeps. The
  real-time factor (RTF) is simulated time / wall time for ``env.step`` (physics, the
  per-substep force averaging, and building ``obs``/``info``), measured next to a bare
  baseline in the same run: ``mj_step`` alone for the same number of substeps.
* **Physics**: stable drops from 5 cm with no penetration > 2 mm on flat ground.

Usage::

    python benchmarks/bench_biped.py            # table
    python benchmarks/bench_biped.py --json     # machine-readable
    python benchmarks/bench_biped.py --sim-s 10 --repeats 5

The process is pinned to one CPU where the OS allows it. Numbers on a shared machine are
inflated by contention; the median of ``--repeats`` runs is reported.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import mujoco
import numpy as np
from rich.console import Console
from rich.table import Table

from _cpu import pin_one_core  # benchmarks/_cpu.py, next to this script
from trmbrl.tasks.biped import SpringBipedEnv
from trmbrl.tasks.biped.scripted import scripted_action

SPEED_TARGET = 20.0
PENETRATION_TARGET = 0.002


def _rtf_bare(env: SpringBipedEnv, sim_s: float) -> float:
    env.reset(seed=0)
    m, d = env.model, env.data
    n = int(round(sim_s / m.opt.timestep))
    start = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    return n * m.opt.timestep / (time.perf_counter() - start)


def _rtf_env(env: SpringBipedEnv, sim_s: float, controller: str) -> float:
    """RTF of env.step; resets (untimed) when an episode ends."""
    _, info = env.reset(seed=0)
    steps = int(round(sim_s / env.config.control_dt))
    wall = 0.0
    zero = np.zeros(4)
    for _ in range(steps):
        start = time.perf_counter()
        action = scripted_action(info)[0] if controller == "scripted" else zero
        _, _, term, trunc, info = env.step(action)
        wall += time.perf_counter() - start
        if term or trunc:
            _, info = env.reset(seed=0)
    return steps * env.config.control_dt / wall


def _drop(env: SpringBipedEnv, height: float, x: float, sim_s: float = 1.0) -> dict:
    """Drop the stance pose from ``height`` above the highest ground under its feet at ``x``."""
    env.reset(seed=0)
    m, d = env.model, env.data
    q = env.standing_qpos()
    feet = [d.site_xpos[s][0] for s in env._foot_site]
    q[env._qadr["root_x"]] = x
    ground = max(float(env.ground_height(x + f)) for f in feet)
    q[env._qadr["root_z"]] += height + ground
    d.qpos[:], d.qvel[:] = q, 0.0
    mujoco.mj_forward(m, d)
    deepest = 0.0
    for _ in range(int(sim_s / m.opt.timestep)):
        mujoco.mj_step(m, d)
        if d.ncon:
            deepest = max(deepest, float(-d.contact.dist[: d.ncon].min()))
    stable = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0 and bool(np.isfinite(d.qpos).all())
    return {
        "max_penetration_m": deepest,
        "stable": stable,
        "final_hip_z_m": float(d.qpos[env._qadr["root_z"]]) - ground,
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim-s", type=float, default=20.0, help="simulated seconds per measurement")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print JSON instead of tables")
    args = ap.parse_args(argv)
    pin = pin_one_core()
    cases = {
        "flat, tendon linkage": {},
        "uneven 0-15 mm, tendon": {"terrain": {"kind": "uneven", "max_height": 0.015}},
        "flat, equality linkage": {"model": {"linkage": "equality"}},
    }
    speed = []
    for name, kw in cases.items():
        env = SpringBipedEnv(**kw)
        row = {"case": name, "timestep_s": env.model.opt.timestep, "substeps": env.config.substeps}
        row["bare_mj_step_rtf"] = statistics.median(_rtf_bare(env, args.sim_s) for _ in range(args.repeats))
        for ctrl in ("zero", "scripted"):
            row[f"env_rtf_{ctrl}"] = statistics.median(
                _rtf_env(env, args.sim_s, ctrl) for _ in range(args.repeats)
            )
        row["env_us_per_control_step"] = 1e6 * env.config.control_dt / row["env_rtf_zero"]
        row["meets_target"] = row["env_rtf_scripted"] >= SPEED_TARGET
        speed.append(row)
    drops = []
    for name, kw in (
        ("flat", {}),
        ("uneven 0-10 mm", {"terrain": {"kind": "uneven"}}),
        ("uneven 0-15 mm", {"terrain": {"kind": "uneven", "max_height": 0.015}}),
    ):
        env = SpringBipedEnv(**kw)
        x = 0.0 if name == "flat" else 3.0  # past the flat start of uneven terrain
        for h in (0.05, 0.10):
            r = {"terrain": name, "drop_m": h, **_drop(env, h, x)}
            r["meets_target"] = r["stable"] and (
                r["max_penetration_m"] <= PENETRATION_TARGET if name == "flat" else True
            )
            drops.append(r)
    out = {
        "cpu": pin,
        "mujoco": mujoco.__version__,
        "speed_target_rtf": SPEED_TARGET,
        "penetration_target_m": PENETRATION_TARGET,
        "speed": speed,
        "drops": drops,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return out
    con = Console()
    t = Table(
        title=f"SpringBiped-v0 real-time factor ({pin}, {args.sim_s:g} s sim, "
        f"median of {args.repeats}; target >= {SPEED_TARGET:g}x)"
    )
    for col in (
        "case",
        "dt [ms]",
        "substeps",
        "bare mj_step",
        "env.step (zero)",
        "env.step + No-pMPC",
        "us / control step",
        "target",
    ):
        t.add_column(col)
    for r in speed:
        t.add_row(
            r["case"],
            f"{1e3 * r['timestep_s']:.3g}",
            str(r["substeps"]),
            f"{r['bare_mj_step_rtf']:.0f}x",
            f"{r['env_rtf_zero']:.0f}x",
            f"{r['env_rtf_scripted']:.0f}x",
            f"{r['env_us_per_control_step']:.0f}",
            "met" if r["meets_target"] else "MISSED",
        )
    con.print(t)
    t = Table(
        title=f"Drop tests, motors still, 1 s (target: stable, flat penetration <= "
        f"{1e3 * PENETRATION_TARGET:g} mm)"
    )
    for col in (
        "terrain",
        "drop [cm]",
        "max penetration [mm]",
        "stable",
        "hip height after 1 s [m]",
        "target",
    ):
        t.add_column(col)
    for r in drops:
        t.add_row(
            r["terrain"],
            f"{100 * r['drop_m']:g}",
            f"{1e3 * r['max_penetration_m']:.2f}",
            str(r["stable"]),
            f"{r['final_hip_z_m']:.3f}",
            "met" if r["meets_target"] else "MISSED",
        )
    con.print(t)
    return out


if __name__ == "__main__":
    main()
