"""The thesis' biped claims (§4.3.5, Figs. 4.7 / 4.9) checked on recorded runs.

The thesis' "97.1 % success after two minutes of samples" (line 1055) is not k/30 for any
k, so it is a rate pooled over trials. Every trial is binned by the sample time collected
*before* it started; each bin reports successes / trials with a 95 % Wilson interval.

Runs are grouped by method, whatever sweep they came from
(:class:`~trmbrl.tasks.biped.methods.Method`): "No pMPC", "standard pMPC" (the ±6 box) and
"ours" (the energy-aware space), with the state
("TDE2", "TDE2-elastic", "standard-16") appended when it is not the 9-dim energy state, an
explicit iteration count ("43 it") when one was set, and the PD holds and the start when
they are not the defaults, so runs under different holds are never pooled.

Claims (issue 12):

- **No pMPC fails**: 0 successes over all its trials (k / n, Wilson interval).
- **Ours ≥ 90 % after 120 s**: pooled success of trials started after 120 s of samples;
  shown when the Wilson lower bound is ≥ 90 %, consistent when the rate is.
- **Standard pMPC learns more slowly**: per seed, the success rate of the trials started
  in [120, 240) s and in [240, 480) s; ours against the box paired by seed, one-sided
  Wilcoxon signed-rank test (ours higher), with the mean paired difference.
- *Ours beats No pMPC* (not a thesis claim, but the question once No pMPC walks): the
  same paired test on the trials started after 120 s.
- **Fig. 4.7**: the energy state against TDE2 and the standard state, same paired test on
  the trials started after 120 s (two-sided: "at least as well" is not a one-sided claim
  we can prove, so we report the direction and p). The equal-iterations control compares
  them again with every state at K iterations, for each K that energy-space runs set
  explicitly; a state whose own budget is K contributes its default runs.

``python -m trmbrl.tasks.biped.claims DIR [DIR ...] --out OUT`` merges the runs under the
given directories and writes ``claims.md`` and ``claims.json``; ``trmbrl plot`` adds the
same section to a biped sweep's ``report.md``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from trmbrl.lab import claims_cli
from trmbrl.lab import results as R
from trmbrl.lab.stats import wilson_interval
from trmbrl.tasks.biped.methods import STATE_NAMES, Method, Run, collect, late_learnt_trials

#: Bin edges of the sample time before a trial [s] (480 s budget).
BINS = (0.0, 30.0, 60.0, 120.0, 240.0, 480.0, np.inf)
CLAIM_AFTER_S = 120.0
CLAIM_RATE = 0.90
#: Windows of trial start times [s] in which "learns more slowly" is compared per seed.
WINDOWS = ((120.0, 240.0), (240.0, 480.0))


def _rate(k: int, n: int) -> dict:
    ci = wilson_interval(k, n) if n else (float("nan"), float("nan"))
    return {"k": k, "n": n, "rate": k / n if n else float("nan"), "ci": list(ci)}


def _columns(trials: list[dict]):
    start = np.array([t.get("sample_time_start", np.nan) for t in trials], dtype=np.float64)
    ok = np.array([bool(t.get("success", False)) for t in trials])
    dist = np.array([t.get("distance", np.nan) for t in trials], dtype=np.float64)
    return start, ok, dist


def pooled(trials: list[dict]) -> dict:
    """Per-bin pooled success (k, n, rate, Wilson 95 %) and the after-120 s claim numbers."""
    start, ok, dist = _columns(trials)
    bins = []
    for lo, hi in zip(BINS[:-1], BINS[1:]):
        sel = (start >= lo) & (start < hi)
        b = _rate(int(ok[sel].sum()), int(sel.sum()))
        d = dist[sel]
        b.update(
            from_s=lo,
            to_s=hi,
            distance_mean=float(np.nanmean(d)) if len(d) else float("nan"),
            distance_sem=float(np.nanstd(d, ddof=1) / np.sqrt(len(d))) if len(d) > 1 else float("nan"),
        )
        bins.append(b)
    late = start >= CLAIM_AFTER_S
    after = _rate(int(ok[late].sum()), int(late.sum()))
    after["claim_holds"] = bool(after["n"] and after["ci"][0] >= CLAIM_RATE)
    after["consistent"] = bool(after["n"] and after["rate"] >= CLAIM_RATE)
    return {
        "bins": bins,
        "after_120s": after,
        "trials": len(trials),
        "distance_mean": float(np.nanmean(dist)) if len(dist) else float("nan"),
    }


def window_rate(run: Run, lo: float, hi: float) -> float:
    """Success rate of ``run``'s trials started in [lo, hi) s of samples (NaN if none)."""
    start, ok, _ = _columns(run.trials)
    sel = (start >= lo) & (start < hi)
    return float(ok[sel].mean()) if sel.any() else float("nan")


def paired_rates(a: list[Run], b: list[Run], lo: float, hi: float, alternative: str) -> dict:
    """Per-seed window success rates of ``a`` vs ``b``, Wilcoxon signed-rank on the pairs."""
    from scipy import stats as st

    other = {r.seed: r for r in b}
    pairs = [
        (r.seed, window_rate(r, lo, hi), window_rate(other[r.seed], lo, hi)) for r in a if r.seed in other
    ]
    pairs = [p for p in pairs if np.isfinite(p[1]) and np.isfinite(p[2])]
    out = {
        "window_s": [lo, hi],
        "seeds": [p[0] for p in pairs],
        "a": [p[1] for p in pairs],
        "b": [p[2] for p in pairs],
    }
    d = np.array([p[1] - p[2] for p in pairs])
    out["mean_diff"] = float(d.mean()) if len(d) else float("nan")
    out["p"] = float("nan")
    if len(d) >= 2 and np.any(d != 0):
        out["p"] = float(st.wilcoxon(d, alternative=alternative, zero_method="wilcox").pvalue)
    out["alternative"] = alternative
    return out


def analyse(groups: dict[Method, list[Run]]) -> dict:
    """Pooled curves per method and, per (holds, start), each claim its methods allow."""
    methods = {
        m.label: {
            "seeds": [r.seed for r in v],
            "holds": m.holds,
            "start": m.start,
            "space": m.space,
            "state": m.state,
            "iterations": m.iterations,
            "goal": m.goal,
            "terrain": m.terrain,
            "speed": m.speed,
            **pooled([t for r in v for t in r.trials]),
        }
        for m, v in groups.items()
    }
    claims = {}
    for holds, start in sorted({m.context for m in groups}):
        c = _claims_in(groups, Method(holds, start))
        if c:
            claims[f"holds={holds}, start={start}"] = c
    from trmbrl.tasks.biped import robustness_claims

    return {"methods": methods, "claims": claims, "robustness": robustness_claims.claims(groups)}


def _claims_in(groups: dict[Method, list[Run]], ctx: Method) -> dict:
    """The claims among the methods of one (holds, start) context."""

    def runs(**kw) -> list[Run]:
        return groups.get(dataclasses.replace(ctx, **kw), [])

    c: dict = {}
    none, ours, box = runs(space="none"), runs(), runs(space="box")
    if none:
        k = sum(int(t.get("success", False)) for r in none for t in r.trials)
        c["no_pmpc_fails"] = {**_rate(k, sum(len(r.trials) for r in none)), "holds": k == 0}
    if ours:
        c["ours_after_120s"] = pooled([t for r in ours for t in r.trials])["after_120s"]
    if ours and none:  # not a thesis claim: the question once No pMPC walks (walking holds)
        c["ours_beats_no_pmpc"] = paired_rates(ours, none, CLAIM_AFTER_S, np.inf, "greater")
    if ours and box:
        c["box_slower"] = [paired_rates(ours, box, lo, hi, "greater") for lo, hi in WINDOWS]
    for state in ("tde2", "standard"):
        other = runs(state=state)
        if ours and other:
            c[f"energy_vs_{state}"] = _fig4_7(ours, other, state, 0)
    for k in _control_iterations(groups, ctx):
        for state in ("tde2", "standard"):
            a, b = _at(runs, "energy", k), _at(runs, state, k)
            if a and b:
                c[f"energy_vs_{state}_{k}it"] = _fig4_7(a, b, state, k)
        for state in ("energy", "tde2"):  # the compute effect within one state
            a, own = runs(state=state, iterations=k), runs(state=state)
            if a and own and _own_iterations(state) != k:
                c[f"{state}_{k}it_vs_own"] = _fig4_7(a, own, state, k)
    return c


def _control_iterations(groups: dict[Method, list[Run]], ctx: Method) -> list[int]:
    """The iteration counts of Fig. 4.7's equal-iterations control run in this context."""
    counts = {m.iterations for m in groups if m.context == ctx.context and m.space == "energy"}
    return sorted(counts - {0})


def _own_iterations(state: str) -> int | None:
    from trmbrl.tasks.biped.task import ITERATIONS

    return ITERATIONS.get(state)


def _at(runs, state: str, k: int) -> list[Run]:
    """The runs of ``state`` at ``k`` iterations: its default runs where ``k`` is its own
    25 ms budget (43 / 30 / 25), so the default runs serve as one arm of the control."""
    return runs(state=state, iterations=0 if _own_iterations(state) == k else k)


def _fig4_7(a: list[Run], b: list[Run], state: str, k: int) -> dict:
    return {**paired_rates(a, b, CLAIM_AFTER_S, np.inf, "two-sided"), "state": state, "iterations": k}


def _fmt_rate(r: dict) -> str:
    if not r["n"]:
        return "no trials"
    return f"{r['k']}/{r['n']} = {r['rate']:.1%} [{r['ci'][0]:.1%}, {r['ci'][1]:.1%}]"


def _fmt_p(r: dict) -> str:
    side = "one-sided" if r["alternative"] == "greater" else "two-sided"
    if not np.isfinite(r["p"]):
        return f"{side} Wilcoxon: no test (fewer than 2 pairs, or no pair differs)"
    return f"{side} Wilcoxon p = {r['p']:.3g}"


def _claim_lines(c: dict) -> list[str]:
    lines = []
    if "no_pmpc_fails" in c:
        r = c["no_pmpc_fails"]
        lines.append(
            f"- **No pMPC fails**: {_fmt_rate(r)} walk 20 m: {'holds' if r['holds'] else 'does not hold'}."
        )
    if "ours_after_120s" in c:
        r = c["ours_after_120s"]
        verdict = (
            "not checked"
            if not r["n"]
            else "shown"
            if r["claim_holds"]
            else "consistent, not shown"
            if r["consistent"]
            else "does not hold"
        )
        lines.append(f"- **Ours ≥ 90 % after 120 s of samples**: {_fmt_rate(r)}: {verdict}.")
    for r in c.get("box_slower", []):
        lo, hi = r["window_s"]
        if not r["seeds"]:
            lines.append(
                f"- **Standard pMPC learns more slowly** ({lo:g}–{hi:g} s): not checked, no seed pairs."
            )
            continue
        lines.append(
            f"- **Standard pMPC learns more slowly** (trials started in {lo:g}–{hi:g} s): "
            f"{len(r['seeds'])} seed pairs, mean success ours − box = {r['mean_diff']:+.2f}, "
            f"{_fmt_p(r)}."
        )
    if "ours_beats_no_pmpc" in c and c["ours_beats_no_pmpc"]["seeds"]:
        r = c["ours_beats_no_pmpc"]
        lines.append(
            f"- *Ours beats No pMPC* (not a thesis claim; trials after 120 s): {len(r['seeds'])} seed pairs, "
            f"mean success ours − No pMPC = {r['mean_diff']:+.2f}, {_fmt_p(r)}."
        )
    for key, r in c.items():
        if key.startswith("energy_vs_"):
            state, k = r.get("state", key[10:]), r.get("iterations", 0)
            which = f"energy vs {STATE_NAMES.get(state, state)}" + (f", both at {k} iterations" if k else "")
            lines.append(
                f"- **Fig. 4.7, {which}** (trials after 120 s): {len(r['seeds'])} seed pairs, "
                f"mean success difference {r['mean_diff']:+.2f}, {_fmt_p(r)}."
            )
    for key, r in c.items():
        if key.endswith("it_vs_own"):
            state, k = r["state"], r["iterations"]
            name, own = STATE_NAMES.get(state) or state, _own_iterations(state)
            lines.append(
                f"- *{name} at {k} against its own {own} iterations* "
                f"(not a thesis claim: the compute effect within the state; trials after 120 s): "
                f"{len(r['seeds'])} seed pairs, mean success difference {r['mean_diff']:+.2f}, {_fmt_p(r)}."
            )
    return lines


def markdown(result: dict) -> list[str]:
    """The claims as markdown: the pooled table, then one line per claim."""
    lines = [
        "## Pooled success (a 20 m walk, or the goal in the label) vs collected sample time",
        "",
        "| method | seeds | "
        + " | ".join(f"{b[0]:g}–{b[1]:g} s" for b in zip(BINS[:-1], BINS[1:]))
        + " | after 120 s (claim ≥ 90 %) | mean distance, all trials |",
        "|---|---|" + "---|" * (len(BINS) - 1) + "---|---|",
    ]
    for label, r in result["methods"].items():
        cells = [f"{b['k']}/{b['n']}" for b in r["bins"]]
        lines.append(
            f"| {label} | {len(r['seeds'])} | "
            + " | ".join(cells)
            + f" | {_fmt_rate(r['after_120s'])} | {r['distance_mean']:.2f} m |"
        )
    lines += ["", "## Claims", ""]
    for where, c in result["claims"].items():
        lines.append(f"**{where}**")
        lines.append("")
        lines += _claim_lines(c)
        lines.append("")
    from trmbrl.tasks.biped import robustness_claims

    return lines + robustness_claims.markdown(result.get("robustness", {})) + [""]


def check(run_dirs: list[Path]) -> tuple[dict, list[str]]:
    """The claims on ``run_dirs``: the result dict and its markdown."""
    result = analyse(collect(run_dirs))
    return result, markdown(result)


def report_section(groups: dict[str, list[Path]]) -> tuple[list[str], dict]:
    """``PlotSpec.analysis`` hook: the claims section, and Figs. 4.7 / 4.9's bars in the
    sweep's ``figures/``."""
    from trmbrl.tasks.biped import figures

    lines, result = claims_cli.report_section(check, groups)
    runs = [p for paths in groups.values() for p in paths]
    paths = figures.draw(result, R.report_dir(runs) / "figures") if runs else []
    return lines + [f"![{p.stem}]({p.name})" for p in paths] + [""], result


def main(argv=None) -> Path:
    """The command line; also draws the bars next to ``claims.md``."""
    from trmbrl.tasks.biped import figures

    path = claims_cli.main(check, "biped", argv)
    figures.draw(R.read_json(path.with_suffix(".json")), path.parent)
    return path


if __name__ == "__main__":
    main()


__all__ = [  # Method, Run, collect and late_learnt_trials live in methods.py: re-exported
    "BINS",
    "Method",
    "Run",
    "analyse",
    "collect",
    "late_learnt_trials",
    "markdown",
    "paired_rates",
    "pooled",
    "report_section",
]
