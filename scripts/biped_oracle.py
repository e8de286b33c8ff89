"""Can the biped walk 20 m with a perfect model? The oracle and per-phase model errors.

Issue 12, item 0. Runs the oracle (pMPC on copies of the true simulator, H = 3, the
energy-aware spaces u* ± δ; :mod:`trmbrl.tasks.biped.oracle`) under several PD-hold
variants, prints one row per (variant, seed), then fits LGM-FF models (M = 65) per phase
on the chosen variant's transitions and prints the 1- and 3-step errors of the 9-, 13-
and 16-dim states on a held-out episode (:mod:`trmbrl.tasks.biped.oracle_errors`).

Usage::

    nice -n 15 python scripts/biped_oracle.py                       # all variants, 3 seeds
    nice -n 15 python scripts/biped_oracle.py --variants fixed --seeds 4 --max-steps 2000
    python scripts/biped_oracle.py --no-errors --variants thesis-literal --seeds 1

Writes ``<out>/oracle.json`` (atomically); ``docs/results/biped/oracle.md`` quotes it.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.lab import results as R
from trmbrl.tasks.biped import oracle_errors as oe
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.oracle import VARIANTS, Oracle, OracleConfig, run_episode

DEFAULT_VARIANTS = ["thesis-literal", "actuator-hold", "actuator+pitch-ff", "fixed"]


def summarise(log, end, wall: float) -> dict:
    force = np.array([t.info["foot_force"] for t in log])
    pitch = np.degrees([t.info["torso_pitch"] for t in log])
    return {
        "control_steps": len(log),
        "gait_steps": int(end.get("steps", 0)),
        "distance_m": float(end.get("distance", float("nan"))),
        "termination": end.get("termination") or "time limit",
        "success": bool(end.get("success", False)),
        "flight_frac": float(np.mean((force < 5.0).all(axis=1))) if len(log) else 0.0,
        "pitch_mean_deg": float(pitch.mean()) if len(log) else float("nan"),
        "pitch_std_deg": float(pitch.std()) if len(log) else float("nan"),
        "wall_s": wall,
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variants", nargs="+", default=DEFAULT_VARIANTS, choices=list(VARIANTS))
    ap.add_argument("--seeds", type=int, default=3, help="episodes per variant")
    ap.add_argument("--seed-start", type=int, default=0, help="first seed (to split seeds over processes)")
    ap.add_argument("--max-steps", type=int, default=2000, help="40 Hz control steps")
    ap.add_argument("--moving-start", action="store_true", help="start with 1ᵀE = E*")
    ap.add_argument("--reset-noise", type=float, default=0.01, help="[rad]")
    ap.add_argument("--errors-variant", default="fixed", choices=list(VARIANTS))
    ap.add_argument("--no-errors", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("runs/biped_oracle"))
    args = ap.parse_args(argv)
    con = Console(width=200)
    rows, episodes = [], {}
    table = Table(title="Oracle (true simulator as the model, H = 3, u* ± 1.2 rad/s)")
    for col in (
        "variant",
        "seed",
        "distance [m]",
        "gait steps",
        "ended by",
        "flight",
        "θ_T [deg]",
        "wall [s]",
    ):
        table.add_column(escape(col))
    for name in args.variants:
        env = SpringBipedEnv(reset_noise=args.reset_noise)
        episodes[name] = []
        for seed in range(args.seed_start, args.seed_start + args.seeds):
            oracle = Oracle(env, OracleConfig(seed=seed, **VARIANTS[name]))
            start = time.perf_counter()
            log, end = run_episode(
                env, oracle, seed=seed, max_steps=args.max_steps, moving_start=args.moving_start
            )
            s = {"variant": name, "seed": seed, **summarise(log, end, time.perf_counter() - start)}
            rows.append(s)
            episodes[name].append(log)
            table.add_row(
                name,
                str(seed),
                f"{s['distance_m']:.2f}",
                str(s["gait_steps"]),
                s["termination"],
                f"{s['flight_frac']:.2f}",
                f"{s['pitch_mean_deg']:.1f} ± {s['pitch_std_deg']:.1f}",
                f"{s['wall_s']:.0f}",
            )
            con.print(f"{name} seed {seed}: {s['distance_m']:.2f} m, {s['termination']}")
    con.print(table)
    result = {"oracle": rows, "args": {k: str(v) for k, v in vars(args).items()}}
    R.atomic_write_json(args.out / "oracle.json", result)
    if not args.no_errors and args.errors_variant in episodes:
        eps = episodes[args.errors_variant]
        if len(eps) < 2:
            con.print("model errors need ≥ 2 episodes (train and test)")
        else:
            # test on the longest episode (most held-out transitions), train on the others
            test = int(np.argmax([len(e) for e in eps]))
            train = [e for i, e in enumerate(eps) if i != test]
            result["errors_test_seed"] = test
            result["errors"] = errors_table(con, train, [eps[test]], args.errors_variant)
            R.atomic_write_json(args.out / "oracle.json", result)
    con.print(f"-> {args.out / 'oracle.json'}")


def errors_table(con: Console, train, test, variant: str) -> list[dict]:
    out = []
    table = Table(title=f"Per-phase LGM-FF errors (M = 65) on held-out oracle data ({variant})")
    for col in (
        "phase",
        "state",
        "N train/test",
        "1-step SMSE",
        "3-step SMSE",
        "1-step task err",
        "3-step task err",
        "1-step ℓ RMSE",
        "3-step ℓ RMSE",
        "fit [s]",
    ):
        table.add_column(escape(col))
    for phase in (oe.DS, oe.SS):
        for state in oe.STATES:
            start = time.perf_counter()
            r = oe.evaluate(train, test, state, phase)
            r["fit_s"] = time.perf_counter() - start
            out.append(r)
            key = ["energy_rmse_J"] if phase == oe.DS else ["phi_swg_rmse_deg", "psi_w_swg_rmse_deg"]
            unit = " J" if phase == oe.DS else "°"

            def task(m, key=key, unit=unit):
                return " / ".join(f"{m[k]:.3g}{unit}" for k in key) if m else "-"

            three = r["three"]
            table.add_row(
                r["phase"],
                state,
                f"{r['n_train']}/{r['n_test']}",
                f"{r['one']['smse']:.3g}",
                f"{three['smse']:.3g}" if three else "-",
                task(r["one"]),
                task(three),
                f"{r['one']['loss_rmse']:.3g}",
                f"{three['loss_rmse']:.3g}" if three else "-",
                f"{r['fit_s']:.0f}",
            )
            con.print(f"fitted {r['phase']} {state}")
    con.print(table)
    return out


if __name__ == "__main__":
    main()
