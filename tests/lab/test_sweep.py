"""Sweeps: executors agree, failures are recorded, resume skips finished runs, kills lose nothing."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab import sweep as S
from trmbrl.lab.demo_quadratic import DemoQuadraticConfig
from trmbrl.lab.executors import InlineExecutor, LocalExecutor, make_executor

EXP = registry.get("demo_quadratic")
FAST = DemoQuadraticConfig(trials=3, max_steps=10)


def fingerprints(sweep_dir) -> dict[str, str]:
    runs = R.find_runs(sweep_dir / "runs")
    return {str(r.relative_to(sweep_dir)): R.fingerprint(r) for r in runs}


def test_plan_expands_grid_times_seeds(tmp_path):
    tasks = S.plan(EXP, FAST, {"gain": [0.25, 0.5], "explore": [0.01]}, [0, 1, 2], tmp_path, {})
    assert [t.run_id for t in tasks[:4]] == [
        "gain=0.25,explore=0.01/seed_000",
        "gain=0.25,explore=0.01/seed_001",
        "gain=0.25,explore=0.01/seed_002",
        "gain=0.5,explore=0.01/seed_000",
    ]
    assert tasks[3].config["gain"] == 0.5 and tasks[3].config["trials"] == 3
    with pytest.raises(ConfigError, match="Did you mean 'gain'"):
        S.plan(EXP, FAST, {"gian": [1.0]}, [0], tmp_path, {})
    with pytest.raises(ConfigError, match="gain must be in"):
        S.plan(EXP, FAST, {"gain": [2.0]}, [0], tmp_path, {})
    with pytest.raises(ConfigError, match="distinct"):
        S.plan(EXP, FAST, {}, [1, 1], tmp_path, {})


def test_pool_and_inline_give_identical_results(tmp_path):
    grid = {"gain": [0.25, 0.5]}
    a = S.run_sweep(EXP, FAST, seeds=[0, 1], sweep_dir=tmp_path / "a", executor=InlineExecutor(), grid=grid)
    pool = LocalExecutor(2)
    events = []
    try:
        b = S.run_sweep(
            EXP, FAST, seeds=[0, 1], sweep_dir=tmp_path / "b", executor=pool, grid=grid, emit=events.append
        )
    finally:
        pool.close()
    assert [r.status for r in a.results + b.results] == ["done"] * 8
    assert fingerprints(tmp_path / "a") == fingerprints(tmp_path / "b")
    # Events crossed the process boundary: 4 starts, 4 ends, 3 trials per run.
    kinds = [e[0] for e in events]
    assert kinds.count("start") == 4 and kinds.count("end") == 4 and kinds.count("trial") == 12
    # Different seeds give different runs; the seed alone determines a run.
    fp = fingerprints(tmp_path / "a")
    assert fp["runs/gain=0.25/seed_000"] != fp["runs/gain=0.25/seed_001"]
    summary = R.load_trials(tmp_path / "a")  # a sweep dir is not a run dir
    assert summary == {}


def test_failed_run_records_traceback_and_sweep_continues(tmp_path):
    cfg = DemoQuadraticConfig(trials=3, max_steps=10, fail_at_trial=1)
    res = S.run_sweep(
        EXP, cfg, seeds=[0, 1], sweep_dir=tmp_path, executor=InlineExecutor(), grid={"gain": [0.3]}
    )
    assert [r.status for r in res.results] == ["failed", "failed"]
    meta = R.read_json(tmp_path / "runs" / "gain=0.3" / "seed_000" / R.META)
    assert meta["status"] == "failed" and meta["n_trials"] == 1
    assert "RuntimeError: demo failure injected at trial 1" in meta["traceback"]
    assert meta["error"] == "RuntimeError: demo failure injected at trial 1"
    ok = S.run_sweep(EXP, FAST, seeds=[0], sweep_dir=tmp_path / "ok", executor=InlineExecutor())
    assert ok.results[0].status == "done"


def test_crashed_worker_fails_only_its_run(tmp_path):
    grid = {"crash_at_trial": [-1, 1]}
    pool = LocalExecutor(2)
    try:
        res = S.run_sweep(EXP, FAST, seeds=[0, 1], sweep_dir=tmp_path / "p", executor=pool, grid=grid)
    finally:
        pool.close()
    status = {r.run_id: r.status for r in res.results}
    assert status == {
        "crash_at_trial=-1/seed_000": "done",
        "crash_at_trial=-1/seed_001": "done",
        "crash_at_trial=1/seed_000": "failed",
        "crash_at_trial=1/seed_001": "failed",
    }
    meta = R.read_json(tmp_path / "p/runs/crash_at_trial=1/seed_000" / R.META)
    assert "died (exit code 3)" in meta["error"] and meta["status"] == "failed"
    clean = S.run_sweep(
        EXP,
        FAST,
        seeds=[0, 1],
        sweep_dir=tmp_path / "c",
        executor=InlineExecutor(),
        grid={"crash_at_trial": [-1]},
    )
    assert [r.status for r in clean.results] == ["done", "done"]
    fp = fingerprints(tmp_path / "p")
    assert {k: v for k, v in fp.items() if "=-1" in k} == fingerprints(tmp_path / "c")


def test_resume_skips_finished_and_redoes_unfinished(tmp_path):
    S.run_sweep(EXP, FAST, seeds=[0, 1, 2], sweep_dir=tmp_path, executor=InlineExecutor())
    reference = fingerprints(tmp_path)
    runs = sorted((tmp_path / "runs" / "base").iterdir())
    starts = {r.name: R.read_json(r / R.META)["start"] for r in runs}
    # Simulate a kill: seed 1 was mid-run (meta says running, one trial written).
    meta = R.read_json(runs[1] / R.META)
    R.atomic_write_json(runs[1] / R.META, dict(meta, status="running"))
    (runs[1] / R.TRIALS).unlink()
    with pytest.warns(S.ResultsWarning, match="seed_001 is redone: its status is 'running'"):
        res = S.run_sweep(EXP, FAST, seeds=[0, 1, 2, 3], sweep_dir=tmp_path, executor=InlineExecutor())
    assert [r.status for r in res.results] == ["skipped", "done", "skipped", "done"]
    assert R.read_json(runs[0] / R.META)["start"] == starts["seed_000"]
    assert R.read_json(runs[1] / R.META)["start"] != starts["seed_001"]
    now = fingerprints(tmp_path)
    assert {k: now[k] for k in reference} == reference
    spec = R.read_json(tmp_path / R.SWEEP)
    assert spec["seeds"] == [0, 1, 2, 3] and len(spec["invocations"]) == 2
    assert spec["invocations"][1]["skipped"] == 2


def test_resume_with_a_different_config_is_refused(tmp_path):
    S.run_sweep(EXP, FAST, seeds=[0], sweep_dir=tmp_path, executor=InlineExecutor())
    with pytest.raises(R.ResultsError, match="different base"):
        S.run_sweep(
            EXP,
            DemoQuadraticConfig(trials=4, max_steps=10),
            seeds=[0],
            sweep_dir=tmp_path,
            executor=InlineExecutor(),
        )


def test_make_executor_validates():
    with pytest.raises(ConfigError, match="valid executors: local, ray"):
        make_executor("dask", 2)
    with pytest.raises(ConfigError, match="--address"):
        make_executor("local", 2, "10.0.0.1:6379")
    assert isinstance(make_executor("local", 1), InlineExecutor)


def _statuses(sweep_dir, n):
    return [R.run_status(sweep_dir / "runs" / "base" / f"seed_{s:03d}") for s in range(n)]


def test_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    """Kill the whole sweep (parent and workers) at a random point after the first run."""
    n = 8
    args = [
        "sweep",
        "demo_quadratic",
        "--seeds",
        str(n),
        "--workers",
        "2",
        "--quiet",
        "--trials",
        "6",
        "--max-steps",
        "10",
        "--sleep-s",
        "0.04",
    ]
    killed = tmp_path / "killed"
    delay = np.random.default_rng().uniform(0.0, 0.3)
    proc = subprocess.Popen(
        [sys.executable, "-m", "trmbrl.cli", *args, "--out", str(killed)],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while "done" not in _statuses(killed, n) and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(delay)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _statuses(killed, n)
    assert "done" in before and set(before) != {"done"}, (before, delay)
    finished = {
        s: R.read_json(killed / "runs/base" / f"seed_{s:03d}" / R.META)["start"]
        for s, st in enumerate(before)
        if st == "done"
    }

    from trmbrl.cli import main

    assert main([*args, "--out", str(killed), "--workers", "1"]) == 0
    assert _statuses(killed, n) == ["done"] * n
    for s, start in finished.items():  # finished runs were skipped, not redone
        assert R.read_json(killed / "runs/base" / f"seed_{s:03d}" / R.META)["start"] == start
    assert main([*args, "--out", str(tmp_path / "clean"), "--workers", "1"]) == 0
    assert fingerprints(killed) == fingerprints(tmp_path / "clean"), (before, delay)


def test_a_retried_run_that_finds_itself_finished_is_done_not_skipped():
    # Under load a run can finish while the pool breaks: its result is lost, the retry
    # finds the run done on disk and reported "skipped" (seen in a loaded make test).
    from trmbrl.lab.executors import retry_result
    from trmbrl.lab.runner import RunResult

    skipped = RunResult("base/seed_000", "base", 0, "x", "skipped")
    assert retry_result(skipped, retried=True).status == "done"
    assert retry_result(skipped, retried=False).status == "skipped"  # finished in an earlier sweep
    failed = dataclasses.replace(skipped, status="failed")
    assert retry_result(failed, retried=True).status == "failed"


def _drop_key(sweep_dir, key):
    """Make a sweep look written before config field ``key`` existed."""
    spec = R.read_json(sweep_dir / R.SWEEP)
    del spec["base"][key]
    R.atomic_write_json(sweep_dir / R.SWEEP, spec)
    for run in R.find_runs(sweep_dir / "runs"):
        cfg = R.read_json(run / R.CONFIG)
        del cfg["config"][key]
        R.atomic_write_json(run / R.CONFIG, cfg)
        meta = R.read_json(run / R.META)  # the manifest of such a run lists this config.json
        meta["files"][R.CONFIG] = hashlib.sha256((run / R.CONFIG).read_bytes()).hexdigest()
        R.atomic_write_json(run / R.META, meta)


def test_a_config_field_added_since_the_sweep_keeps_it_resumable(tmp_path):
    # Adding LoopConfig.belief_noise made every earlier sweep refuse to resume.
    S.run_sweep(EXP, FAST, seeds=[0, 1], sweep_dir=tmp_path, executor=InlineExecutor())
    _drop_key(tmp_path, "success_tol")  # FAST keeps its default: the same config
    reference = fingerprints(tmp_path)
    res = S.run_sweep(EXP, FAST, seeds=[0, 1], sweep_dir=tmp_path, executor=InlineExecutor())
    assert [r.status for r in res.results] == ["skipped", "skipped"]
    assert fingerprints(tmp_path) == reference


def test_a_missing_field_with_a_non_default_value_is_another_config(tmp_path):
    S.run_sweep(EXP, FAST, seeds=[0], sweep_dir=tmp_path, executor=InlineExecutor())
    _drop_key(tmp_path, "trials")  # FAST has trials=3, the default is 8: not the same sweep
    with pytest.raises(R.ResultsError, match="different base"):
        S.run_sweep(EXP, FAST, seeds=[0], sweep_dir=tmp_path, executor=InlineExecutor())


def test_same_config_compares_nested_dicts_against_defaults():
    from trmbrl.lab.config import same_config

    defaults = {"a": 1, "loop": {"x": 0, "new": False}}
    assert same_config({"a": 1, "loop": {"x": 0}}, {"a": 1, "loop": {"x": 0, "new": False}}, defaults)
    assert not same_config({"a": 1, "loop": {"x": 0}}, {"a": 1, "loop": {"x": 0, "new": True}}, defaults)
    assert not same_config({"a": 1, "gone": 2}, {"a": 1}, defaults)  # a removed field differs
    assert not same_config({"a": 2}, {"a": 1}, defaults)


def test_runs_execute_seed_by_seed_so_a_partial_sweep_is_paired(tmp_path):
    order = []
    S.run_sweep(
        EXP,
        FAST,
        seeds=[0, 1],
        sweep_dir=tmp_path,
        executor=InlineExecutor(),
        grid={"gain": [0.25, 0.5]},
        on_result=lambda r: order.append(r.run_id),
    )
    assert order == ["gain=0.25/seed_000", "gain=0.5/seed_000", "gain=0.25/seed_001", "gain=0.5/seed_001"]
