"""How well the true-model replay of the reference scoops: transfer and scatter per seed.

Two measurements (issue 14, "report how many particles it transfers and scatters"):

- **fresh pile:** one replay per seed; the seed sets both the particles' settling jitter
  (``settle_seed``) and the start-pose noise (``init_noise``, default 0.01 rad);
- **persistent pile:** ``--chain`` consecutive replays in one env without a particle reset,
  as the particles persist in learning (the mess accumulates, the source empties).

Usage::

    python -m trmbrl.tasks.scooping.reference_report --seeds 0 1 2 3 4 --chain 5 \\
        --out docs/results/scooping --video

prints a table and writes ``reference_replay.json`` (and ``reference_replay.mp4`` plus a
contact sheet of frames) under ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import tempfile
import time

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from trmbrl.lab.video import Camera, render_frames, render_states_to_mp4, save_png
from trmbrl.tasks.scooping.env import ScoopingEnv
from trmbrl.tasks.scooping.metrics import trial_metrics
from trmbrl.tasks.scooping.replay import run_replay

# The success threshold needs a transfer; for the replay itself use its own (it is 1).
_SELF = 1.0


def _row(out: dict, env: ScoopingEnv, wall_s: float) -> dict:
    infos = out["infos"]
    m = trial_metrics(infos, env.reference.positions, reference_transfer=_SELF)
    m.pop("success")
    m["max_in_spoon"] = max(i["particles_spoon"] for i in infos)
    m["source_left"] = infos[-1]["particles_source"]
    m["rtf_wall"] = env.max_steps * env.dt / wall_s
    return m


def fresh(seeds, init_noise: float, **options) -> list[dict]:
    """One replay per seed on a freshly settled pile."""
    rows = []
    for seed in seeds:
        env = ScoopingEnv(init_noise=init_noise, settle_seed=int(seed), **options)
        tic = time.perf_counter()
        out = run_replay(env, seed=int(seed))
        rows.append({"seed": int(seed), **_row(out, env, time.perf_counter() - tic)})
    return rows


def chain(trials: int, seed: int, init_noise: float, **options) -> tuple[list[dict], dict]:
    """``trials`` replays in one env whose particles persist; also returns the last trial."""
    env = ScoopingEnv(init_noise=init_noise, settle_seed=seed, info_qpos=True, **options)
    rows, out = [], None
    for trial in range(trials):
        tic = time.perf_counter()
        out = run_replay(env, seed=seed * 1000 + trial)
        rows.append({"trial": trial, **_row(out, env, time.perf_counter() - tic)})
    return rows, {"env": env, "out": out}


def _table(title: str, rows: list[dict], key: str) -> Table:
    t = Table(title=title)
    cols = (
        key,
        "transferred",
        "scattered",
        "in_spoon",
        "max_in_spoon",
        "source_left",
        "distance_mean",
        "distance_p95",
        "cells_visited",
        "force_top5",
        "force_max",
        "rtf_wall",
    )
    for c in cols:
        t.add_column(escape(c))
    for r in rows:
        t.add_row(
            *[
                f"{r[c]:.4f}"
                if c.startswith("distance")
                else f"{r[c]:.2f}"
                if isinstance(r[c], float)
                else str(r[c])
                for c in cols
            ]
        )
    return t


def _write_json(path: pathlib.Path, payload: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".partial")
    with os.fdopen(fd, "w") as f:
        json.dump(payload, f, indent=2)
    os.chmod(tmp, 0o644)  # mkstemp creates it private
    os.replace(tmp, path)


def _video(env: ScoopingEnv, seed: int, out_dir: pathlib.Path) -> list[str]:
    """Video of one fresh-pile replay with the reference marker, plus a contact sheet."""
    env = ScoopingEnv(settle_seed=seed, info_qpos=True, num_particles=env.config.num_particles)
    out = run_replay(env, seed=seed)
    qpos = np.stack([i["qpos"] for i in out["infos"]])
    ref = env.reference.positions[: len(qpos)]
    mocap = ref[:, None, :]
    paths = []
    for cam in ("front", "top"):
        p = render_states_to_mp4(
            env.model,
            qpos,
            path=out_dir / f"reference_replay_{cam}.mp4",
            fps=5,
            camera=Camera(name=cam),
            mocap_pos=mocap,
        )
        paths.append(str(p))
    picks = [0, 8, 14, 22, 34, 46, 52, 65]
    frames = render_frames(env.model, qpos[picks], camera=Camera(name="front"), mocap_pos=mocap[picks])
    sheet = np.concatenate(
        [np.concatenate(list(frames[:4]), axis=1), np.concatenate(list(frames[4:]), axis=1)], axis=0
    )[::2, ::2]
    paths.append(str(save_png(sheet, out_dir / "reference_replay_frames.png")))
    return paths


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--chain", type=int, default=5, help="consecutive trials, persistent pile")
    ap.add_argument("--init-noise", type=float, default=0.01, help="start-pose noise std, rad")
    ap.add_argument("--num-particles", type=int, default=None)
    ap.add_argument("--out", type=pathlib.Path, default=None, help="folder for json/video")
    ap.add_argument("--video", action="store_true")
    args = ap.parse_args(argv)
    options = {} if args.num_particles is None else {"num_particles": args.num_particles}
    rows = fresh(args.seeds, args.init_noise, **options)
    chain_rows, last = chain(args.chain, args.seeds[0], args.init_noise, **options)
    console = Console(width=170)
    console.print(_table(f"Reference replay, fresh pile ({len(rows)} seeds)", rows, "seed"))
    console.print(_table(f"Reference replay, persistent pile (seed {args.seeds[0]})", chain_rows, "trial"))
    tr = np.array([r["transferred"] for r in rows])
    sc = np.array([r["scattered"] for r in rows])
    summary = {
        "transferred_mean": float(tr.mean()),
        "transferred_min": int(tr.min()),
        "transferred_max": int(tr.max()),
        "scattered_mean": float(sc.mean()),
        "scattered_max": int(sc.max()),
    }
    console.print(summary)
    payload = {
        "config": {**dataclasses.asdict(last["env"].config), "init_noise": args.init_noise},
        "fresh": rows,
        "chain": chain_rows,
        "summary": summary,
    }
    if args.out is not None:
        _write_json(args.out / "reference_replay.json", payload)
        from trmbrl.tasks.scooping.figures import reference_views

        console.print(f"reference views: {reference_views(args.out)}")
        if args.video:
            payload["video"] = _video(last["env"], args.seeds[0], args.out)
            console.print(f"video: {payload['video']}")
    return payload


if __name__ == "__main__":
    main()
