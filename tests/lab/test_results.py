"""Results layout: atomic writes, the recorder's files, loaders, fingerprints."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest

from trmbrl.errors import ShapeError, TrmbrlError
from trmbrl.lab import results as R
from trmbrl.lab.demo_quadratic import QuadraticModel
from trmbrl.lab.recorder import NullRecorder, Recorder


def test_atomic_write_failure_keeps_old_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "x.json"
    R.atomic_write_json(path, {"a": 1})
    with pytest.raises(RuntimeError), R.atomic_path(path) as tmp:
        tmp.write_text("partial")
        raise RuntimeError("killed mid-write")
    assert R.read_json(path) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]


def test_json_accepts_numpy_values(tmp_path):
    R.atomic_write_json(tmp_path / "m.json", {"f": np.float32(0.5), "a": np.arange(3), "b": np.bool_(True)})
    assert R.read_json(tmp_path / "m.json") == {"f": 0.5, "a": [0, 1, 2], "b": True}


def test_write_result_writes_json_and_markdown_and_prints(tmp_path, capsys):
    path = R.write_result(tmp_path / "out", "claims", {"p": np.float64(0.25)}, ["# a", "| b |"])
    assert path == tmp_path / "out" / "claims.md"
    assert path.read_text() == "# a\n| b |\n"
    assert R.read_json(tmp_path / "out" / "claims.json") == {"p": 0.25}
    assert "| b |" in capsys.readouterr().out


def test_recorder_writes_the_layout(tmp_path):
    rec = Recorder(tmp_path / "run", table_every_s=0.0)
    model = QuadraticModel(coef=np.array([1.0, -0.2, 0.4, 0.05]))
    for trial in range(3):
        xy = np.arange(10.0).reshape(5, 2) + trial
        got = rec.log_trial(
            {"err": 0.1 * trial, "ok": trial > 0, "n": 5 * (trial + 1)},
            steps={"t": np.arange(5) * 0.1, "pos": xy},
            arrays={"qpos": xy, "dt": 0.1},
            model=model,
        )
        assert got == trial
    run = tmp_path / "run"
    trials = R.load_trials(run)
    np.testing.assert_array_equal(trials["trial"], [0, 1, 2])
    np.testing.assert_allclose(trials["err"], [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(trials["ok"], [False, True, True])
    steps = R.load_steps(run, trial=1)
    assert set(steps) == {"trial", "step", "t", "pos_0", "pos_1"}
    np.testing.assert_array_equal(steps["pos_1"], np.arange(1.0, 10.0, 2) + 1)
    assert len(R.load_steps(run)["step"]) == 15
    np.testing.assert_array_equal(R.load_arrays(run, 2)["qpos"], np.arange(10.0).reshape(5, 2) + 2)
    loaded = R.load_model(run, 2, QuadraticModel)
    np.testing.assert_array_equal(loaded.coef, model.coef)
    assert rec.model_class == "trmbrl.lab.demo_quadratic:QuadraticModel"
    assert pq.read_table(run / R.TRIALS).num_rows == 3
    assert not [p for p in run.rglob(".*")]  # no temporary files left behind


def test_per_phase_models_are_saved_and_load_back_exactly(tmp_path):
    rec = Recorder(tmp_path / "run", table_every_s=0.0)
    ds, ss = (
        QuadraticModel(coef=np.array([1.0, 2.0, 3.0, 4.0])),
        QuadraticModel(coef=np.array([-1.0, 0.5, 0, 9])),
    )
    rec.log_trial({"e": 0.0})
    rec.log_trial({"e": 1.0}, model={"DS": ds, "SS": ss})
    run = tmp_path / "run"
    assert sorted(p.name for p in (run / R.MODELS_DIR).iterdir()) == ["trial_001_DS.npz", "trial_001_SS.npz"]
    np.testing.assert_array_equal(R.load_model(run, 1, QuadraticModel, phase="DS").coef, ds.coef)
    np.testing.assert_array_equal(R.load_model(run, 1, QuadraticModel, phase="SS").coef, ss.coef)
    with pytest.raises(R.ResultsError, match="trial_001.npz does not exist"):
        R.load_model(run, 1, QuadraticModel)
    with pytest.raises(TrmbrlError, match="phase label '../x' cannot name a model file"):
        rec.log_trial({"e": 2.0}, model={"../x": ds})


def test_recorder_rejects_bad_metrics(tmp_path):
    rec = Recorder(tmp_path)
    with pytest.raises(ShapeError, match="'err' must be a real scalar"):
        rec.log_trial({"err": np.zeros(3)})
    with pytest.raises(ShapeError, match="'b' has 4 steps, the others have 5"):
        rec.log_trial({"e": 1.0}, steps={"a": np.zeros(5), "b": np.zeros(4)})
    with pytest.raises(TrmbrlError, match="no save"):
        rec.save_model(0, object())
    assert rec.n_trials == 0 and not (tmp_path / R.TRIALS).exists()


def test_trial_table_is_throttled_then_flushed(tmp_path):
    rec = Recorder(tmp_path, table_every_s=3600.0)
    for e in (1.0, 2.0, 3.0):
        rec.log_trial({"e": e})
    np.testing.assert_array_equal(R.load_trials(tmp_path)["e"], [1.0])  # the first, then none
    rec.flush()
    np.testing.assert_array_equal(R.load_trials(tmp_path)["e"], [1.0, 2.0, 3.0])


def test_callback_is_a_plain_function_for_learning_loops(tmp_path):
    rec = Recorder(tmp_path, table_every_s=0.0)
    on_trial = rec.callback  # what a learning loop receives
    on_trial(0, {"e": 1.0})
    on_trial(1, {"e": 0.5}, steps={"x": np.zeros(3)})
    with pytest.raises(TrmbrlError, match="expected trial 2"):
        on_trial(5, {"e": 0.1})
    np.testing.assert_allclose(R.load_trials(tmp_path)["e"], [1.0, 0.5])


def test_null_recorder_validates_but_writes_nothing(tmp_path):
    seen = []
    rec = NullRecorder(on_trial=lambda t, n, m: seen.append(t))
    rec.log_trial({"e": 1.0}, steps={"x": np.zeros(3)})
    assert seen == [0] and rec.trials == [{"trial": 0, "e": 1.0}]
    with pytest.raises(ShapeError):
        rec.log_trial({"e": [1.0, 2.0]})


def test_fingerprint_ignores_meta_times_but_not_data(tmp_path):
    for name in ("a", "b", "c"):
        run = tmp_path / name
        R.atomic_write_json(run / R.CONFIG, {"experiment": "e", "seed": 0, "config": {"k": 1}})
        R.atomic_write_json(run / R.META, {"status": "done", "start": name})
        Recorder(run).log_trial({"e": 1.0 if name != "c" else 1.5}, arrays={"q": np.ones(2)})
    assert R.fingerprint(tmp_path / "a") == R.fingerprint(tmp_path / "b")
    assert R.fingerprint(tmp_path / "a") != R.fingerprint(tmp_path / "c")
    # Wall-clock fields can be left out: then only they may differ.
    assert R.fingerprint(tmp_path / "a", ignore=("e",)) == R.fingerprint(tmp_path / "c", ignore=("e",))


def test_status_and_provenance(tmp_path):
    assert R.run_status(tmp_path) == "missing"
    R.atomic_write_json(tmp_path / R.META, {"status": "running"})
    assert R.run_status(tmp_path) == "running"
    prov = R.provenance()
    assert len(prov["git_sha"]) == 40 and "numpy" in prov["versions"] and prov["host"]


def test_provenance_records_the_xla_flags_that_change_a_seeds_numbers(monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
    monkeypatch.delenv("JAX_ENABLE_X64", raising=False)
    env = R.provenance()["numerics_env"]
    assert env["XLA_FLAGS"] == "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
    assert "JAX_ENABLE_X64" not in env


def test_finished_runs_keeps_done_runs_of_every_path_in_order(tmp_path):
    statuses = {"a/runs/x/seed_000": "done", "a/runs/x/seed_001": "running", "b/seed_002": "done"}
    statuses["a/runs/x/seed_003"] = "failed"
    for rel, status in statuses.items():
        (tmp_path / rel).mkdir(parents=True)
        R.atomic_write_json(tmp_path / rel / R.CONFIG, {"seed": 0})
        R.atomic_write_json(tmp_path / rel / R.META, {"status": status})
    (tmp_path / "a/runs/x/seed_004").mkdir()
    R.atomic_write_json(tmp_path / "a/runs/x/seed_004" / R.CONFIG, {"seed": 4})  # no meta yet
    found = R.finished_runs([tmp_path / "b", tmp_path / "a"])
    assert found == [tmp_path / "b/seed_002", tmp_path / "a/runs/x/seed_000"]


def test_newest_model_files_picks_the_newest_trial_by_number(tmp_path):
    """A name sort puts trial_1000 before trial_999: light_copy once kept trial 999's models."""
    assert R.newest_model_files(tmp_path) == (None, [])
    models = tmp_path / R.MODELS_DIR
    models.mkdir()
    newer = ("trial_999_DS.npz", "trial_999_SS.npz", "trial_1000_DS.npz", "trial_1000_SS.npz")
    for name in ("trial_008.npz", *newer):
        (models / name).write_bytes(b"m")
    trial, files = R.newest_model_files(tmp_path)
    assert trial == 1000 and [f.name for f in files] == ["trial_1000_DS.npz", "trial_1000_SS.npz"]
    for name in newer:
        (models / name).unlink()
    assert R.newest_model_files(tmp_path) == (8, [models / "trial_008.npz"])
