"""Kill/resume soak (issue 16): random kills of the whole group, of the driver only and of
one worker, during runs and during writes; the results must equal an uninterrupted sweep,
with no orphaned process and no ``done`` run missing a file at any point.

``TRMBRL_SOAK_KILLS`` sets the number of kills (default 24). The test prints a tally.
"""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from trmbrl.lab import registry, store
from trmbrl.lab import results as R
from trmbrl.lab import sweep as S
from trmbrl.lab.demo_quadratic import DemoQuadraticConfig
from trmbrl.lab.executors import InlineExecutor

SEEDS = 12
CFG = DemoQuadraticConfig(trials=5, max_steps=1500, sleep_s=0.05)
ARGS = [
    "sweep",
    "demo_quadratic",
    "--seeds",
    str(SEEDS),
    "--trials",
    "5",
    "--max-steps",
    "1500",
    "--sleep-s",
    "0.05",
    "--workers",
    "2",
    "--quiet",
]
MODES = [(who, when) for who in ("group", "driver", "worker") for when in ("run", "write")]


def session_pids(sid: int) -> list[int]:
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


def run_dirs(out: Path) -> list[Path]:
    return [out / "runs/base" / f"seed_{s:03d}" for s in range(SEEDS)]


def running_pids(out: Path, sid: int) -> list[int]:
    """Pids of this driver's session that are running a run now (stale metas ignored)."""
    live, pids = set(session_pids(sid)), []
    for run in run_dirs(out):
        if R.run_status(run) == "running":
            try:
                pids.append(R.read_json(run / R.META)["pid"])
            except (R.ResultsError, KeyError):
                continue
    return [p for p in pids if p in live]


TMP = re.compile(r"^\..+\.tmp(\d+)")


def writing(out: Path, sid: int) -> bool:
    """True while a process of this session has a temporary file in flight (an atomic
    write not renamed yet); leftovers of killed writers do not count."""
    writers = set()
    for run in run_dirs(out):
        for folder in (run, run / R.STEPS_DIR, run / R.ARRAYS_DIR, run / R.MODELS_DIR):
            try:
                writers |= {int(m.group(1)) for e in os.scandir(folder) if (m := TMP.match(e.name))}
            except OSError:
                continue
    return bool(writers) and bool(writers & set(session_pids(sid)))


def forged(out: Path) -> list[str]:
    """Runs that say ``done`` but whose files do not match their manifest."""
    return [
        f"{run.name}: {why}"
        for run in run_dirs(out)
        if R.run_status(run) == "done" and (why := store.why_not_done(run)) is not None
    ]


def fingerprints(sweep_dir: Path) -> dict[str, str]:
    return {str(r.relative_to(sweep_dir)): R.fingerprint(r) for r in R.find_runs(sweep_dir / "runs")}


@pytest.mark.slow
def test_random_kills_lose_and_forge_nothing(tmp_path):
    kills_wanted = int(os.environ.get("TRMBRL_SOAK_KILLS", "24"))
    rng = random.Random(int(os.environ.get("TRMBRL_SOAK_SEED", "16")))
    S.run_sweep(
        registry.get("demo_quadratic"),
        CFG,
        seeds=list(range(SEEDS)),
        sweep_dir=tmp_path / "ref",
        executor=InlineExecutor(),
    )
    reference = fingerprints(tmp_path / "ref")
    env = dict(os.environ, TRMBRL_FSYNC="1")  # widens each write's window between kills
    tally, in_write, sweeps, quarantined = Counter(), 0, 0, 0
    out = tmp_path / f"s{sweeps}"
    kills = 0
    driver = None
    try:
        while kills < kills_wanted:
            who, when = MODES[kills % len(MODES)]
            driver = subprocess.Popen(
                [sys.executable, "-m", "trmbrl.cli", *ARGS, "--out", str(out)],
                start_new_session=True,
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            sid = driver.pid
            deadline = time.monotonic() + 60
            while not running_pids(out, sid) and driver.poll() is None and time.monotonic() < deadline:
                time.sleep(0.01)
            if when == "run":
                time.sleep(rng.uniform(0.0, 0.8))
            else:
                until = time.monotonic() + 5
                while not writing(out, sid) and driver.poll() is None and time.monotonic() < until:
                    time.sleep(0.0005)
            if driver.poll() is not None:  # the sweep finished before this kill: check, start anew
                assert driver.returncode in (0, 1)
                if all(R.run_status(r) == "done" for r in run_dirs(out)):
                    assert fingerprints(out) == reference
                    quarantined += len(list((out / R.QUARANTINE).glob("*/*")))
                    sweeps += 1
                    out = tmp_path / f"s{sweeps}"
                continue
            in_write += writing(out, sid)
            if who == "group":
                os.killpg(driver.pid, signal.SIGKILL)
            elif who == "driver":
                os.kill(driver.pid, signal.SIGKILL)
            else:
                workers = running_pids(out, sid)
                if workers:
                    os.kill(rng.choice(workers), signal.SIGKILL)
                else:  # between runs: no worker is busy, so kill the whole group instead
                    who = "group"
                    os.killpg(driver.pid, signal.SIGKILL)
            kills += 1
            tally[(who, when)] += 1
            if who == "worker":
                assert driver.wait(timeout=120) in (0, 1)  # the sweep goes on without that worker
            else:
                driver.wait()
            deadline = time.monotonic() + 10
            while session_pids(driver.pid) and time.monotonic() < deadline:
                time.sleep(0.05)
            assert session_pids(driver.pid) == [], f"orphans after killing the {who}"
            assert forged(out) == [], tally
    finally:
        if driver is not None:
            for pid in session_pids(driver.pid):
                os.kill(pid, signal.SIGKILL)
    from trmbrl.cli import main

    assert main([*ARGS, "--out", str(out)]) == 0
    assert fingerprints(out) == reference
    quarantined += len(list((out / R.QUARANTINE).glob("*/*")))
    print(
        f"\nsoak: {kills} kills {dict(tally)}, {in_write} with a write in flight, "
        f"{sweeps + 1} sweeps completed equal to the reference, {quarantined} runs "
        f"quarantined and redone, no orphans, no forged run"
    )
    assert in_write >= kills_wanted // 6
