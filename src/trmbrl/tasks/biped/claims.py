"""Pooled trial success against collected sample time, for Figs. 4.7 / 4.9 (thesis §4.3.5).

The thesis' "97.1 % success after two minutes of samples" (line 1055) is not k/30 for any
k, so it is a rate pooled over trials. Per setting of a sweep, every trial is binned by the
sample time collected *before* it started, and each bin reports successes / trials with a
95 % Wilson interval, plus the pooled rate over all trials started after 120 s (the claim:
≥ 90 % for ours) and the mean walked distance.

``PlotSpec.analysis`` hook: :func:`report_section` (added to ``report.md`` by
``trmbrl plot``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from trmbrl.lab.stats import wilson_interval

#: Bin edges of the sample time before a trial [s] (480 s budget).
BINS = (0.0, 30.0, 60.0, 120.0, 240.0, 480.0, np.inf)
CLAIM_AFTER_S = 120.0
CLAIM_RATE = 0.90


def _trials(run_dirs: list[Path]) -> list[dict]:
    rows = []
    for seed, run in enumerate(run_dirs):
        path = Path(run) / "trials.parquet"
        if path.exists():
            rows += [{**r, "run": seed} for r in pq.read_table(path).to_pylist()]
    return rows


def pooled(trials: list[dict]) -> dict:
    """Per-bin pooled success (k, n, rate, Wilson 95 %) and the after-120 s claim numbers."""
    start = np.array([t.get("sample_time_start", np.nan) for t in trials], dtype=np.float64)
    ok = np.array([bool(t.get("success", False)) for t in trials])
    dist = np.array([t.get("distance", np.nan) for t in trials], dtype=np.float64)
    bins = []
    for lo, hi in zip(BINS[:-1], BINS[1:]):
        sel = (start >= lo) & (start < hi)
        k, n = int(ok[sel].sum()), int(sel.sum())
        ci = wilson_interval(k, n) if n else (float("nan"), float("nan"))
        bins.append(
            {
                "from_s": lo,
                "to_s": hi,
                "k": k,
                "n": n,
                "rate": k / n if n else float("nan"),
                "ci": list(ci),
                "distance_mean": float(np.nanmean(dist[sel])) if n else float("nan"),
            }
        )
    late = start >= CLAIM_AFTER_S
    k, n = int(ok[late].sum()), int(late.sum())
    ci = wilson_interval(k, n) if n else (float("nan"), float("nan"))
    return {
        "bins": bins,
        "after_120s": {
            "k": k,
            "n": n,
            "rate": k / n if n else float("nan"),
            "ci": list(ci),
            "claim_holds": bool(n and ci[0] >= CLAIM_RATE),
        },
        "trials": len(trials),
        "distance_mean": float(np.nanmean(dist)) if len(dist) else float("nan"),
    }


def report_section(groups: dict[str, list[Path]]) -> tuple[list[str], dict]:
    """The pooled-success section of a biped sweep's report."""
    result = {setting: pooled(_trials(runs)) for setting, runs in groups.items()}
    lines = [
        "## Pooled 20 m success vs collected sample time",
        "",
        "| setting | "
        + " | ".join(f"{b[0]:g}–{b[1]:g} s" for b in zip(BINS[:-1], BINS[1:]))
        + " | after 120 s (claim ≥ 90 %) | mean distance |",
        "|---|" + "---|" * (len(BINS) - 1) + "---|---|",
    ]
    for setting, r in result.items():
        cells = [f"{b['k']}/{b['n']}" for b in r["bins"]]
        a = r["after_120s"]
        claim = (
            f"{a['k']}/{a['n']} = {a['rate']:.1%} [{a['ci'][0]:.1%}, {a['ci'][1]:.1%}]"
            if a["n"]
            else "no trials"
        )
        lines.append(f"| {setting} | " + " | ".join(cells) + f" | {claim} | {r['distance_mean']:.2f} m |")
    lines.append("")
    return lines, result


__all__ = ["BINS", "pooled", "report_section"]
