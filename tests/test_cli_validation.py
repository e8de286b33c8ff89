"""Bad command lines get one clear error line and exit code 2 (issue 16)."""

from __future__ import annotations

import pytest

from trmbrl.cli import main

SWEEP = ["sweep", "demo_quadratic", "--trials", "2", "--max-steps", "10", "--workers", "1", "--quiet"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "demo_quadratic", "--seed", "-1"], "seeds must be integers in [0, 2147483647], got -1"),
        (["run", "demo_quadratic", "--seed", "99999999999999999999"], "got 99999999999999999999"),
        ([*SWEEP, "--seeds", "2", "--seed-start", "-3"], "--seed-start must be in [0, 2147483646]"),
        ([*SWEEP, "--seeds", "2", "--seed-start", str(2**31 - 1)], "--seed-start must be in"),
        ([*SWEEP, "--seeds", "1", "--grid", "gain=0.5,0.5"], "grid key 'gain' repeats the value 0.5"),
        (["bench", "--pattern", "../src/trmbrl/*.py", "--list"], "--pattern must be a file-name glob"),
        (["bench", "--pattern", "/etc/*", "--list"], "--pattern must be a file-name glob"),
    ],
)
def test_bad_values_are_clear_errors(tmp_path, capsys, args, message):
    assert main([*args, "--out", str(tmp_path / "out")] if args[0] != "bench" else args) == 2
    err = capsys.readouterr().err
    assert err.startswith("trmbrl: error: ") and message in err, err
    assert not (tmp_path / "out").exists()


def test_list_verbose_shows_bracketed_units(capsys):
    assert main(["list", "--verbose"]) == 0
    out = capsys.readouterr().out
    assert "[s]" in out and "[m]" in out and "[m^2]" in out  # demo_quadratic's units


def test_bench_runs_only_the_source_checkouts_scripts(tmp_path, monkeypatch, capsys):
    planted = tmp_path / "benchmarks"
    planted.mkdir()
    (planted / "bench_planted.py").write_text("open('ran', 'w').close()\n")
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "--list"]) == 0
    listed = capsys.readouterr().out
    assert "bench_planted.py" not in listed and "bench_sweep.py" in listed
    assert main(["bench", "--pattern", "bench_planted.py"]) == 0
    assert not (tmp_path / "ran").exists()
