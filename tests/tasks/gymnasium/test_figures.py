"""Interactions-to-success tables and figures from recorded runs."""

import numpy as np

from trmbrl.lab import results as R
from trmbrl.lab.recorder import Recorder
from trmbrl.tasks.gymnasium import figures


def _fake_run(root, setting, seed, settle):
    run = root / f"{setting}_seed{seed}"
    rec = Recorder(run)
    R.atomic_write_json(
        run / R.CONFIG, {"experiment": "pendulum", "setting": setting, "seed": seed, "config": {}}
    )
    for k, (ok, at) in enumerate(settle):
        rec.log_trial({"success": ok, "settle_at": at, "interactions": 30 + 200 * k, "cost": 5.0 - k})
    rec.flush()


def test_interactions_to_success_per_seed_and_peer_count(tmp_path):
    _fake_run(tmp_path, "box", 0, [(False, np.nan), (True, 91.0)])
    _fake_run(tmp_path, "box", 1, [(False, np.nan), (False, np.nan), (True, 300.0)])
    _fake_run(tmp_path, "box", 2, [(False, np.nan)])
    groups = figures.gather(tmp_path)
    table = figures.summarise(groups, peer=100)
    row = table["box"]
    assert row["interactions_to_success"][0] == 91.0 and row["interactions_to_success"][1] == 300.0
    assert np.isnan(row["interactions_to_success"][2])
    assert (row["seeds"], row["solved"], row["within_peer"], row["median"]) == (3, 2, 1, 195.5)
    out = tmp_path / "fig"
    out.mkdir()
    assert figures.draw(groups, 100, out, title="t").stat().st_size > 0
    md = figures.write_table(table, 100, out, "t").read_text()
    assert "| box | 2/3 | 1/3 | 195.5 |" in md


def test_model_error_is_the_rms_of_the_logged_one_step_prediction(tmp_path):
    rec = Recorder(tmp_path)
    rng = np.random.default_rng(0)
    nxt, pred = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    var = np.full((20, 3), 0.04)
    rec.log_trial(
        {"success": False},
        arrays={
            "exploration": np.asarray(True),
            "next_states": nxt,
            "predicted_mean": pred,
            "predicted_var": var,
        },
    )
    rec.log_trial(
        {"success": False},
        arrays={
            "exploration": np.asarray(False),
            "next_states": nxt,
            "predicted_mean": pred,
            "predicted_var": var,
        },
    )
    rec.flush()
    rows = figures.model_error(tmp_path)
    assert [r["trial"] for r in rows] == [1]  # the exploration trial has no model
    expect = [np.sqrt(np.mean((pred[:, i] - nxt[:, i]) ** 2)) for i in range(3)]
    np.testing.assert_allclose(rows[0]["rms"], expect)
    np.testing.assert_allclose(rows[0]["std"], 0.2)
