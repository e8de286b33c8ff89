"""The result store neither destroys nor forges (issue 16): ownership, locks, manifests,
quarantine of corrupt runs on resume, and clear errors for corrupt files."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time

import pytest

from trmbrl.cli import main
from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab import sweep as S
from trmbrl.lab.demo_quadratic import DemoQuadraticConfig
from trmbrl.lab.executors import InlineExecutor
from trmbrl.lab.runner import execute, make_task

EXP = registry.get("demo_quadratic")
FAST = DemoQuadraticConfig(trials=3, max_steps=10)
RUN = ["run", "demo_quadratic", "--trials", "2", "--max-steps", "10", "--quiet"]


def fingerprints(sweep_dir) -> dict[str, str]:
    return {str(r.relative_to(sweep_dir)): R.fingerprint(r) for r in R.find_runs(sweep_dir / "runs")}


def sweep(path, seeds=(0, 1, 2), warnings=None):
    return S.run_sweep(
        EXP,
        FAST,
        seeds=list(seeds),
        sweep_dir=path,
        executor=InlineExecutor(),
        on_warning=None if warnings is None else warnings.append,
    )


def test_run_out_never_deletes_what_it_did_not_write(tmp_path, capsys, monkeypatch):
    p = tmp_path / "p"  # the reproduction: a config.json of someone else's
    p.mkdir()
    (p / "config.json").write_text("{}")
    (p / "notes.txt").write_text("x")
    assert main([*RUN, "--out", str(p)]) == 2
    assert "notes.txt" in capsys.readouterr().err
    assert sorted(q.name for q in p.iterdir()) == ["config.json", "notes.txt"]
    # `--out .` in a directory of the user's: refused, nothing written or deleted.
    monkeypatch.chdir(p)
    assert main([*RUN, "--out", "."]) == 2
    assert sorted(q.name for q in p.iterdir()) == ["config.json", "notes.txt"]
    # A run directory of ours with a user's file in it: redoing it would delete the file.
    run = tmp_path / "run"
    assert main([*RUN, "--out", str(run)]) == 0
    (run / "notes.txt").write_text("mine")
    assert main([*RUN, "--out", str(run), "--overwrite"]) == 2
    assert (run / "notes.txt").read_text() == "mine"
    (run / "notes.txt").unlink()
    assert main([*RUN, "--out", str(run), "--overwrite"]) == 0  # only our files: redone


def test_a_finished_run_lists_every_file_with_its_checksum(tmp_path):
    run = tmp_path / "run"
    result = execute(make_task(EXP, FAST, 0, run))
    assert result.status == "done"
    files = R.read_json(run / R.META)["files"]
    on_disk = {
        p.relative_to(run).as_posix()
        for p in run.rglob("*")
        if p.is_file() and p.name not in (R.META, ".trmbrl-lock")
    }
    assert set(files) == on_disk and len(files) == 1 + 1 + 3 * 3  # config, trials, 3 x 3
    import hashlib

    for name, digest in files.items():
        assert hashlib.sha256((run / name).read_bytes()).hexdigest() == digest


def test_a_file_lost_during_the_run_fails_it_instead_of_marking_it_done(tmp_path, monkeypatch):
    real = R.atomic_write_npz

    def npz_and_lose_a_step_table(path, arrays):  # another writer removes a file mid-run
        if path.name == "trial_001.npz" and path.parent.name == R.ARRAYS_DIR:
            (path.parent.parent / R.STEPS_DIR / "trial_000.parquet").unlink()
        return real(path, arrays)

    monkeypatch.setattr(R, "atomic_write_npz", npz_and_lose_a_step_table)
    result = execute(make_task(EXP, FAST, 0, tmp_path / "run"))
    assert result.status == "failed" and "steps/trial_000.parquet is missing" in result.error
    assert R.run_status(tmp_path / "run") == "failed"


def test_two_writers_cannot_share_a_run_directory(tmp_path):
    run = tmp_path / "run"
    task = make_task(EXP, FAST, 0, run)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            (
                "import fcntl, os, sys, time; os.makedirs(sys.argv[1], exist_ok=True); "
                "fd = os.open(sys.argv[1] + '/.trmbrl-lock', os.O_RDWR | os.O_CREAT); "
                "fcntl.flock(fd, fcntl.LOCK_EX); os.write(fd, b'{\"pid\": %d}' % os.getpid()); "
                "print('locked', flush=True); time.sleep(60)"
            ),
            str(run),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        (run / "trials.parquet").write_bytes(b"being written")  # the other writer's file
        result = execute(task)
        assert result.status == "failed" and f"pid {holder.pid}" in result.error
        assert (run / "trials.parquet").read_bytes() == b"being written"
    finally:
        holder.kill()
        holder.wait()
    assert execute(task, replace_done=True).status == "done"  # the lock died with its holder


def test_resume_quarantines_corrupt_runs_and_redoes_them(tmp_path):
    sweep(tmp_path / "ref")
    reference = fingerprints(tmp_path / "ref")
    d = tmp_path / "s"
    sweep(d)
    runs = d / "runs" / "base"
    (runs / "seed_000" / R.META).write_text('{"status": "do')  # torn by hand
    (runs / "seed_001" / R.TRIALS).write_bytes(b"PAR1 not a table")  # corrupt, still "done"
    (runs / "seed_002" / R.STEPS_DIR / "trial_001.parquet").unlink()  # a missing file
    warnings = []
    res = sweep(d, warnings=warnings)
    assert [r.status for r in res.results] == ["done", "done", "done"]
    assert fingerprints(d) == reference
    assert len(warnings) == 3 and all("quarantine" in w for w in warnings)
    assert "meta.json is corrupt" in warnings[0] and "checksum" in warnings[1]
    assert "steps/trial_001.parquet is missing" in warnings[2]
    kept = sorted(p.relative_to(d).as_posix() for p in (d / "quarantine").glob("*/*"))
    assert kept == ["quarantine/base/seed_000.0", "quarantine/base/seed_001.0", "quarantine/base/seed_002.0"]
    assert (d / "quarantine/base/seed_001.0" / R.TRIALS).read_bytes() == b"PAR1 not a table"
    assert R.read_json(d / R.SWEEP)["invocations"][-1]["quarantined"] == kept
    assert sweep(d, warnings=warnings).results[0].status == "skipped" and len(warnings) == 3


def test_runs_written_before_manifests_are_kept_if_complete(tmp_path):
    d = tmp_path / "s"
    sweep(d, seeds=(0, 1))
    for seed in (0, 1):  # as an older trmbrl wrote them: no manifest, no lock file
        run = d / "runs/base" / f"seed_{seed:03d}"
        R.atomic_write_json(
            run / R.META, {k: v for k, v in R.read_json(run / R.META).items() if k != "files"}
        )
        (run / ".trmbrl-lock").unlink()
    (d / "runs/base/seed_001" / R.MODELS_DIR / "trial_002.npz").unlink()
    warnings = []
    res = sweep(d, seeds=(0, 1), warnings=warnings)
    assert [r.status for r in res.results] == ["skipped", "done"]
    assert len(warnings) == 1 and "models/trial_002.npz is missing" in warnings[0]


def test_corrupt_sweep_json_is_a_clear_error_and_moving_it_away_resumes(tmp_path, capsys):
    args = [
        "sweep",
        "demo_quadratic",
        "--seeds",
        "2",
        "--trials",
        "2",
        "--max-steps",
        "10",
        "--workers",
        "1",
        "--quiet",
        "--out",
        str(tmp_path),
    ]
    assert main(args) == 0
    starts = [R.read_json(p / R.META)["start"] for p in R.find_runs(tmp_path)]
    (tmp_path / R.SWEEP).write_text("{ not json")
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "sweep.json is corrupt" in err and "Move it away" in err
    (tmp_path / R.SWEEP).rename(tmp_path / "old-sweep.json.bak")
    assert main(args) == 2  # a foreign file in the sweep directory is named, not deleted
    assert "old-sweep.json.bak" in capsys.readouterr().err
    (tmp_path / "old-sweep.json.bak").unlink()
    assert main(args) == 0
    assert [R.read_json(p / R.META)["start"] for p in R.find_runs(tmp_path)] == starts


def test_corrupt_files_give_clear_errors_in_plot_and_video(tmp_path, capsys):
    run = tmp_path / "run"
    assert main([*RUN, "--out", str(run)]) == 0
    (run / R.ARRAYS_DIR / "trial_001.npz").write_bytes(b"PK\x03\x04 torn")
    assert main(["video", str(run), "--out", str(tmp_path / "v.mp4")]) == 2
    assert "arrays/trial_001.npz is corrupt" in capsys.readouterr().err
    (run / R.TRIALS).write_bytes(b"garbage")
    assert main(["plot", str(run)]) == 2
    assert "trials.parquet is corrupt" in capsys.readouterr().err
    (run / R.META).write_text("[1, 2]")
    assert R.run_status(run) == "corrupt"
    with pytest.raises(R.ResultsError, match="not an object"):
        R.read_json(run / R.META)


def test_out_naming_a_file_and_bad_video_sizes_are_clear_errors(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("keep")
    assert main([*RUN, "--out", str(afile)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert (
        main(["sweep", "demo_quadratic", "--seeds", "1", "--workers", "1", "--quiet", "--out", str(afile)])
        == 2
    )
    assert "is a file" in capsys.readouterr().err
    run = tmp_path / "run"
    assert main([*RUN, "--out", str(run)]) == 0
    assert main(["plot", str(run), "--out", str(afile)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert main(["plot", str(afile)]) == 2
    sweep(tmp_path / "s", seeds=(0,))
    assert main([*RUN, "--out", str(tmp_path / "s")]) == 2  # a run into a sweep directory
    assert "is a sweep directory" in capsys.readouterr().err
    assert main(["video", str(run), "--width", "0", "--height", "0"]) == 2
    assert "--width must be an even number of pixels >= 2, got 0" in capsys.readouterr().err
    assert main(["video", str(run), "--fps", "-1"]) == 2
    assert main(["video", str(run), "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert afile.read_text() == "keep"


def _fail_writes(monkeypatch, errno_, match):
    """Make every atomic write whose path contains ``match`` fail like the disk would."""
    import os

    real = R.atomic_write_bytes

    def write(path, data):
        if match in str(path):
            raise OSError(errno_, os.strerror(errno_), str(path))
        return real(path, data)

    monkeypatch.setattr(R, "atomic_write_bytes", write)


def test_a_full_disk_fails_runs_with_a_message_not_a_traceback(tmp_path, capsys, monkeypatch):
    import errno

    args = [
        "sweep",
        "demo_quadratic",
        "--seeds",
        "2",
        "--trials",
        "2",
        "--max-steps",
        "10",
        "--workers",
        "1",
        "--quiet",
        "--out",
        str(tmp_path / "s"),
    ]
    _fail_writes(monkeypatch, errno.ENOSPC, "seed_001")  # the disk fills during seed 1
    assert main(args) == 1  # the sweep went on; a failed run gives exit code 1
    captured = capsys.readouterr()
    assert "Nospaceleftondevice" in re.sub(r"[\s│]", "", captured.out + captured.err)
    assert R.run_status(tmp_path / "s/runs/base/seed_000") == "done"
    _fail_writes(monkeypatch, errno.ENOSPC, "summary")  # and then the sweep's own file
    assert main(args) == 2
    assert "No space left on device" in capsys.readouterr().err
    monkeypatch.undo()
    assert main(args) == 0 and R.run_status(tmp_path / "s/runs/base/seed_001") == "done"


def test_a_read_only_directory_is_a_clear_error(tmp_path, capsys, monkeypatch):
    import errno

    _fail_writes(monkeypatch, errno.EROFS, str(tmp_path))
    assert main([*RUN, "--out", str(tmp_path / "run")]) == 2
    assert "Read-only file system" in capsys.readouterr().err
    real_mkdir = type(tmp_path).mkdir

    def mkdir(self, *args, **kwargs):
        if str(tmp_path) in str(self):
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(type(tmp_path), "mkdir", mkdir)
    assert (
        main(
            [
                "sweep",
                "demo_quadratic",
                "--seeds",
                "1",
                "--workers",
                "1",
                "--quiet",
                "--out",
                str(tmp_path / "s"),
            ]
        )
        == 2
    )
    assert "Permission denied" in capsys.readouterr().err


def test_an_orphaned_writer_keeps_its_run_and_the_resume_says_so(tmp_path):
    d = tmp_path / "s"
    sweep(d, seeds=(0, 1))
    run = d / "runs/base/seed_001"
    meta = R.read_json(run / R.META)
    R.atomic_write_json(run / R.META, dict(meta, status="running"))
    orphan = subprocess.Popen(
        [
            sys.executable,
            "-c",
            (
                "import sys, time; from trmbrl.lab.store import DirLock; l = DirLock(sys.argv[1]); "
                "l.acquire(); print('locked', flush=True); time.sleep(60)"
            ),
            str(run),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert orphan.stdout.readline().strip() == "locked"
        warnings = []
        res = sweep(d, seeds=(0, 1), warnings=warnings)
        assert [r.status for r in res.results] == ["skipped", "failed"]
        assert f"pid {orphan.pid}" in warnings[0] and "cannot be redone now" in warnings[0]
        assert (run / R.TRIALS).exists() and not (d / "quarantine").exists()
    finally:
        orphan.kill()
        orphan.wait()
    time.sleep(0.05)
    assert [r.status for r in sweep(d, seeds=(0, 1)).results] == ["skipped", "done"]


def test_a_second_sweep_on_the_same_directory_is_refused(tmp_path):
    from trmbrl.lab.store import DirLock, RunLockedError

    with DirLock(tmp_path, "sweep"), pytest.raises(RunLockedError, match="may not share a sweep"):
        sweep(tmp_path, seeds=(0,))
    assert json.loads((tmp_path / ".trmbrl-lock").read_text())["pid"] > 0
