"""scripts/biped_model_error.py: the late trials' one-step 1ᵀE error per method and seed."""

import json

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from support import SCRIPTS, load_module


def _run(root, name, seed, errors, state="energy"):
    d = root / name / f"seed_{seed:03d}"
    d.mkdir(parents=True)
    config = {"space": "energy", "state": state, "holds": "fixed", "start": "rest", "sample_budget_s": 480.0}
    (d / "config.json").write_text(json.dumps({"config": config, "seed": seed, "experiment": "fig4_7"}))
    (d / "meta.json").write_text(json.dumps({"status": "done"}))
    rows = [
        {
            "trial": i,
            "sample_time_start": 60.0 * i,
            "success": False,
            "distance": 1.0,
            "exploration": i == 0,
            "energy_err_1step": e,
            "ds_share": 0.2,
            "plan_time_p50": 0.03,
        }
        for i, e in enumerate(errors)
    ]
    pq.write_table(pa.Table.from_pylist(rows), d / "trials.parquet")


def test_per_seed_medians_of_the_late_learnt_trials(tmp_path):
    # trials start at 0, 60, 120, 180, 240 s: only the last three are after 120 s
    _run(tmp_path, "e", 0, [9.0, 9.0, 0.5, 0.7, 0.9])
    _run(tmp_path, "e", 1, [9.0, 9.0, 0.2, float("nan"), 0.4])
    _run(tmp_path, "s", 0, [9.0, 9.0, 0.1, 0.1, 0.3], state="standard")
    out = load_module(SCRIPTS / "biped_model_error.py").main([str(tmp_path), "--out", str(tmp_path / "out")])
    ours = out["ours"]
    assert ours["seeds"] == [0, 1]
    assert ours["per_seed"][0]["energy_err_1step_median_J"] == pytest.approx(0.7)
    assert ours["per_seed"][1]["energy_err_1step_median_J"] == pytest.approx(0.3)
    assert ours["energy_err_1step_J"] == pytest.approx({"median": 0.5, "min": 0.3, "max": 0.7})
    assert out["ours (standard-16)"]["energy_err_1step_J"]["median"] == pytest.approx(0.1)
    saved = json.loads((tmp_path / "out" / "model_error.json").read_text())
    assert saved["after_s"] == 120.0 and set(saved["methods"]) == {"ours", "ours (standard-16)"}
