"""A learnt biped walk at 40 Hz against the wall clock (issue 12, item 8; thesis §4.3.4).

Loads the per-phase LGM-FF models a ``fig4_7``/``fig4_9`` run saved after its last trial
(``models/trial_XXX_DS.npz``, ``..._SS.npz``), builds the same task, and walks one trial
with :class:`trmbrl.learning.RealTimeRunner`: the simulator stepped on a 40 Hz tick, the
planner on its worker thread, ahead planning with n = 1 (the plan for u_{t+1} must be ready
by tick t+1). By default each plan's iteration count is paced to its deadline
(:class:`trmbrl.planning.pacing.IterationPacer`: the job must finish ``--reserve-ms``
before its tick); ``--no-pace`` instead stops each plan's iterations after ``--budget-ms``
of an in-plan clock (the older mechanism, which does not count the job's fixed work).

Reports deadline misses (ticks that applied the safe control because the plan was late),
tick jitter, plan latency and the iterations achieved per plan. Measure it on an idle,
pinned machine::

    taskset -c 0 python scripts/biped_realtime.py runs/biped_ours_s0 --seeds 0 1 2

``--offline`` runs the same models from the same reset seeds without the clock instead:
simulated steps with the state's deterministic iteration count (43 for the 9-dim state,
or ``--offline-iterations``), so a real-time failure can be told from a model that fails
anyway, and from one that fails with as few iterations as the clock allowed.

Writes ``<out>/realtime.json`` (or ``offline.json``) atomically.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.learning.realtime import RealTimeRunner
from trmbrl.models import LGMFF
from trmbrl.tasks.biped.control import named_holds
from trmbrl.tasks.biped.task import make_biped


def last_models(run_dir: Path) -> tuple[int, dict]:
    """The trial index and phase -> model of the newest per-phase model files."""
    files = sorted((run_dir / R.MODELS_DIR).glob("trial_*_DS.npz"))
    if not files:
        raise ConfigError(f"{run_dir} holds no per-phase models (models/trial_XXX_DS.npz)")
    trial = int(files[-1].name.split("_")[1])
    return trial, {p: R.load_model(run_dir, trial, LGMFF, phase=p) for p in ("DS", "SS")}


def offline_trial(task, models: dict, seed: int, ticks: int) -> dict:
    """One simulated trial (no clock) from ``env.reset(seed=seed)``, as the learning loop runs it."""
    import jax

    from trmbrl.learning.step import ControlStep

    env = task.environment
    spaces = {k: p.space for k, p in task.phases.items()}
    ctl = ControlStep(task, models, spaces, jax.random.key(0), np.random.default_rng(0))
    ob = ctl.observe(*env.reset(seed=seed))
    info = ob.info
    for t in range(ticks):
        plan = ctl.plan(ob, t)
        obs, _, terminated, truncated, info = env.step(ctl.act(ob, plan.u))
        ob = ctl.observe(obs, info)
        if terminated or truncated or (task.terminate is not None and task.terminate(ob.x, ob.info)):
            break
    return {
        "seed": seed,
        "ticks": t + 1,
        "distance_m": float(info["distance"]),
        "reached_20m": bool(info["distance"] >= 20.0),
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="env reset seeds, one trial each")
    ap.add_argument("--ticks", type=int, default=3200, help="tick limit (3200 = 80 s)")
    ap.add_argument("--budget-ms", type=float, default=20.0, help="with --no-pace: in-plan clock budget")
    ap.add_argument("--no-pace", action="store_true", help="use the in-plan clock instead of pacing")
    ap.add_argument(
        "--reserve-ms", type=float, default=2.0, help="paced plans end this long before their tick"
    )
    ap.add_argument("--max-iterations", type=int, default=400, help="iteration cap of one plan")
    ap.add_argument("--offline", action="store_true", help="simulated steps, a fixed iteration count")
    ap.add_argument(
        "--offline-iterations",
        type=int,
        default=0,
        help="with --offline: per plan (0: the state's 25 ms count)",
    )
    ap.add_argument(
        "--tail",
        type=lambda v: None if v == "mean" else float(v),
        default=0.98,
        help="quantile of the job times the pacer budgets for, or 'mean'",
    )
    ap.add_argument("--out", type=Path, default=None, help="default: <run_dir>/realtime")
    args = ap.parse_args(argv)
    if not 0 < args.budget_ms < 25.0:
        raise ConfigError(f"--budget-ms must lie in (0, 25) ms (one 40 Hz tick), got {args.budget_ms}")
    cfg = R.read_json(args.run_dir / "config.json")["config"]
    trial, models = last_models(args.run_dir)
    task = make_biped(
        state=cfg["state"],
        space=cfg["space"],
        iterations=args.max_iterations,
        wall_clock_s=args.budget_ms / 1e3 if args.no_pace else None,
        holds=named_holds(cfg["holds"]),
        reset_noise=cfg["reset_noise"],
        stall_s=cfg["stall_s"],
    )
    if args.offline:
        task = make_biped(
            state=cfg["state"],
            space=cfg["space"],
            iterations=args.offline_iterations,
            holds=named_holds(cfg["holds"]),
            reset_noise=cfg["reset_noise"],
            stall_s=cfg["stall_s"],
        )
        rows = []
        for seed in args.seeds:
            rows.append(offline_trial(task, models, seed, args.ticks))
            print(rows[-1])
            name = f"offline_{args.offline_iterations}it.json" if args.offline_iterations else "offline.json"
            R.atomic_write_json((args.out or args.run_dir / "realtime") / name, rows)
        print(
            f"offline, models after trial {trial}: "
            f"{sum(r['reached_20m'] for r in rows)}/{len(rows)} walk 20 m"
        )
        return
    runner = RealTimeRunner(
        task, rate_hz=40.0, pace=not args.no_pace, reserve_s=args.reserve_ms / 1e3, tail=args.tail
    )
    con = Console(width=180)
    how = f"in-plan clock {args.budget_ms} ms" if args.no_pace else f"paced, {args.reserve_ms} ms reserve"
    table = Table(title=f"40 Hz real time ({how}), models after trial {trial} of {args.run_dir}")
    cols = ("seed", "ticks", "distance [m]", "20 m", "misses", "skipped jobs")
    cols += ("|jitter| mean / p99 / max [ms]", "plan p50 / p99 / max [ms]", "iterations per plan p5 / p50")
    for c in cols:
        table.add_column(escape(c))
    rows = []
    for seed in args.seeds:
        log, rt = runner.run_trial(models, ticks=args.ticks, seed=seed)
        s = rt.summary()
        its = np.asarray(log.plan_iterations, dtype=np.float64)
        its = its[np.isfinite(its) & (its > 0)]
        dist = np.asarray(log.extras["distance"], dtype=np.float64)
        misses = np.flatnonzero(np.asarray(rt.fallback, dtype=bool))
        phases = np.asarray(log.phases)
        switches = np.flatnonzero(np.diff(phases) != 0) + 1  # first tick of each new phase
        since = [int(t - switches[switches <= t].max()) if (switches <= t).any() else int(t) for t in misses]
        row = {
            "seed": seed,
            **s,
            "distance_m": float(dist[-1]),
            "reached_20m": bool(dist[-1] >= 20.0),
            "miss_ticks": misses.tolist(),
            "miss_ticks_since_phase_start": since,
            "misses_in_first_200_ticks": int((misses < 200).sum()),
            "iterations_p5": float(np.percentile(its, 5)) if its.size else float("nan"),
            "iterations_p50": float(np.median(its)) if its.size else float("nan"),
            "pacing": "none" if args.no_pace else f"reserve {args.reserve_ms} ms, tail {args.tail}",
            "jobs": {k: v.tolist() for k, v in rt.jobs.items()},
            "pacers": {
                f"{kind} {k}": {
                    "overhead_ms": p.overhead_s * 1e3,
                    "per_iteration_ms": p.per_iteration_s * 1e3,
                }
                for kind, pacers in (("step", runner.pacers), ("start", runner.start_pacers))
                for k, p in pacers.items()
            },
        }
        rows.append(row)
        R.atomic_write_json((args.out or args.run_dir / "realtime") / "realtime.json", rows)
        table.add_row(
            str(seed),
            str(s["ticks"]),
            f"{row['distance_m']:.2f}",
            "yes" if row["reached_20m"] else "no",
            str(s["deadline_misses"]),
            str(s["skipped_jobs"]),
            f"{s['jitter_mean_ms']:.3f} / {s['jitter_p99_ms']:.3f} / {s['jitter_max_ms']:.3f}",
            f"{s['plan_p50_ms']:.1f} / {s['plan_p99_ms']:.1f} / {s['plan_max_ms']:.1f}",
            f"{row['iterations_p5']:.0f} / {row['iterations_p50']:.0f}",
        )
    con.print(table)


if __name__ == "__main__":
    main()
