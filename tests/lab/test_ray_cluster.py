"""A sweep on a two-node Ray cluster (``ray start``) loses a node mid-sweep and still gives
the process pool's results, bit for bit (issue 16)."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from trmbrl.cli import main
from trmbrl.lab import results as R

pytest.importorskip("ray", reason="Ray is optional: pip install 'trmbrl[ray]' to run this test")

RAY = str(Path(sys.executable).with_name("ray"))
ENV = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        tree.setdefault(ppid, []).append(int(stat.parent.name))
    return tree


def processes_of(marker: str) -> list[int]:
    """Processes whose command line names ``marker`` (a node's temp dir), with descendants."""
    roots = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            if marker.encode() in cmdline.read_bytes():
                roots.append(int(cmdline.parent.name))
        except OSError:
            continue
    tree, found = children(), []
    while roots:
        pid = roots.pop()
        if pid not in found:
            found.append(pid)
            roots += tree.get(pid, [])
    return found


def kill_all(pids: list[int]) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


@pytest.fixture
def cluster():
    """A head node and a second node, one CPU each; only their own processes are stopped."""
    base = Path(tempfile.mkdtemp(prefix="trr", dir="/tmp"))  # short: Ray's socket paths
    port = free_port()
    head, node = base / "h", base / "n"
    try:
        subprocess.run(
            [
                RAY,
                "start",
                "--head",
                f"--port={port}",
                "--num-cpus=1",
                "--include-dashboard=false",
                "--disable-usage-stats",
                f"--temp-dir={head}",
                f"--dashboard-agent-listen-port={free_port()}",
            ],
            env=ENV,
            check=True,
            capture_output=True,
            timeout=180,
        )
        subprocess.run(
            [
                RAY,
                "start",
                f"--address=127.0.0.1:{port}",
                "--num-cpus=1",
                "--disable-usage-stats",
                f"--temp-dir={node}",
                f"--dashboard-agent-listen-port={free_port()}",
            ],
            env=ENV,
            check=True,
            capture_output=True,
            timeout=180,
        )
        yield f"127.0.0.1:{port}", str(node)
    finally:
        kill_all(processes_of(str(base)))
        shutil.rmtree(base, ignore_errors=True)


def running(out: Path, n: int) -> dict[int, int]:
    """``{seed: pid}`` of the runs now running."""
    found = {}
    for s in range(n):
        run = out / "runs/base" / f"seed_{s:03d}"
        if R.run_status(run) == "running":
            found[s] = R.read_json(run / R.META)["pid"]
    return found


def fingerprints(sweep_dir: Path) -> dict[str, str]:
    return {str(r.relative_to(sweep_dir)): R.fingerprint(r) for r in R.find_runs(sweep_dir / "runs")}


def test_losing_a_ray_node_mid_sweep_changes_no_result(tmp_path, cluster):
    address, node_marker = cluster
    n = 4
    args = [
        "sweep",
        "demo_quadratic",
        "--seeds",
        str(n),
        "--trials",
        "4",
        "--max-steps",
        "10",
        "--sleep-s",
        "0.4",
        "--workers",
        "2",
        "--quiet",
    ]
    driver = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "trmbrl.cli",
            *args,
            "--executor",
            "ray",
            "--address",
            address,
            "--out",
            str(tmp_path / "ray"),
        ],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while len(now := running(tmp_path / "ray", n)) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(now) == 2, "the two nodes never ran a run each at once"
        doomed = processes_of(node_marker)
        lost = [seed for seed, pid in now.items() if pid in doomed]
        assert len(lost) == 1, (now, doomed)
        kill_all(doomed)  # the second node goes away with its run half done
        output, _ = driver.communicate(timeout=300)
    finally:
        driver.kill()
    assert driver.returncode == 0, output
    meta = R.read_json(tmp_path / "ray/runs/base" / f"seed_{lost[0]:03d}" / R.META)
    assert meta["status"] == "done" and meta["pid"] != now[lost[0]]  # redone on the head
    assert main([*args, "--out", str(tmp_path / "pool")]) == 0
    assert fingerprints(tmp_path / "ray") == fingerprints(tmp_path / "pool")
