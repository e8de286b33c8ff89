"""scripts/light_copy.py keeps finished runs' tables, which the claims and plots read."""

import json
from pathlib import Path

import pytest

from support import SCRIPTS, load_module
from trmbrl.lab import results as R

SCRIPT = SCRIPTS / "light_copy.py"


def _load():
    return load_module(SCRIPT)


def _run(root: Path, name: str, status: str) -> Path:
    run = root / "runs" / name / "seed_000"
    (run / "arrays").mkdir(parents=True)
    (run / R.CONFIG).write_text(json.dumps({"seed": 0, "config": {}}))
    (run / R.META).write_text(json.dumps({"status": status}))
    (run / R.TRIALS).write_bytes(b"table")
    (run / "arrays" / "trial_000.npz").write_bytes(b"big")
    return run


def test_only_finished_runs_are_copied_without_their_arrays(tmp_path):
    sweep, out = tmp_path / "sweep", tmp_path / "out"
    _run(sweep, "a=1", "done")
    _run(sweep, "a=2", "running")
    (sweep / R.SWEEP).write_text("{}")
    copied = _load().light_copy(sweep, out)
    assert [p.relative_to(out).as_posix() for p in copied] == ["runs/a=1/seed_000"]
    kept = sorted(p.name for p in copied[0].iterdir())
    assert kept == sorted([R.CONFIG, R.META, R.TRIALS])
    assert (copied[0] / R.TRIALS).read_bytes() == b"table"
    assert (out / R.SWEEP).exists() and not (out / "runs" / "a=2").exists()


def test_a_sweep_with_no_finished_run_copies_its_sweep_file(tmp_path):
    """A sweep whose first run is still going (out/ not yet made) was a FileNotFoundError."""
    sweep, out = tmp_path / "sweep", tmp_path / "new" / "out"
    _run(sweep, "a=1", "running")
    (sweep / R.SWEEP).write_text("{}")
    assert _load().light_copy(sweep, out) == []
    assert R.read_json(out / R.SWEEP) == {}


def test_final_models_keeps_only_the_newest_trials_models(tmp_path):
    sweep, out = tmp_path / "sweep", tmp_path / "out"
    run = _run(sweep, "speed=0.3", "done")
    (run / R.MODELS_DIR).mkdir()
    names = ["trial_008_DS.npz", "trial_008_SS.npz", "trial_011_DS.npz", "trial_011_SS.npz"]
    for name in names:
        (run / R.MODELS_DIR / name).write_bytes(name.encode())
    (copied,) = _load().light_copy(sweep, out, final_models=True)
    models = sorted(p.name for p in (copied / R.MODELS_DIR).iterdir())
    assert models == ["trial_011_DS.npz", "trial_011_SS.npz"]
    assert (copied / R.MODELS_DIR / "trial_011_SS.npz").read_bytes() == b"trial_011_SS.npz"
    (plain,) = _load().light_copy(sweep, tmp_path / "plain")
    assert not (plain / R.MODELS_DIR).exists()


def _spec(sweep: Path, **spec) -> None:
    sweep.mkdir(parents=True, exist_ok=True)
    (sweep / R.SWEEP).write_text(json.dumps({"experiment": "fig4_12", "base": {}, **spec}))


def test_a_second_sweep_merges_its_seeds_or_keeps_the_first_sweep_file(tmp_path):
    """A run resumed in a sweep directory of its own (grid 0.01 only) once overwrote the
    main sweep's sweep.json (grid 0.01, 0.015) in the light copy."""
    light = _load()
    out = tmp_path / "out"
    _spec(tmp_path / "main", grid={"h": [0.01, 0.015]}, seeds=[0, 1], created="2026-01-02")
    _spec(tmp_path / "later", grid={"h": [0.01, 0.015]}, seeds=[2], created="2026-01-03")
    _spec(tmp_path / "one", grid={"h": [0.01]}, seeds=[7])
    light.light_copy(tmp_path / "main", out)
    light.light_copy(tmp_path / "later", out)
    spec = R.read_json(out / R.SWEEP)
    assert spec["seeds"] == [0, 1, 2] and spec["created"] == "2026-01-02"
    light.light_copy(tmp_path / "one", out)
    assert R.read_json(out / R.SWEEP)["grid"] == {"h": [0.01, 0.015]}
    other = tmp_path / "other"
    other.mkdir()
    (other / R.SWEEP).write_text(json.dumps({"experiment": "fig4_13"}))
    _run(other, "speed=0.3", "done")
    with pytest.raises(SystemExit, match="fig4_12"):
        light.main([str(other), str(out)])
    assert not (out / "runs" / "speed=0.3").exists()  # refused before any run was copied


def test_models_of_keeps_only_those_settings_models(tmp_path):
    sweep, out = tmp_path / "sweep", tmp_path / "out"
    for setting in ("speed=0.3", "speed=alternating"):
        run = _run(sweep, setting, "done")
        (run / R.MODELS_DIR).mkdir()
        (run / R.MODELS_DIR / "trial_004_DS.npz").write_bytes(b"m")
    _load().main([str(sweep), str(out), "--final-models", "--models-of", "speed=0.3"])
    assert (out / "runs/speed=0.3/seed_000" / R.MODELS_DIR / "trial_004_DS.npz").exists()
    assert (out / "runs/speed=alternating/seed_000" / R.TRIALS).exists()
    assert not (out / "runs/speed=alternating/seed_000" / R.MODELS_DIR).exists()
