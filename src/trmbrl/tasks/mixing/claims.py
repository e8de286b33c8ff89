"""The thesis' mixing-task claims (§3.3.3, Figs. 3.6-3.8) checked on recorded runs.

Runs are grouped by method, whatever sweep they came from: ``fixed`` (α_s = α_t = 0, the
standard MBRL), ``linear(s,t)`` and ``ours(s,t)`` with s, t = ln α_s, ln α_t ("-": that
α is 0). Trials are numbered from 1 as in the thesis; trial 1 is random exploration,
identical for every method under a seed (exploration samples U), so methods are compared
*paired by seed*.

- **Learning** (Fig. 3.6, left): the share of seeds whose mean tracking error is below
  2 cm in some trial up to trial 8, with its Wilson 95 % interval.
- **Contact intensity** (Fig. 3.6, right): per seed, the top-5 % stick force averaged over
  trials 1-12; ours(6,6) against fixed by a one-sided Wilcoxon signed-rank test on the
  paired differences (exact for n <= 25), with the mean difference, its 95 % t-interval,
  the relative change and Cohen's d_z = mean(diff) / sd(diff).
- **Spread** (Fig. 3.7): the across-seed standard deviation of the top-5 % force in each
  late trial (8-12), ours(6,6) against linear(6,6), and a Brown-Forsythe test of equal
  variance on the seeds' late-trial means.
- **Roles** (Fig. 3.8): per method (its lowest seed), the stick-tip speed on entering a
  1 cm workspace cell not visited before in the run ("entry speed into novel areas"), and
  the maximum and top-1 % stick force over all trials.

``python -m trmbrl.tasks.mixing.claims DIR [DIR ...]`` merges the runs under the
given sweep directories and writes ``claims.md`` and ``claims.json``; ``trmbrl plot`` adds
the same section to a mixing sweep's ``report.md``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from trmbrl.lab import claims_cli
from trmbrl.lab import results as R
from trmbrl.lab.stats import wilson_interval

SUCCESS_M = 0.02
LEARN_BY_TRIAL = 8
LATE_TRIALS = (8, 9, 10, 11, 12)
NOVEL_CELL_M = 0.01


@dataclasses.dataclass(frozen=True)
class Run:
    """One recorded run: its seed, per-trial metrics and directory."""

    seed: int
    trials: dict
    path: Path


def method_label(config: dict) -> str:
    """``fixed``, ``linear(s,t)`` or ``ours(s,t)`` for a mixing run's config dict, with
    ``@bowl`` (``@scene``) and ``+per_trial`` appended for runs off the default scene, so that
    claims over runs of two scenes never pool them."""
    return _space_label(config) + _scene_suffix(config)


def _scene_suffix(config: dict) -> str:
    scene, reset = config.get("scene", "cylinder"), config.get("particle_reset", "same")
    return ("" if scene == "cylinder" else f"@{scene}") + ("" if reset == "same" else f"+{reset}")


def _space_label(config: dict) -> str:

    def ln(v):
        return "-" if v is None else f"{float(v):g}"

    s, t = config.get("ln_alpha_s"), config.get("ln_alpha_t")
    if config.get("space") == "fixed" or (config.get("space") == "uncertainty" and s is None and t is None):
        return "fixed"
    name = "ours" if config.get("space") == "uncertainty" else config.get("space", "?")
    return f"{name}({ln(s)},{ln(t)})"


def collect(run_dirs) -> dict[str, list[Run]]:
    """Group finished-or-running runs with trials by method; one run per (method, seed)."""
    groups: dict[str, dict[int, Run]] = {}
    for path in run_dirs:
        cfg = R.read_json(Path(path) / R.CONFIG)
        trials = R.load_trials(path)
        if not trials:
            continue
        label = method_label(cfg["config"])
        groups.setdefault(label, {}).setdefault(int(cfg["seed"]), Run(int(cfg["seed"]), trials, Path(path)))
    return {k: [v[s] for s in sorted(v)] for k, v in sorted(groups.items())}


def learning(runs: list[Run]) -> dict:
    """Share of seeds below 2 cm in some trial <= 8 (Wilson 95 %), and the trial-8 error."""
    hits = [bool(np.any(r.trials["tracking_error"][:LEARN_BY_TRIAL] < SUCCESS_M)) for r in runs]
    at8 = np.array(
        [
            r.trials["tracking_error"][LEARN_BY_TRIAL - 1]
            for r in runs
            if len(r.trials["tracking_error"]) >= LEARN_BY_TRIAL
        ]
    )
    lo, hi = wilson_interval(sum(hits), len(hits))
    return {
        "seeds": len(runs),
        "learned_by_8": int(sum(hits)),
        "rate": sum(hits) / len(hits),
        "rate_ci": [lo, hi],
        "error_trial8_mean_m": float(at8.mean()) if len(at8) else None,
    }


def _pairs(a: list[Run], b: list[Run]) -> list[tuple[Run, Run]]:
    by_seed = {r.seed: r for r in b}
    return [(r, by_seed[r.seed]) for r in a if r.seed in by_seed]


def _paired(a: list[Run], b: list[Run], metric: str, trials=None):
    """Per-seed means of ``metric`` (over ``trials``, 1-based; all if None), shape (pairs, 2)."""

    def score(run):
        v = np.asarray(run.trials[metric], dtype=np.float64)
        return float(np.mean(v if trials is None else v[[t - 1 for t in trials if t <= len(v)]]))

    pairs = _pairs(a, b)
    return np.array([[score(x), score(y)] for x, y in pairs]), [x.seed for x, _ in pairs]


def force_comparison(ours: list[Run], fixed: list[Run], metric: str = "force_top5") -> dict:
    """One-sided paired test that ``ours`` has the lower per-seed mean of ``metric``."""
    v, seeds = _paired(ours, fixed, metric)
    if len(v) < 2:
        return {"pairs": len(v)}
    from scipy import stats as st  # imported where used: it takes ~1 s

    d = v[:, 0] - v[:, 1]
    sd = d.std(ddof=1)
    wil = st.wilcoxon(d, alternative="less", method="exact" if len(d) <= 25 else "approx")
    half = st.t.ppf(0.975, len(d) - 1) * sd / math.sqrt(len(d))
    per_trial = [
        np.asarray(x.trials[metric], float) - np.asarray(y.trials[metric], float)
        for x, y in _pairs(ours, fixed)
    ]
    n_t = min(len(x) for x in per_trial)
    return {
        "pairs": len(d),
        "seeds": seeds,
        "diff_by_trial": np.mean([x[:n_t] for x in per_trial], axis=0).tolist(),
        "ours_mean": float(v[:, 0].mean()),
        "fixed_mean": float(v[:, 1].mean()),
        "diff_mean": float(d.mean()),
        "diff_ci95": [float(d.mean() - half), float(d.mean() + half)],
        "relative": float(d.mean() / v[:, 1].mean()),
        "cohen_dz": float(d.mean() / sd) if sd > 0 else float("nan"),
        "wilcoxon_p_one_sided": float(wil.pvalue),
        "paired_t_p_one_sided": float(st.ttest_rel(v[:, 0], v[:, 1], alternative="less").pvalue),
    }


def spread_comparison(ours: list[Run], linear: list[Run], metric: str = "force_top5") -> dict:
    """Across-seed SD of ``metric`` per late trial, and Brown-Forsythe on late-trial means."""

    def sd_per_trial(runs):
        out = {}
        for t in LATE_TRIALS:
            vals = [r.trials[metric][t - 1] for r in runs if len(r.trials[metric]) >= t]
            out[t] = float(np.std(vals, ddof=1)) if len(vals) > 1 else float("nan")
        return out

    so, sl = sd_per_trial(ours), sd_per_trial(linear)
    v, _ = _paired(ours, linear, metric, LATE_TRIALS)
    from scipy import stats as st

    bf = st.levene(v[:, 0], v[:, 1], center="median").pvalue if len(v) > 2 else float("nan")
    ratio = [so[t] / sl[t] for t in LATE_TRIALS if sl[t] > 0]
    return {
        "sd_ours": so,
        "sd_linear": sl,
        "sd_ratio_mean": float(np.mean(ratio)) if ratio else None,
        "late_mean_sd_ours": float(v[:, 0].std(ddof=1)) if len(v) > 1 else None,
        "late_mean_sd_linear": float(v[:, 1].std(ddof=1)) if len(v) > 1 else None,
        "brown_forsythe_p": float(bf),
    }


def novel_entry_speeds(
    tip_xy: np.ndarray, speed: np.ndarray, cell: float = NOVEL_CELL_M, counted: np.ndarray | None = None
) -> np.ndarray:
    """Tip speeds at the steps that enter a workspace cell for the first time (in order).
    ``counted`` (bool per step): only those steps' entries are returned; the others still
    mark their cells as visited (trial 1's exploration, which every setting of a seed shares)."""
    cells = np.floor(np.asarray(tip_xy, dtype=np.float64) / cell).astype(np.int64)
    speed = np.asarray(speed, dtype=np.float64)
    counted = np.ones(len(speed), bool) if counted is None else np.asarray(counted, bool)
    seen, out = set(), []
    for c, s, keep in zip(map(tuple, cells), speed, counted):
        if c not in seen:
            seen.add(c)
            if keep:
                out.append(s)
    return np.asarray(out)


_ROLE_KEYS = ("novel_cells", "entry_speed_mean", "entry_speed_p90", "force_max", "force_top1")


def _run_roles(run: Run) -> dict | None:
    """Fig. 3.8 numbers of one run's learnt trials (2-12), or None without step data."""
    steps = R.load_steps(run.path)
    if not {"tip_0", "tip_1", "tip_speed", "stick_force"} <= set(steps):
        return None
    # trial 1 (index 0) explores at random with the seed's controls in every setting: its
    # cells count as visited, its entries and forces are not the setting's
    learnt = np.asarray(steps["trial"]) >= 1 if "trial" in steps else np.ones(len(steps["tip_speed"]), bool)
    if not learnt.any():
        return None
    tip = np.column_stack([steps["tip_0"], steps["tip_1"]])
    entry = novel_entry_speeds(tip, steps["tip_speed"], counted=learnt)
    force = np.asarray(steps["stick_force"], dtype=np.float64)[learnt]
    top1 = np.sort(force)[-max(1, len(force) // 100) :]
    return {
        "seed": run.seed,
        "novel_cells": int(len(entry)),
        # NaN when the learnt trials entered no new cell
        "entry_speed_mean": float(entry.mean()) if entry.size else math.nan,
        "entry_speed_p90": float(np.percentile(entry, 90)) if entry.size else math.nan,
        "force_max": float(force.max()),
        "force_top1": float(top1.mean()),
    }


def roles(runs: list[Run]) -> dict:
    """Fig. 3.8 numbers, each the mean over the method's runs with step data (``seeds`` of
    them, ``per_seed`` listing each), with the across-seed SD as ``<key>_sd``."""
    per_seed = [r for r in map(_run_roles, runs) if r is not None]
    if not per_seed:
        return {}
    out: dict = {"seeds": len(per_seed), "per_seed": per_seed}
    for k in _ROLE_KEYS:
        v = np.array([r[k] for r in per_seed], dtype=np.float64)
        v = v[np.isfinite(v)]
        out[k] = float(v.mean()) if v.size else math.nan
        out[f"{k}_sd"] = float(v.std(ddof=1)) if v.size > 1 else 0.0
    return out


def roles_vs_fixed(roles_by_method: dict) -> dict:
    """Per method, its per-seed entry speed and max force minus fixed's (same seeds): the mean
    difference and a two-sided Wilcoxon p (Fig. 3.8's roles over several seeds)."""
    from scipy import stats as st

    fixed = {r["seed"]: r for r in roles_by_method.get("fixed", {}).get("per_seed", [])}
    out = {}
    for method, r in roles_by_method.items():
        pairs = [(s, fixed[s["seed"]]) for s in r["per_seed"] if s["seed"] in fixed]
        if method == "fixed" or len(pairs) < 2:
            continue
        row: dict = {"pairs": len(pairs)}
        for k in ("entry_speed_mean", "force_max"):
            d = np.array([a[k] - b[k] for a, b in pairs])
            d = d[np.isfinite(d)]
            if d.size == 0:  # no seed of either entered a new cell
                row.update({f"{k}_diff": math.nan, f"{k}_lower_share": math.nan, f"{k}_wilcoxon_p": math.nan})
                continue
            row[f"{k}_diff"] = float(d.mean())
            row[f"{k}_lower_share"] = float(np.mean(d < 0))
            row[f"{k}_wilcoxon_p"] = float(st.wilcoxon(d).pvalue) if np.any(d != 0) else 1.0
        out[method] = row
    return out


def split_scenes(groups: dict) -> dict[str, dict]:
    """{scene suffix ("" for the default scene): {method label without it: runs}}."""
    out: dict[str, dict] = {}
    for label, runs in groups.items():
        base = label.split("@")[0].split("+")[0]
        out.setdefault(label[len(base) :], {})[base] = runs
    return out


def analyse(groups: dict[str, list[Run]]) -> dict:
    """Every claim whose methods are present in ``groups``, per scene: the default scene's
    at the top level, any other's under ``"scenes"`` by its label suffix (``@bowl``...)."""
    by_scene = split_scenes(groups)
    out = _analyse_scene(by_scene.pop("", {}))
    if by_scene:
        out["scenes"] = {sfx: _analyse_scene(g) for sfx, g in sorted(by_scene.items())}
    return out


def _analyse_scene(groups: dict[str, list[Run]]) -> dict:
    out: dict = {"learning": {k: learning(v) for k, v in groups.items()}}
    if "ours(6,6)" in groups and "fixed" in groups:
        out["force_ours66_vs_fixed"] = force_comparison(groups["ours(6,6)"], groups["fixed"])
    if "ours(6,6)" in groups and "linear(6,6)" in groups:
        out["spread_ours66_vs_linear66"] = spread_comparison(groups["ours(6,6)"], groups["linear(6,6)"])
    out["roles"] = {k: r for k, r in ((k, roles(v)) for k, v in groups.items()) if r}
    vs = roles_vs_fixed(out["roles"])
    if vs:
        out["roles_vs_fixed"] = vs
    return out


def markdown(result: dict) -> list[str]:
    """The report section for :func:`analyse`'s result (one part per scene)."""
    lines = ["## Thesis claims (§3.3.3)", ""]
    scenes = result.get("scenes", {})
    if result["learning"]:  # a sweep of another scene only has no default-scene table
        title = ["### Runs on the default scene (tall cylinder)", ""] if scenes else []
        lines += title + _markdown_scene(result)
    for sfx, r in scenes.items():
        lines += [f"### Runs {sfx}", ""] + _markdown_scene(r)
    return lines


def _markdown_scene(result: dict) -> list[str]:
    lines = [
        f"Learning: share of seeds below {100 * SUCCESS_M:g} cm in some trial <= {LEARN_BY_TRIAL}.",
        "",
        "| method | seeds | learned by trial 8 | rate (95 % CI) | error in trial 8 [cm] |",
        "|---|---|---|---|---|",
    ]
    for k, v in result["learning"].items():
        e = v["error_trial8_mean_m"]
        lines.append(
            f"| {k} | {v['seeds']} | {v['learned_by_8']} | {100 * v['rate']:.0f} % "
            f"({100 * v['rate_ci'][0]:.0f}-{100 * v['rate_ci'][1]:.0f} %) | "
            f"{'-' if e is None else f'{100 * e:.2f}'} |"
        )
    f = result.get("force_ours66_vs_fixed")
    if f and f.get("pairs", 0) >= 2:
        lines += [
            "",
            "Top-5 % stick force, mean over trials 1-12, ours(6,6) vs fixed, paired by seed:",
            f"{f['ours_mean']:.2f} N vs {f['fixed_mean']:.2f} N; difference {f['diff_mean']:+.2f} N "
            f"(95 % CI {f['diff_ci95'][0]:+.2f} to {f['diff_ci95'][1]:+.2f}; "
            f"{100 * f['relative']:+.1f} %), "
            f"d_z = {f['cohen_dz']:.2f}, one-sided Wilcoxon p = {f['wilcoxon_p_one_sided']:.3g} "
            f"(paired t p = {f['paired_t_p_one_sided']:.3g}), n = {f['pairs']}.",
            "",
            "Mean paired difference per trial (1 = exploration) [N]: "
            + ", ".join(f"{t + 1}: {v:+.1f}" for t, v in enumerate(f["diff_by_trial"]))
            + ".",
        ]
    s = result.get("spread_ours66_vs_linear66")
    if s:
        lines += [
            "",
            "Across-seed SD of the top-5 % force in late trials [N]:",
            "",
            "| trial | " + " | ".join(str(t) for t in LATE_TRIALS) + " |",
            "|---" * (len(LATE_TRIALS) + 1) + "|",
            "| ours(6,6) | " + " | ".join(f"{s['sd_ours'][t]:.2f}" for t in LATE_TRIALS) + " |",
            "| linear(6,6) | " + " | ".join(f"{s['sd_linear'][t]:.2f}" for t in LATE_TRIALS) + " |",
            "",
            f"Mean SD ratio ours/linear {s['sd_ratio_mean']:.2f}; Brown-Forsythe p = "
            f"{s['brown_forsythe_p']:.3g} on the seeds' late-trial means.",
        ]
    if result["roles"]:
        lines += [
            "",
            "Fig. 3.8 roles (learnt trials 2-12; trial 1's exploration is the same in every "
            "setting of a seed, so its cells count as visited; mean ± SD over the seeds with "
            "step data):",
            "",
            "| method | seeds | novel cells | entry speed mean [m/s] | entry speed p90 | max force [N] "
            "| top-1 % force [N] |",
            "|---|---|---|---|---|---|---|",
        ]
        for k, r in result["roles"].items():
            lines.append(
                f"| {k} | {r['seeds']} | {r['novel_cells']:.0f} | {r['entry_speed_mean']:.3f} ± "
                f"{r['entry_speed_mean_sd']:.3f} | {r['entry_speed_p90']:.3f} | {r['force_max']:.1f} ± "
                f"{r['force_max_sd']:.1f} | {r['force_top1']:.1f} |"
            )
    vs = result.get("roles_vs_fixed")
    if vs:
        lines += [
            "",
            "Against fixed, paired by seed (difference of the per-seed values; share of seeds "
            "below fixed; two-sided Wilcoxon p):",
            "",
            "| method | pairs | entry speed diff [m/s] | below fixed | p "
            "| max force diff [N] | below fixed | p |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for k, r in vs.items():
            lines.append(
                f"| {k} | {r['pairs']} | {r['entry_speed_mean_diff']:+.4f} | "
                f"{100 * r['entry_speed_mean_lower_share']:.0f} % | {r['entry_speed_mean_wilcoxon_p']:.3g} | "
                f"{r['force_max_diff']:+.2f} | {100 * r['force_max_lower_share']:.0f} % | "
                f"{r['force_max_wilcoxon_p']:.3g} |"
            )
    return lines + [""]


def check(run_dirs: list[Path]) -> tuple[dict, list[str]]:
    """The claims on ``run_dirs``: the result dict and its markdown."""
    result = analyse(collect(run_dirs))
    return result, markdown(result)


def report_section(groups: dict[str, list[Path]]) -> tuple[list[str], dict]:
    """``PlotSpec.analysis`` hook: the claims section for a sweep's run directories."""
    return claims_cli.report_section(check, groups)


def main(argv=None) -> Path:
    return claims_cli.main(check, "mixing", argv)


if __name__ == "__main__":
    main()
