"""Workers die with their driver (issue 16): `kill PID` of the sweep alone leaves nothing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from trmbrl.lab import results as R


def session_pids(sid: int) -> list[int]:
    """Live (non-zombie) processes of session ``sid``, from /proc."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":  # fields: state, ppid, pgrp, session
            pids.append(int(stat.parent.name))
    return pids


def statuses(out: Path, n: int) -> list[str]:
    return [R.run_status(out / "runs/base" / f"seed_{s:03d}") for s in range(n)]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["kill", "kill-9"])
def test_killing_only_the_driver_leaves_no_worker_running(tmp_path, sig):
    n = 6
    out = tmp_path / "s"
    driver = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "trmbrl.cli",
            "sweep",
            "demo_quadratic",
            "--seeds",
            str(n),
            "--workers",
            "2",
            "--trials",
            "4",
            "--sleep-s",
            "0.5",
            "--max-steps",
            "10",
            "--quiet",
            "--out",
            str(out),
        ],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 90
        while "running" not in statuses(out, n) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert "running" in statuses(out, n), "no run started"
        assert len(session_pids(driver.pid)) >= 3  # driver, forkserver, workers
        os.kill(driver.pid, sig)  # the driver only, not its process group
        driver.wait()
        deadline = time.monotonic() + 10
        while session_pids(driver.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert session_pids(driver.pid) == [], "workers outlived their driver"
        after = statuses(out, n)
        time.sleep(1.0)  # an orphan would finish its run (0.5 s per trial) meanwhile
        assert statuses(out, n) == after and after.count("done") < n
    finally:
        for pid in session_pids(driver.pid):
            os.kill(pid, signal.SIGKILL)
