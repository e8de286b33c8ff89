"""scripts/biped_failures.py: late failures by end distance and by §4.3.4's end reason."""

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from support import SCRIPTS, load_module
from trmbrl.lab import results as R

SCRIPT = SCRIPTS / "biped_failures.py"


def _load():
    return load_module(SCRIPT)


def _end(z: float, vx: float) -> dict:
    qpos = np.zeros((3, 11))
    qpos[:, 1] = [0.9, 0.6, z]
    vel = np.zeros((3, 2))
    vel[-1, 0] = vx
    return {"qpos": qpos, "info.com_vel": vel}


def _run(root: Path, status: str, seed: int = 0) -> Path:
    d = root / "runs" / "space=energy" / f"seed_{seed:03d}"
    (d / "arrays").mkdir(parents=True)
    config = {"space": "energy", "state": "energy", "holds": "fixed", "start": "rest", "iterations": 0}
    (d / R.CONFIG).write_text(json.dumps({"seed": seed, "config": config}))
    (d / R.META).write_text(json.dumps({"status": status}))
    # (start time, exploration, success, distance, end state)
    trials = [
        (0.0, True, False, 0.5, _end(0.2, 0.0)),  # exploration: not counted
        (60.0, False, False, 0.5, _end(0.2, 0.0)),  # before 120 s: not counted
        (130.0, False, False, 0.5, _end(0.30, 0.1)),  # fall within 1 m
        (150.0, False, False, 7.0, _end(0.45, -0.9)),  # backward at 7 m
        (170.0, False, False, 3.0, _end(0.45, 0.2)),  # neither: the stall rule or the cap
        (180.0, False, False, -0.4, _end(0.30, -0.8)),  # fell behind its start: within 1 m
        (190.0, False, False, 24.0, _end(0.30, 0.3)),  # a 30 m walk (Fig. 4.13) that fell at 24 m
        (200.0, False, True, 20.0, _end(0.5, 0.5)),  # success
    ]
    rows = []
    for i, (start, explore, success, dist, arrays) in enumerate(trials):
        row = {"trial": i, "sample_time_start": start, "exploration": explore}
        rows.append({**row, "success": success, "distance": dist})
        np.savez(d / "arrays" / f"{R.trial_name(i)}.npz", **arrays)
    pq.write_table(pa.Table.from_pylist(rows), d / R.TRIALS)
    return d


def test_late_failures_are_binned_by_distance_and_reason_and_running_runs_skipped(tmp_path):
    mod = _load()
    _run(tmp_path / "a", "done")
    _run(tmp_path / "b", "running", seed=1)
    result = mod.main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "out")])
    r = result["ours"]
    assert r["seeds"] == [0]
    assert (r["trials"], r["failures"]) == (6, 5)
    bins = {"< 1 m": 2, "1-2 m": 0, "2-5 m": 1, "5-10 m": 1, "10-20 m": 0, "≥ 20 m": 1}
    assert r["by_distance"] == bins  # every failure in one bin
    assert r["by_reason"] == {"fall": 3, "backward": 1, "stall or cap": 1, "unknown": 0}
    assert r["median_failure_distance"] == 3.0
    assert R.read_json(tmp_path / "out" / "failures.json")["methods"]["ours"] == r
