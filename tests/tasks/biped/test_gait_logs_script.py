"""scripts/biped_gait_logs.py: phase timings, DS-end energy error and swing clearance per walk."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from support import SCRIPTS, load_module
from trmbrl.tasks.biped.gait import GaitParams, target_energy
from trmbrl.tasks.biped.phases import DS, SS

E_STAR_07 = target_energy(GaitParams(v_peak=0.7))


def _arrays(ds_end_total: float, swing_peak: float) -> dict:
    """DS 4 steps, SS 6 steps, DS 4, SS 6: each DS ends at 1ᵀE = ds_end_total."""
    phase = np.array([DS] * 4 + [SS] * 6 + [DS] * 4 + [SS] * 6)
    energy = np.zeros((20, 4))
    energy[:, 0] = E_STAR_07 - 5.0
    energy[[3, 13], 0] = ds_end_total
    clearance = np.zeros((20, 2))
    clearance[4:10, 1] = np.linspace(0.0, swing_peak, 6)  # the right foot swings first
    clearance[14:20, 0] = np.linspace(0.0, swing_peak / 2, 6)
    return {"info.phase": phase, "info.energy": energy, "info.foot_clearance": clearance}


def test_each_walk_is_read_from_its_arrays(tmp_path, capsys):
    run = tmp_path / "speed=0.7" / "seed_000"
    (run / "arrays").mkdir(parents=True)
    config = {"space": "energy", "state": "energy", "speed": "0.7", "goal_distance": 30.0}
    (run / "config.json").write_text(json.dumps({"config": config, "seed": 0, "experiment": "fig4_13"}))
    (run / "meta.json").write_text(json.dumps({"status": "done"}))
    rows = [
        {"trial": 0, "sample_time_start": 0.0, "success": False, "distance": 0.5, "exploration": True},
        {"trial": 1, "sample_time_start": 130.0, "success": True, "distance": 30.0, "exploration": False},
        {"trial": 2, "sample_time_start": 160.0, "success": False, "distance": 4.0, "exploration": False},
    ]
    pq.write_table(pa.Table.from_pylist(rows), run / "trials.parquet")
    np.savez(run / "arrays" / "trial_001.npz", **_arrays(E_STAR_07 + 0.5, 0.08))
    np.savez(run / "arrays" / "trial_002.npz", **_arrays(E_STAR_07 - 2.0, 0.02))
    out = load_module(SCRIPTS / "biped_gait_logs.py").main([str(tmp_path), "--out", str(tmp_path / "out")])
    (r,) = out.values()
    reached, failed = r["reached"], r["failed"]
    assert (reached["trials"], failed["trials"]) == (1, 1)  # the exploration trial is left out
    assert reached["median_ds_s"] == pytest.approx(0.1) and reached["median_ss_s"] == pytest.approx(0.15)
    assert reached["median_ds_end_energy_error_J"] == pytest.approx(0.5)  # E* of v_p = 0.7
    assert failed["median_ds_end_energy_error_J"] == pytest.approx(2.0)
    assert reached["median_ds_end_energy_excess_J"] == pytest.approx(0.5)  # above E*
    assert failed["median_ds_end_energy_excess_J"] == pytest.approx(-2.0)  # short of it
    # the swing peaks of the two SS: 0.08 and 0.04 -> median 0.06
    assert reached["median_swing_clearance_m"] == pytest.approx(0.06)
    assert failed["median_swing_clearance_m"] == pytest.approx(0.015)
    assert json.loads((tmp_path / "out" / "gait_logs.json").read_text())["after_s"] == 120.0
    printed = capsys.readouterr().out
    assert "[s]" in printed and "[mm]" in printed  # the units are not eaten as rich markup
