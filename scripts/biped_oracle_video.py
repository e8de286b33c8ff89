"""A video of one oracle walk: pMPC on the true simulator with the default holds (issue 12).

Runs :class:`trmbrl.tasks.biped.oracle.Oracle` (H = 3, the energy-aware spaces, the
``walk`` holds of :mod:`trmbrl.tasks.biped.control`) for one seed, then renders the walk
from the MJCF's ``side`` camera at real time (every other 40 Hz control step, 20 fps) and
a strip of six frames.

Usage::

    python scripts/biped_oracle_video.py --seed 0 --out docs/results/biped/oracle_walk_seed0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from trmbrl.lab import video
from trmbrl.lab.results import atomic_write_json
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.oracle import VARIANTS, Oracle, OracleConfig, run_episode


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-steps", type=int, default=2000)
    ap.add_argument("--variant", default="walk", choices=list(VARIANTS))
    ap.add_argument("--start", choices=["rest", "moving"], default="rest")
    ap.add_argument("--out", type=Path, default=Path("runs/oracle_walk"))
    args = ap.parse_args(argv)
    env = SpringBipedEnv(start=args.start)
    oracle = Oracle(
        env,
        OracleConfig(seed=args.seed, **VARIANTS[args.variant]),
    )
    log, end = run_episode(env, oracle, seed=args.seed, max_steps=args.max_steps)
    qpos = np.array([t.info["qpos"] for t in log] + [end["qpos"]])
    summary = {
        "seed": args.seed,
        "start": args.start,
        "distance_m": float(end["distance"]),
        "termination": end.get("termination") or "time limit",
        "control_steps": len(log),
        "gait_steps": int(end.get("steps", 0)),
    }
    print(json.dumps(summary))
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / "walk.json", summary)
    np.savez_compressed(args.out / "qpos.npz", qpos=qpos)
    cam = video.Camera(name="side")
    frames = video.render_frames(env.model, qpos[::2], camera=cam, width=640, height=360)
    video.write_mp4(frames, args.out / "oracle_walk_side.mp4", fps=20.0)
    picks = np.linspace(0, len(frames) - 1, 6).astype(int)
    strip = np.concatenate([frames[i] for i in picks], axis=1)
    import imageio.v3 as iio

    iio.imwrite(args.out / "oracle_walk_frames.png", strip)
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
