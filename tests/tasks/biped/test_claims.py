"""The biped claims check (tasks/biped/claims.py) on synthetic run directories."""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy import stats

from trmbrl.tasks.biped import claims as C


def _run(
    root,
    name,
    seed,
    successes,
    *,
    space="energy",
    state="energy",
    holds="fixed",
    iterations=0,
    budget=480.0,
    **extra,
):
    """A run dir whose trials start every 30 s of samples with the given successes
    (``extra``: more config keys, e.g. ``terrain_max_height``)."""
    d = root / name / f"seed_{seed:03d}"
    d.mkdir(parents=True)
    config = {
        "space": space,
        "state": state,
        "holds": holds,
        "iterations": iterations,
        "start": "rest",
        "sample_budget_s": budget,
        **extra,
    }
    (d / "config.json").write_text(json.dumps({"config": config, "seed": seed, "experiment": "fig4_9"}))
    rows = [
        {"trial": i, "sample_time_start": 30.0 * i, "success": bool(s), "distance": 20.0 if s else 1.0}
        for i, s in enumerate(successes)
    ]
    pq.write_table(pa.Table.from_pylist(rows), d / "trials.parquet")
    return d


def test_methods_are_named_and_never_pool_other_holds(tmp_path):
    dirs = [
        _run(tmp_path, "a", 0, [0, 1]),
        _run(tmp_path, "b", 0, [0, 0], space="box"),
        _run(tmp_path, "c", 0, [0], space="none", holds="stride"),
        _run(tmp_path, "d", 0, [0], state="tde2", iterations=43),
        _run(tmp_path, "e", 0, [0], state="tde2", iterations=30),  # its default: same as 0
    ]
    groups = C.collect(dirs)
    labels = sorted(m.label for m in groups)
    assert labels == ["No pMPC (holds=stride)", "ours", "ours (TDE2)", "ours (TDE2, 43 it)", "standard pMPC"]


def test_the_longer_budget_run_of_a_seed_wins(tmp_path):
    short = _run(tmp_path, "dev", 3, [0, 0], budget=120.0)
    full = _run(tmp_path, "full", 3, [0, 0, 1, 1, 1])
    (runs,) = C.collect([short, full]).values()
    assert [r.path for r in runs] == [full]


def test_a_run_in_flight_is_left_out_with_a_warning(tmp_path):
    done = _run(tmp_path, "s", 0, [1, 1, 1, 1, 1])
    running = _run(tmp_path, "s", 1, [0])  # a sweep's run after its first trial
    (done / "meta.json").write_text(json.dumps({"status": "done"}))
    (running / "meta.json").write_text(json.dumps({"status": "running"}))
    with pytest.warns(UserWarning, match="seed_001.*'running'"):
        (runs,) = C.collect([done, running]).values()
    assert [r.path for r in runs] == [done]


def test_box_slower_is_a_paired_one_sided_wilcoxon_on_window_rates(tmp_path):
    rng = np.random.default_rng(0)
    dirs, ours_rates, box_rates = [], [], []
    for seed in range(8):
        o = rng.random(16) < 0.8
        b = rng.random(16) < 0.4
        dirs += [_run(tmp_path, "ours", seed, o), _run(tmp_path, "box", seed, b, space="box")]
        # trials start at 30 s steps: those in [120, 240) are trials 4..7
        ours_rates.append(o[4:8].mean())
        box_rates.append(b[4:8].mean())
    result = C.analyse(C.collect(dirs))
    first = result["claims"]["holds=fixed, start=rest"]["box_slower"][0]
    assert first["window_s"] == [120.0, 240.0]
    np.testing.assert_allclose(first["a"], ours_rates)
    np.testing.assert_allclose(first["b"], box_rates)
    d = np.array(ours_rates) - np.array(box_rates)
    expected = stats.wilcoxon(d[d != 0], alternative="greater").pvalue
    assert first["p"] == pytest.approx(expected)
    assert first["mean_diff"] == pytest.approx(d.mean())


def test_no_pmpc_and_the_90_percent_claim(tmp_path):
    dirs = [_run(tmp_path, "none", s, [0] * 10, space="none") for s in range(3)]
    dirs += [_run(tmp_path, "ours", s, [0, 0, 0, 0] + [1] * 30) for s in range(3)]
    result = C.analyse(C.collect(dirs))
    c = result["claims"]["holds=fixed, start=rest"]
    assert c["no_pmpc_fails"]["holds"] and (c["no_pmpc_fails"]["k"], c["no_pmpc_fails"]["n"]) == (0, 30)
    after = c["ours_after_120s"]
    assert (after["k"], after["n"]) == (90, 90)
    assert after["claim_holds"] and after["ci"][0] >= 0.9  # Wilson lower bound of 90/90 ≈ 0.96
    text = "\n".join(C.markdown(result))
    assert "does not hold" not in text and "holds." in text


def test_a_single_success_breaks_no_pmpc_fails(tmp_path):
    dirs = [_run(tmp_path, "none", 0, [0, 0, 1], space="none")]
    c = C.analyse(C.collect(dirs))["claims"]["holds=fixed, start=rest"]
    assert not c["no_pmpc_fails"]["holds"]


def test_the_bars_figure_keeps_only_stages_with_trials(tmp_path):
    from trmbrl.tasks.biped import figures

    dirs = [_run(tmp_path, "ours", 0, [0, 0, 1, 1]), _run(tmp_path, "none", 0, [0, 0], space="none")]
    result = C.analyse(C.collect(dirs))
    assert figures._stages(result["methods"]) == [(0.0, 30.0), (30.0, 60.0), (60.0, 120.0)]
    (path,) = figures.draw(result, tmp_path / "fig")  # one context: one figure
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bins = result["methods"]["ours"]["bins"]
    assert bins[2]["n"] == 2 and bins[2]["distance_mean"] == 20.0 and bins[2]["distance_sem"] == 0.0


def test_fig4_7_and_fig4_9_are_drawn_apart_with_their_own_methods(tmp_path):
    from trmbrl.tasks.biped import figures

    dirs = [
        _run(tmp_path, "ours", 0, [0, 1]),
        _run(tmp_path, "box", 0, [0, 0], space="box"),
        _run(tmp_path, "none", 0, [1, 0], space="none"),
        _run(tmp_path, "tde2", 0, [0, 0], state="tde2"),
        _run(tmp_path, "std43", 0, [0, 1], state="standard", iterations=43),
    ]
    result = C.analyse(C.collect(dirs))
    shown = figures.split_figures(result["methods"])
    assert sorted(shown["Fig. 4.9"]) == ["No pMPC", "ours", "standard pMPC"]
    assert sorted(shown["Fig. 4.7"]) == ["ours (TDE2)", "ours (energy-9)", "ours (standard-16, 43 it)"]
    paths = figures.draw(result, tmp_path / "fig")
    assert [p.name for p in paths] == [
        "success_bars_holds-fixed_start-rest.png",
        "fig4_7_success_bars_holds-fixed_start-rest.png",
    ]
    # Fig. 4.9 alone (no second state): no Fig. 4.7
    assert list(figures.split_figures({k: result["methods"][k] for k in shown["Fig. 4.9"]})) == ["Fig. 4.9"]
    # the states alone (a Fig. 4.7 sweep): no Fig. 4.9 of ours alone
    states = {k: m for k, m in result["methods"].items() if m["space"] == "energy"}
    assert list(figures.split_figures(states)) == ["Fig. 4.7"]


def test_ours_against_no_pmpc_is_paired_by_seed(tmp_path):
    dirs = []
    for seed in range(4):
        dirs.append(_run(tmp_path, "ours", seed, [0] * 4 + [1, 1, 1, seed % 2]))
        dirs.append(_run(tmp_path, "none", seed, [0] * 4 + [1, 0, 0, 0], space="none"))
    c = C.analyse(C.collect(dirs))["claims"]["holds=fixed, start=rest"]["ours_beats_no_pmpc"]
    assert c["seeds"] == [0, 1, 2, 3]
    np.testing.assert_allclose(c["a"], [0.75, 1.0, 0.75, 1.0])
    np.testing.assert_allclose(c["b"], [0.25] * 4)
    assert c["p"] == pytest.approx(stats.wilcoxon([0.5, 0.75, 0.5, 0.75], alternative="greater").pvalue)


def test_a_single_seed_pair_is_reported_as_no_test_not_nan(tmp_path):
    ours = _run(tmp_path, "ours", 0, [0] * 4 + [1, 1])
    dirs = [ours, _run(tmp_path, "tde2", 0, [0] * 4 + [1, 0], state="tde2")]
    result, lines = C.check(dirs)
    r = result["claims"]["holds=fixed, start=rest"]["energy_vs_tde2"]
    assert r["seeds"] == [0] and r["mean_diff"] == pytest.approx(0.5)
    (line,) = [x for x in lines if "energy vs TDE2" in x]
    assert "no test" in line and "nan" not in line


def test_the_equal_iterations_control_pairs_every_state_at_the_same_count(tmp_path):
    """At 25 iterations (the standard state's own budget) the control pairs energy@25 with
    the standard state's default runs and with TDE2@25; the default comparison stays."""
    from trmbrl.tasks.biped import figures

    dirs = []
    for seed in range(3):
        dirs += [
            _run(tmp_path, "ours", seed, [0] * 4 + [1, 1, 1, 1]),
            _run(tmp_path, "ours25", seed, [0] * 4 + [1, 0, 0, seed % 2], iterations=25),
            _run(tmp_path, "std", seed, [0] * 4 + [1, 1, 0, 0], state="standard"),
            _run(tmp_path, "tde2", seed, [0] * 4 + [1, 1, 1, 0], state="tde2"),
            _run(tmp_path, "tde2_25", seed, [0] * 4 + [0, 0, 0, 0], state="tde2", iterations=25),
        ]
    result = C.analyse(C.collect(dirs))
    c = result["claims"]["holds=fixed, start=rest"]
    assert sorted(k for k in c if k.startswith("energy_vs_")) == [
        "energy_vs_standard",
        "energy_vs_standard_25it",
        "energy_vs_tde2",
        "energy_vs_tde2_25it",
    ]
    # energy@25 (rates 0.25, 0.25, 0.5) against the standard state's default runs (0.5 each)
    np.testing.assert_allclose(c["energy_vs_standard_25it"]["a"], [0.25, 0.5, 0.25])
    np.testing.assert_allclose(c["energy_vs_standard_25it"]["b"], [0.5, 0.5, 0.5])
    np.testing.assert_allclose(c["energy_vs_tde2_25it"]["b"], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(c["energy_vs_standard"]["a"], [1.0, 1.0, 1.0])
    # the compute effect within a state: energy@25 and TDE2@25 against their own budgets;
    # the standard state's own budget is 25, so it has no such pair
    assert sorted(k for k in c if k.endswith("_vs_own")) == ["energy_25it_vs_own", "tde2_25it_vs_own"]
    own = c["energy_25it_vs_own"]
    np.testing.assert_allclose(own["a"], [0.25, 0.5, 0.25])
    np.testing.assert_allclose(own["b"], [1.0, 1.0, 1.0])
    assert own["p"] == pytest.approx(stats.wilcoxon([-0.75, -0.5, -0.75]).pvalue)
    np.testing.assert_allclose(c["tde2_25it_vs_own"]["b"], [0.75, 0.75, 0.75])
    text = "\n".join(C.markdown(result))
    assert "energy at 25 against its own 43 iterations" in text
    assert "TDE2 at 25 against its own 30 iterations" in text
    assert "energy vs standard-16, both at 25 iterations" in text
    assert "energy vs TDE2, both at 25 iterations" in text
    shown = figures.split_figures(result["methods"])
    assert sorted(shown["Fig. 4.7"]) == [
        "ours (TDE2)",
        "ours (TDE2, 25 it)",
        "ours (energy-9)",
        "ours (energy-9, 25 it)",
        "ours (standard-16)",
    ]
