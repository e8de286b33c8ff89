"""What the expert scoops from the piles that learning leaves behind.

A scooping trial succeeds if it transfers at least half of what the reference replay
(the true-model feed-forward + P controller, ``tasks/scooping/replay.py``) moves from a
*fresh* pile. The pile persists over a run's 40 trials, so late trials scoop from what
the earlier ones left. This script restores the full MuJoCo position state recorded at
the end of chosen trials (runs made with ``--record-qpos``), lets the particles settle
for a moment, and replays the reference from there: the expert's transfer from each
late pile, against the success threshold.

Usage::

    python scripts/scooping_depleted_replay.py runs/scooping --after 1 10 20 30 40 \
        --out docs/results/scooping/depleted_replay.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.progress import track
from rich.table import Table

from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.tasks.scooping.claims import collect
from trmbrl.tasks.scooping.env import ScoopingEnv
from trmbrl.tasks.scooping.replay import run_replay

#: The particles settle this long at rest (no velocities were recorded) before the replay.
SETTLE_S = 0.5


def pile_after(run_dir: Path, trial: int) -> np.ndarray:
    """The full qpos at the end of trial ``trial`` (1-based) of a run recorded with qpos."""
    path = Path(run_dir) / "arrays" / f"{R.trial_name(trial - 1)}.npz"
    if not path.exists():
        raise ConfigError(f"{path} does not exist: the run has fewer than {trial} trials")
    with np.load(path) as a:
        if "qpos" not in a:
            raise ConfigError(f"{path} has no qpos: rerun with --record-qpos")
        return np.array(a["qpos"][-1])


def replay_from(qpos: np.ndarray, seed: int) -> dict:
    """Restore ``qpos``, settle, and replay the reference once: particle counts."""
    env = ScoopingEnv()
    env.reset(seed=seed)  # builds the fresh pile once; then overwritten by the recorded one
    if qpos.shape != env.data.qpos.shape:
        raise ConfigError(f"recorded qpos has shape {qpos.shape}, the scene {env.data.qpos.shape}")
    env.data.qpos[:] = qpos
    env.data.qvel[:] = 0.0
    env.data.ctrl[:] = 0.0
    for _ in range(int(round(SETTLE_S / env.model.opt.timestep))):
        mujoco.mj_step(env.model, env.data)
    infos = run_replay(env, seed=seed)["infos"]  # reset keeps the restored particles
    return {
        "source_before": infos[0]["particles_source"],
        "transferred": infos[-1]["particles_target"] - infos[0]["particles_target"],
        "scattered_by_replay": infos[-1]["particles_outside"] - infos[0]["particles_outside"],
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+", type=Path, help="sweep or run directories (recorded with qpos)")
    ap.add_argument(
        "--after", type=int, nargs="+", default=[10, 40], help="trials (1-based) whose end piles to replay"
    )
    ap.add_argument("--out", type=Path, default=None, help="JSON file for the results")
    args = ap.parse_args(argv)
    groups = collect([r for d in args.dirs for r in R.find_runs(d)])
    jobs = [(label, run, k) for label, runs in groups.items() for run in runs for k in args.after]
    jobs = [j for j in jobs if (Path(j[1].path) / "arrays" / f"{R.trial_name(j[2] - 1)}.npz").exists()]
    if not jobs:
        raise SystemExit("no recorded trials to replay")
    rows = []
    for label, run, k in track(jobs, description="replaying"):
        qpos = pile_after(run.path, k)
        out = replay_from(qpos, run.seed)
        threshold = 0.5 * float(run.trials["reference_transfer"][0])
        rows.append({"method": label, "seed": run.seed, "after_trial": k, "threshold": threshold, **out})
    table = Table(title="Reference replay from the pile left after trial k (threshold: half a fresh pile's)")
    for col in ("method", "seed", "after trial", "source before", "transferred", "threshold", "success"):
        table.add_column(escape(col), justify="right")
    for r in rows:
        ok = r["transferred"] >= r["threshold"]
        table.add_row(
            r["method"],
            str(r["seed"]),
            str(r["after_trial"]),
            str(r["source_before"]),
            str(r["transferred"]),
            f"{r['threshold']:.1f}",
            "yes" if ok else "no",
        )
    Console().print(table)
    summary = {}
    for k in args.after:
        sel = [r for r in rows if r["after_trial"] == k]
        if sel:
            summary[str(k)] = {
                "replays": len(sel),
                "mean_transferred": float(np.mean([r["transferred"] for r in sel])),
                "successes": int(sum(r["transferred"] >= r["threshold"] for r in sel)),
                "mean_source_before": float(np.mean([r["source_before"] for r in sel])),
            }
    Console().print(summary)
    result = {"settle_s": SETTLE_S, "rows": rows, "summary": summary}
    if args.out:
        R.atomic_write_json(args.out, result)
    return result


if __name__ == "__main__":
    main()
