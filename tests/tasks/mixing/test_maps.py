"""Fig. 3.8 maps: settings (1)-(6) found from run configs, one shared scale per row."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from trmbrl.lab import results as R
from trmbrl.tasks.mixing import maps


def test_thesis_numbers_follow_lines_536_552():
    assert maps.thesis_number(None, None) == 1
    assert maps.thesis_number(None, 6.0) == 2 and maps.thesis_number(None, 9) == 3
    assert maps.thesis_number(6, None) == 4 and maps.thesis_number(9.0, None) == 5
    assert maps.thesis_number(6.0, 6.0) == 6
    assert maps.thesis_number(9.0, 9.0) is None and maps.thesis_number(6.0, 9.0) is None
    assert "(6) ours" in maps.setting_label(6) and "ln α_t = 0 (off)" in maps.setting_label(4)


def _run(tmp_path, name, config, tip, force, speed):
    run = tmp_path / name
    R.atomic_write_json(run / R.CONFIG, {"config": config, "experiment": "fig3_8", "seed": 0})
    table = pa.table({"tip_0": tip[:, 0], "tip_1": tip[:, 1], "stick_force": force, "tip_speed": speed})
    R.atomic_write_parquet(run / "steps" / "trial_000.parquet", table)
    return run


def test_collect_groups_runs_by_thesis_setting_and_skips_others(tmp_path):
    rng = np.random.default_rng(0)
    tip = np.array([0.40, 0.20]) + 0.05 * rng.uniform(-1, 1, size=(30, 2))
    runs = [
        _run(
            tmp_path,
            "a",
            {"space": "uncertainty", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
            tip,
            np.ones(30),
            np.ones(30),
        ),
        _run(
            tmp_path,
            "b",
            {"space": "uncertainty", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
            tip,
            2 * np.ones(30),
            np.ones(30),
        ),
        _run(
            tmp_path,
            "c",
            {"space": "fixed", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
            tip,
            np.ones(30),
            np.ones(30),
        ),
        _run(
            tmp_path,
            "d",
            {"space": "uncertainty", "ln_alpha_s": 9.0, "ln_alpha_t": 9.0},
            tip,
            np.ones(30),
            np.ones(30),
        ),
        _run(
            tmp_path,
            "e",
            {"space": "linear", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
            tip,
            np.ones(30),
            np.ones(30),
        ),
    ]
    data = maps.collect(runs)
    assert sorted(data) == [1, 6]  # fixed is (1); {9, 9} and linear changing are not in Fig. 3.8
    assert data[6]["tip"].shape == (60, 2) and data[6]["stick_force"].max() == 2.0
    path = maps.draw_fig3_8(data, tmp_path / "fig")
    assert path.name == "fig3_8_maps.png" and path.stat().st_size > 10_000


def test_no_data_draws_nothing(tmp_path):
    assert maps.draw_fig3_8({}, tmp_path) is None
    with pytest.raises(KeyError):
        maps.setting_label(7)


def test_the_fig3_8_hook_writes_the_maps_next_to_the_report(tmp_path, monkeypatch):
    import trmbrl.tasks.mixing.claims as claims

    monkeypatch.setattr(claims, "report_section", lambda groups: (["## claims"], {"n": len(groups)}))
    tip = np.array([0.40, 0.20]) + np.zeros((5, 2))
    run = _run(tmp_path, "runs/x/seed_000", {"space": "fixed"}, tip, np.ones(5), np.ones(5))
    lines, result = maps.report_section({"x": [run]})
    assert result == {"n": 1} and lines[0] == "## claims"
    assert any("fig3_8_maps.png" in line for line in lines)
    assert (tmp_path / "runs/x/seed_000/figures/fig3_8_maps.png").exists()
