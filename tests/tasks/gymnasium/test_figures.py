"""Interactions-to-success tables and figures from recorded runs."""

import numpy as np

from trmbrl.lab import results as R
from trmbrl.lab.recorder import Recorder
from trmbrl.tasks.gymnasium import figures


def _fake_run(root, setting, seed, settle):
    run = root / f"{setting}_seed{seed}"
    rec = Recorder(run)
    R.atomic_write_json(run / R.CONFIG, {"experiment": "pendulum", "setting": setting,
                                         "seed": seed, "config": {}})
    for k, (ok, at) in enumerate(settle):
        rec.log_trial({"success": ok, "settle_at": at, "interactions": 30 + 200 * k,
                       "cost": 5.0 - k})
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
