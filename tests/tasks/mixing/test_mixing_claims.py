"""The mixing-claims analysis against independent computations on synthetic runs."""

from __future__ import annotations

import itertools

import numpy as np
import pyarrow as pa
import pytest

from trmbrl.lab import results as R
from trmbrl.tasks.mixing import claims as C


def _write_run(root, name, config, seed, trials, steps=None):
    run = root / name / f"seed_{seed}"
    R.atomic_write_json(
        run / R.CONFIG,
        {"config": config, "seed": seed, "experiment": "fig3_7", "setting": name, "overrides": {}},
    )
    R.atomic_write_parquet(
        run / R.TRIALS, pa.table({"trial": np.arange(len(trials["tracking_error"])), **trials})
    )
    if steps is not None:
        R.atomic_write_parquet(run / R.STEPS_DIR / "trial_000.parquet", pa.table(steps))
    return run


def _sweep(tmp_path, n_seeds=8, shift=-2.0, seed=0):
    rng = np.random.default_rng(seed)
    runs = {"fixed": [], "ours(6,6)": [], "linear(6,6)": []}
    configs = {
        "fixed": {"space": "fixed", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
        "ours(6,6)": {"space": "uncertainty", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
        "linear(6,6)": {"space": "linear", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
    }
    for s in range(n_seeds):
        base = 30 + rng.normal(0, 3, 12)
        for label, cfg in configs.items():
            force = base + (shift if label == "ours(6,6)" else 0.0) + rng.normal(0, 1, 12)
            err = np.linspace(0.06, 0.01, 12) + (0.05 if label == "linear(6,6)" and s < 3 else 0)
            runs[label].append(
                _write_run(
                    tmp_path,
                    label.replace("(", "_").replace(")", "").replace(",", "_"),
                    cfg,
                    s,
                    {"tracking_error": err, "force_top5": force},
                )
            )
    return runs


def _exact_wilcoxon_less(d):
    """P(W+ <= observed) under the sign-flip null, by enumerating all 2^n flips."""
    ranks = np.argsort(np.argsort(np.abs(d))) + 1.0
    observed = ranks[d > 0].sum()
    flips = np.array(list(itertools.product([0, 1], repeat=len(d))), dtype=bool)
    return float(np.mean((flips * ranks).sum(axis=1) <= observed))


def test_labels_treat_zero_alphas_as_fixed():
    assert C.method_label({"space": "uncertainty", "ln_alpha_s": None, "ln_alpha_t": None}) == "fixed"
    assert C.method_label({"space": "fixed", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0}) == "fixed"
    assert C.method_label({"space": "uncertainty", "ln_alpha_s": None, "ln_alpha_t": 9.0}) == "ours(-,9)"
    assert C.method_label({"space": "linear", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0}) == "linear(6,6)"


def test_force_comparison_matches_an_exact_sign_flip_test_and_direct_statistics(tmp_path):
    runs = _sweep(tmp_path)
    groups = C.collect([r for rs in runs.values() for r in rs])
    res = C.force_comparison(groups["ours(6,6)"], groups["fixed"])
    ours = np.array([R.load_trials(r)["force_top5"].mean() for r in runs["ours(6,6)"]])
    fixed = np.array([R.load_trials(r)["force_top5"].mean() for r in runs["fixed"]])
    d = ours - fixed
    assert res["pairs"] == 8
    np.testing.assert_allclose(res["diff_mean"], d.mean())
    np.testing.assert_allclose(res["cohen_dz"], d.mean() / d.std(ddof=1))
    np.testing.assert_allclose(res["relative"], d.mean() / fixed.mean())
    np.testing.assert_allclose(res["wilcoxon_p_one_sided"], _exact_wilcoxon_less(d))
    per_trial = np.mean(
        [
            R.load_trials(a)["force_top5"] - R.load_trials(b)["force_top5"]
            for a, b in zip(runs["ours(6,6)"], runs["fixed"])
        ],
        axis=0,
    )
    np.testing.assert_allclose(res["diff_by_trial"], per_trial)
    np.testing.assert_allclose(np.mean(res["diff_by_trial"]), d.mean())
    assert res["wilcoxon_p_one_sided"] < 0.05  # a 2 N shift against 1 N noise is found
    # no effect: the p-value is not small
    null = _sweep(tmp_path / "null", shift=0.0, seed=3)
    g0 = C.collect([r for rs in null.values() for r in rs])
    assert C.force_comparison(g0["ours(6,6)"], g0["fixed"])["wilcoxon_p_one_sided"] > 0.05


def test_learning_rate_and_spread_match_direct_counts(tmp_path):
    runs = _sweep(tmp_path)
    groups = C.collect([r for rs in runs.values() for r in rs])
    # linear's first 3 seeds are 5 cm worse: 0.06 + 0.05 ... first below 2 cm only late
    errs = [R.load_trials(r)["tracking_error"] for r in runs["linear(6,6)"]]
    expected = sum(bool(np.any(e[:8] < 0.02)) for e in errs)
    lin = C.learning(groups["linear(6,6)"])
    assert lin["learned_by_8"] == expected and lin["seeds"] == 8
    assert C.learning(groups["fixed"])["learned_by_8"] == sum(
        bool(np.any(R.load_trials(r)["tracking_error"][:8] < 0.02)) for r in runs["fixed"]
    )
    spread = C.spread_comparison(groups["ours(6,6)"], groups["linear(6,6)"])
    for t in C.LATE_TRIALS:
        want = np.std([R.load_trials(r)["force_top5"][t - 1] for r in runs["ours(6,6)"]], ddof=1)
        np.testing.assert_allclose(spread["sd_ours"][t], want)
    assert 0.0 <= spread["brown_forsythe_p"] <= 1.0


def test_novel_entry_speed_takes_the_first_visit_of_each_cell():
    xy = np.array([[0.001, 0.001], [0.004, 0.002], [0.015, 0.001], [0.002, 0.003], [0.025, 0.0]])
    speed = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    np.testing.assert_array_equal(C.novel_entry_speeds(xy, speed), [1.0, 3.0, 5.0])


def test_report_section_lists_every_present_claim(tmp_path):
    runs = _sweep(tmp_path)
    steps = {
        "tip_0": np.array([0.0, 0.02]),
        "tip_1": np.array([0.0, 0.0]),
        "tip_speed": np.array([0.1, 0.3]),
        "stick_force": np.array([5.0, 9.0]),
    }
    extra = _write_run(
        tmp_path,
        "ours_9_6",
        {"space": "uncertainty", "ln_alpha_s": 9.0, "ln_alpha_t": 6.0},
        0,
        {"tracking_error": np.full(12, 0.05), "force_top5": np.full(12, 20.0)},
        steps,
    )
    lines, data = C.report_section({"a": [r for rs in runs.values() for r in rs] + [extra]})
    text = "\n".join(lines)
    assert "| ours(9,6) | 1 | 0 | 0 %" in text
    assert "one-sided Wilcoxon p" in text and "Brown-Forsythe" in text
    assert data["roles"]["ours(9,6)"]["entry_speed_mean"] == pytest.approx(0.2)
    assert data["roles"]["ours(9,6)"]["force_max"] == 9.0


def test_runs_of_two_scenes_are_analysed_apart_never_pooled(tmp_path):
    """A bowl sweep next to a cylinder sweep: each scene's claims use its own runs only, and
    equal the claims of that scene analysed alone."""
    cyl = _sweep(tmp_path / "cyl", n_seeds=4, shift=-2.0, seed=1)
    bowl_dirs = _sweep(tmp_path / "bowl", n_seeds=4, shift=+3.0, seed=2)
    for runs in bowl_dirs.values():  # mark them as bowl runs with per-trial piles
        for run in runs:
            cfg = R.read_json(run / R.CONFIG)
            cfg["config"] |= {"scene": "bowl", "particle_reset": "per_trial"}
            R.atomic_write_json(run / R.CONFIG, cfg)
    assert (
        C.method_label({"space": "fixed", "scene": "bowl", "particle_reset": "per_trial"})
        == "fixed@bowl+per_trial"
    )
    every = [p for runs in (*cyl.values(), *bowl_dirs.values()) for p in runs]
    both = C.analyse(C.collect(every))
    alone_cyl = C.analyse(C.collect([p for runs in cyl.values() for p in runs]))
    alone_bowl = C.analyse(C.collect([p for runs in bowl_dirs.values() for p in runs]))
    assert set(both["learning"]) == {"fixed", "ours(6,6)", "linear(6,6)"}
    assert both["force_ours66_vs_fixed"] == alone_cyl["force_ours66_vs_fixed"]
    assert (
        both["scenes"]["@bowl+per_trial"]["force_ours66_vs_fixed"]
        == (alone_bowl["scenes"]["@bowl+per_trial"]["force_ours66_vs_fixed"])
    )
    assert (
        both["force_ours66_vs_fixed"]["diff_mean"]
        < 0
        < both["scenes"]["@bowl+per_trial"]["force_ours66_vs_fixed"]["diff_mean"]
    )
    assert any(line.startswith("### Runs @bowl+per_trial") for line in C.markdown(both))
    assert "### Runs on the default scene (tall cylinder)" in C.markdown(both)
    # a bowl-only sweep: no empty default-scene table before the bowl's
    bowl_only = C.markdown(alone_bowl)
    assert sum(line.startswith("| method | seeds |") for line in bowl_only) == 1
    assert not any("default scene" in line for line in bowl_only)


def test_roles_average_over_seeds_and_pair_with_fixed(tmp_path):
    """Fig. 3.8's numbers over several seeds: the means, SDs and the paired comparison with
    fixed, against values computed by hand from the synthetic steps."""
    from scipy import stats

    configs = {
        "fixed": {"space": "fixed", "ln_alpha_s": 6.0, "ln_alpha_t": 6.0},
        "ours(-,6)": {"space": "uncertainty", "ln_alpha_s": None, "ln_alpha_t": 6.0},
    }
    trials = {"tracking_error": np.full(12, 0.01), "force_top5": np.full(12, 5.0)}
    speeds = {"fixed": [0.30, 0.40, 0.50, 0.60], "ours(-,6)": [0.20, 0.41, 0.30, 0.35]}
    forces = {"fixed": [20.0, 30.0, 25.0, 40.0], "ours(-,6)": [10.0, 31.0, 20.0, 30.0]}
    dirs = []
    for label, cfg in configs.items():
        for seed in range(4):
            steps = {  # two steps in two new cells: entry speeds v and 0.1
                "tip_0": np.array([0.0, 0.05]),
                "tip_1": np.array([0.0, 0.0]),
                "tip_speed": np.array([speeds[label][seed], 0.1]),
                "stick_force": np.array([1.0, forces[label][seed]]),
            }
            name = {"fixed": "fixed", "ours(-,6)": "ours_none_6"}[label]
            dirs.append(_write_run(tmp_path, name, cfg, seed, trials, steps))
    result = C.analyse(C.collect(dirs))
    ours = result["roles"]["ours(-,6)"]
    entry = (np.array(speeds["ours(-,6)"]) + 0.1) / 2
    assert ours["seeds"] == 4 and ours["novel_cells"] == 2
    assert ours["entry_speed_mean"] == pytest.approx(entry.mean())
    assert ours["entry_speed_mean_sd"] == pytest.approx(entry.std(ddof=1))
    assert ours["force_max"] == pytest.approx(np.mean(forces["ours(-,6)"]))
    vs = result["roles_vs_fixed"]["ours(-,6)"]
    d_force = np.array(forces["ours(-,6)"]) - np.array(forces["fixed"])
    assert vs["pairs"] == 4
    assert vs["force_max_diff"] == pytest.approx(d_force.mean())
    assert vs["force_max_lower_share"] == 0.75
    assert vs["force_max_wilcoxon_p"] == pytest.approx(stats.wilcoxon(d_force).pvalue)
    assert "fixed" not in result["roles_vs_fixed"]
    assert any(line.startswith("| ours(-,6) | 4 |") for line in C.markdown(result))


def test_roles_leave_out_the_shared_exploration_trial(tmp_path):
    """Trial 1 (index 0) explores with the seed's random controls in every setting: its
    cells count as visited, but its entry speeds and forces are not the setting's."""
    steps = {
        "trial": np.array([0, 0, 1, 1]),
        "tip_0": np.array([0.0, 0.05, 0.0, 0.10]),  # trial 1 revisits cell 0, then a new one
        "tip_1": np.zeros(4),
        "tip_speed": np.array([0.9, 0.8, 0.5, 0.2]),
        "stick_force": np.array([100.0, 90.0, 10.0, 12.0]),
    }
    run = _write_run(
        tmp_path,
        "fixed",
        {"space": "fixed"},
        0,
        {"tracking_error": np.full(12, 0.01), "force_top5": np.full(12, 5.0)},
        steps,
    )
    r = C.analyse(C.collect([run]))["roles"]["fixed"]
    assert r["novel_cells"] == 1 and r["entry_speed_mean"] == pytest.approx(0.2)
    assert r["force_max"] == 12.0
