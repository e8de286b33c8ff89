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


def test_no_pmpc_runs_save_the_arrays_the_gait_logs_read(tmp_path):
    """No pMPC runs saved no arrays, so the logs could not set u* alone's gait beside ours."""
    import dataclasses

    from trmbrl.lab import results as R
    from trmbrl.lab.recorder import Recorder
    from trmbrl.tasks.biped.experiments import run_biped
    from trmbrl.tasks.biped.robustness import SpeedRunConfig

    base = SpeedRunConfig()
    cfg = SpeedRunConfig(
        space="none",
        speed="alternating",
        sample_budget_s=6.0,
        loop=dataclasses.replace(base.loop, max_steps=120),
    )
    run = tmp_path / "runs" / "speed=alternating,space=none" / "seed_000"
    run_biped(cfg, 0, Recorder(run))
    config = {"config": dataclasses.asdict(cfg), "seed": 0, "experiment": "fig4_13"}
    (run / "config.json").write_text(json.dumps(config))
    (run / "meta.json").write_text(json.dumps({"status": "done"}))
    trials = R.load_trials(run)
    for trial, steps in zip(trials["trial"], trials["steps"], strict=True):
        arrays = R.load_arrays(run, int(trial))
        assert arrays["info.energy"].shape == (steps, 4) and arrays["info.foot_clearance"].shape == (steps, 2)
        assert set(np.unique(arrays["info.phase"])) <= {DS, SS}
        # the alternating mode starts at v_p = 0.3: E* of Eq. 4.28 at 0.3 m/s
        assert arrays["info.target_energy"][0] == pytest.approx(target_energy(GaitParams(v_peak=0.3)))
        np.testing.assert_allclose(R.load_steps(run, int(trial))["energy_0"], arrays["info.energy"][:, 0])
        assert arrays["qpos"].shape == (steps, 11) and arrays["info.com_vel"].shape == (steps, 2)
        # qpos[0] is the hip's x: the trial's distance, as the trial table has it
        assert arrays["qpos"][-1, 0] == pytest.approx(trials["distance"][int(trial)], abs=1e-9)
    out = load_module(SCRIPTS / "biped_gait_logs.py").main([str(tmp_path), "--after", "0"])
    (r,) = out.values()
    assert r["reached"]["trials"] + r["failed"]["trials"] == len(trials["trial"])
    assert 0.0 < r["failed"]["median_ds_s"] < 1.0 and r["failed"]["median_swing_clearance_m"] > 0.0
    failures = load_module(SCRIPTS / "biped_failures.py").main([str(tmp_path), "--after", "0"])
    assert failures[next(iter(failures))]["by_reason"]["unknown"] == 0  # each end reason read from the arrays
