"""Why the oracle hops: the energy at each double-support plan, and what the plan predicts.

Issue 12, item 0 (diagnosis). Runs the `fixed` oracle (scripts/biped_oracle.py) with the
energy-aware space (u* ± δ, Eq. 4.37) or the standard ±6 box and, at every DS step, logs

* 1ᵀE at the plan's start against E* (Eq. 4.27-4.28): is there an energy deficit to kick for?
* the chosen kick φ̇_sup, and the floor u* - δ of the energy-aware space;
* whether the chosen H = 3 sequence predicts flight (both foot forces < 5 N) at some step:
  the frozen-phase rollout still scores such states with ℓ_DS (Eq. 4.30).

Usage::

    python scripts/biped_ds_energy.py --seeds 0 1 2 3 --spaces energy box

Prints one row per (space, seed) and writes ``<out>/ds_energy.json`` atomically.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.lab import results as R
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped.control import phase_action
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.oracle import VARIANTS, Oracle, OracleConfig, theoretical
from trmbrl.tasks.biped.phases import DS

FIXED = VARIANTS["fixed"]  # session 8's holds, under which the oracle hopped
FLIGHT_N = 5.0  # the DS→SS threshold: below it a foot carries no load


def episode(seed: int, space: str, max_steps: int) -> dict:
    """One oracle trial; per-DS-step statistics and how the trial ended."""
    env = SpringBipedEnv(reset_noise=0.01)
    oracle = Oracle(env, OracleConfig(seed=seed, space=space, **FIXED))
    p, e_star = gt.GaitParams(), gt.target_energy()
    _, info = env.reset(seed=seed)
    rows = []
    for _ in range(max_steps):
        phase = env.phase.phase
        u, _ = oracle.plan(env, info)
        if phase == DS:
            _, _, preds = oracle.rollout(env, info, oracle._warm[DS])
            flight = any(bool((np.asarray(q["foot_force"]) < FLIGHT_N).all()) for q in preds)
            u_star = float(theoretical(info, DS, p)[0])
            rows.append((float(np.sum(info["energy"])), float(u[0]), u_star, flight))
        _, _, term, trunc, info = env.step(phase_action(u, info, phase, oracle.config.holds))
        if term or trunc:
            break
    r = np.array(rows, dtype=np.float64).reshape(-1, 4)
    floor = np.clip(r[:, 2] + oracle.config.delta, -6.0, 6.0)  # the softest kick U'_DS allows
    return {
        "space": space,
        "seed": seed,
        "distance_m": float(info["distance"]),
        "ended_by": info.get("termination") or "step limit",
        "ds_steps": len(r),
        "energy_mean_J": float(r[:, 0].mean()),
        "above_target": float((r[:, 0] > e_star).mean()),
        "kick_mean": float(r[:, 1].mean()),
        "above_target_forced_kick": float(((r[:, 0] > e_star) & (floor < 0)).mean()),
        "flight_plans": float(r[:, 3].mean()),
    }


def probe(seed: int, step: int, space: str) -> None:
    """Print the loss of 9 constant offsets in U'_k at control step ``step`` of ``seed``."""
    env = SpringBipedEnv(reset_noise=0.01)
    oracle = Oracle(env, OracleConfig(seed=seed, space=space, **FIXED))
    _, info = env.reset(seed=seed)
    for t in range(step + 1):
        phase = env.phase.phase
        u, loss = oracle.plan(env, info)
        if t == step:
            print(f"seed {seed} step {t} ({'DS' if phase == DS else 'SS'}): chosen u {u}, loss {loss:.3f}")
            for off in np.linspace(-1.0, 1.0, 9):
                offsets = np.full((oracle.config.horizon, len(u)), off)
                cost, us, preds = oracle.rollout(env, info, offsets)
                energy = [round(float(np.sum(q["energy"])), 2) for q in preds]
                flight = ["air" if (np.asarray(q["foot_force"]) < FLIGHT_N).all() else "-" for q in preds]
                print(
                    f"  offset {off:+.2f}: loss {cost:.3f}, u {np.round(us[:, 0], 2)}, 1ᵀE {energy}, {flight}"
                )
        _, _, term, trunc, info = env.step(phase_action(u, info, phase, oracle.config.holds))
        if term or trunc:
            raise SystemExit(f"the trial ended at step {t}, before step {step}")


def trace(seed: int, space: str, max_steps: int, horizon: int = 3) -> None:
    """Print one line per control step: phase, foot forces, E, 1ᵀE, u*, u and the leg angles."""
    env = SpringBipedEnv(reset_noise=0.01)
    oracle = Oracle(env, OracleConfig(seed=seed, space=space, horizon=horizon, **FIXED))
    p = gt.GaitParams()
    _, info = env.reset(seed=seed)
    for t in range(max_steps):
        phase = env.phase.phase
        u, _ = oracle.plan(env, info)
        e, f = np.asarray(info["energy"]), np.asarray(info["foot_force"])
        print(
            f"{t:4d} {'DS' if phase == DS else 'SS'} F={f[0]:6.1f},{f[1]:6.1f} "
            f"E={np.round(e, 2)} 1E={e.sum():5.2f} u*={np.round(theoretical(info, phase, p), 2)} "
            f"u={np.round(u, 2)} psi_w_sup={math.degrees(info['psi_w_sup']):6.1f} "
            f"psi_w_swg={math.degrees(info['psi_w_swg']):6.1f} "
            f"theta_T={math.degrees(info['torso_pitch']):5.1f}"
        )
        _, _, term, trunc, info = env.step(phase_action(u, info, phase, oracle.config.holds))
        if term or trunc:
            print(f"ended: {info.get('termination')} at {info['distance']:.2f} m")
            return


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--spaces", nargs="+", default=["energy", "box"], choices=["energy", "box"])
    ap.add_argument("--max-steps", type=int, default=2800, help="40 Hz control steps")
    ap.add_argument("--out", type=Path, default=Path("runs/biped_ds_energy"))
    ap.add_argument("--probe", metavar="SEED:STEP", help="only print the loss of 9 offsets at that step")
    ap.add_argument("--trace", type=int, metavar="SEED", help="only print every step of that seed's trial")
    ap.add_argument("--horizon", type=int, default=3, help="H of the oracle in --trace (3, §4.3.4)")
    args = ap.parse_args(argv)
    if args.trace is not None:
        return trace(args.trace, args.spaces[0], args.max_steps, args.horizon)
    if args.probe:
        seed, step = (int(v) for v in args.probe.split(":"))
        return probe(seed, step, args.spaces[0])
    con = Console(width=180)
    out = []
    table = Table(title=f"Oracle DS steps: energy and kicks (E* = {gt.target_energy():.2f} J)")
    cols = (
        "space",
        "seed",
        "distance [m]",
        "DS steps",
        "mean 1ᵀE [J]",
        "1ᵀE > E*",
        "… and U'_DS forces a kick",
        "mean kick φ̇_sup [rad/s]",
        "plans predicting flight",
    )
    for c in cols:
        table.add_column(escape(c))
    for space in args.spaces:
        for seed in args.seeds:
            r = episode(seed, space, args.max_steps)
            out.append(r)
            R.atomic_write_json(args.out / "ds_energy.json", out)
            con.print(f"{space} seed {seed}: {r['distance_m']:.2f} m, {r['ended_by']}")
            table.add_row(
                space,
                str(seed),
                f"{r['distance_m']:.2f}",
                str(r["ds_steps"]),
                f"{r['energy_mean_J']:.2f}",
                f"{r['above_target']:.0%}",
                f"{r['above_target_forced_kick']:.0%}",
                f"{r['kick_mean']:.2f}",
                f"{r['flight_plans']:.0%}",
            )
    con.print(table)
    con.print(f"-> {args.out / 'ds_energy.json'}")


if __name__ == "__main__":
    main()
