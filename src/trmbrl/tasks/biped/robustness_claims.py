"""The claims of Figs. 4.12-4.13 (issue 13), checked on recorded runs.

| thesis (lines 1087-1100) | check |
|---|---|
| 0-10 mm terrain: > 95 % over 10 m | pooled success of the trials started after t₉₀ |
| 0-15 mm terrain: > 80 % over 10 m | same |
| v_p 0.3, 0.7 and alternating: > 90 % over 30 m | same |
| cross-performing: > 75 % | over every frozen walk (30 models × 5 walks per direction) |

t₉₀ is the sample time at which ours on flat ground reaches 90 %: the first bin edge of
:data:`~trmbrl.tasks.biped.claims.BINS` after which its pooled 20 m success is ≥ 90 %.
Where flat ground never gets there (or was not given), t₉₀ falls back to 120 s, the
thesis' "two minutes", and the line says so. A claim is *shown* when the Wilson lower
bound clears the thesis' rate, *consistent* when the rate does, else it *does not hold*.

Each terrain line also gives flat ground at the same goal: the flat runs' trials after t₉₀
that walked at least the terrain's 10 m (a flat 20 m trial that fell at 12 m would have
ended a 10 m walk as a success), so that what the ground costs is read off one line; and,
where they were run, No pMPC (u* alone, nothing learnt) on the same kind of ground, so that
what learning adds there is read off it too. Each speed line gives No pMPC at the same v_p,
and each cross line No pMPC at the speed the frozen models walk at (its trials after t₉₀).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trmbrl.tasks.biped import claims as C

#: (terrain [m] or speed) -> the thesis' success rate over the trials after t₉₀.
TERRAIN_RATES = {0.010: 0.95, 0.015: 0.80}
SPEED_RATE = 0.90
CROSS_RATE = 0.75
FLAT_RATE = 0.90


def _flat_trials(groups: dict, space: str = "energy") -> list[dict]:
    def wanted(m: C.Method) -> bool:
        return m.flat_default and (_is_ours(m) if space == "energy" else m.space == space)

    return [t for m, runs in groups.items() if wanted(m) for r in runs for t in r.trials]


def flat_at_goal(groups: dict, goal: float, after_s: float, space: str = "energy") -> dict | None:
    """Flat ground's success of ``space`` (ours, or "none": No pMPC) at a ``goal`` of at
    most its own 20 m, over its trials started after ``after_s`` (module docstring); None
    without such flat runs or for a longer goal."""
    flat = _flat_trials(groups, space)
    if not flat or goal > 20.0:
        return None
    start, _, dist = C._columns(flat)
    late = start >= after_s
    return C._rate(int((dist[late] >= goal).sum()), int(late.sum()))


def flat_threshold(groups: dict) -> tuple[float, str]:
    """t₉₀ [s] and how it was found (module docstring)."""
    flat = _flat_trials(groups)
    if not flat:
        return C.CLAIM_AFTER_S, "no flat-ground runs of ours given: t₉₀ = 120 s (the thesis' two minutes)"
    start, ok, _ = C._columns(flat)
    for edge in C.BINS[:-1]:
        late = start >= edge
        if late.sum() and ok[late].mean() >= FLAT_RATE:
            return float(edge), f"flat ground (ours) reaches 90 % for trials started after {edge:g} s"
    best = ok[start >= C.CLAIM_AFTER_S].mean() if (start >= C.CLAIM_AFTER_S).any() else float("nan")
    return C.CLAIM_AFTER_S, (
        f"flat ground (ours) never reaches 90 % ({best:.0%} after 120 s): "
        "t₉₀ = 120 s, the thesis' two minutes"
    )


def _is_ours(m: C.Method) -> bool:
    return m.space == "energy" and m.state == "energy" and not m.iterations


def _verdict(r: dict, rate: float) -> str:
    if not r["n"]:
        return "not checked (no trials)"
    if r["ci"][0] > rate:
        return "shown"
    return "consistent, not shown" if r["rate"] > rate else "does not hold"


def _after(runs: list, after_s: float) -> dict:
    trials = [t for r in runs for t in r.trials]
    start, ok, dist = C._columns(trials)
    late = start >= after_s
    out = C._rate(int(ok[late].sum()), int(late.sum()))
    out["distance_mean"] = float(np.nanmean(dist[late])) if late.any() else float("nan")
    out["seeds"] = [r.seed for r in runs]
    return out


def claims(groups: dict) -> dict:
    """Each robustness method's claim line data; empty when none was run."""
    after_s, how = flat_threshold(groups)
    out: dict = {}
    for m, runs in groups.items():
        if not _is_ours(m) or m.flat_default:
            continue
        none = dataclasses.replace(m, space="none", iterations=0)
        if "->" in m.speed:  # frozen cross walks: every walk counts
            r, rate, what = _after(runs, -np.inf), CROSS_RATE, "cross-performing"
            none = dataclasses.replace(none, speed=m.speed.split("->")[1])  # u* at the walking speed
        else:
            rate = TERRAIN_RATES.get(round(m.terrain, 6), np.nan) if m.terrain else SPEED_RATE
            r, what = _after(runs, after_s), ("Fig. 4.12" if m.terrain else "Fig. 4.13")
        if m.terrain:
            r["flat_same_goal"] = flat_at_goal(groups, m.goal, after_s)
            r["flat_none_same_goal"] = flat_at_goal(groups, m.goal, after_s, space="none")
        r["none_same_condition"] = _after(groups[none], after_s) if none in groups else None
        if none in groups and what != "cross-performing":  # the same seeds learnt, and not
            r["ours_vs_none"] = C.paired_rates(runs, groups[none], after_s, np.inf, "two-sided")
        out[m.label] = {**r, "thesis_rate": rate, "figure": what, "verdict": _verdict(r, rate)}
    return {"after_s": after_s, "after_how": how, "methods": out} if out else {}


def _fmt_pairs(pairs: dict) -> str:
    n = len(pairs["seeds"])
    return f"; ours − No pMPC per seed {pairs['mean_diff']:+.1%} over {n} seeds, {C._fmt_p(pairs)}."


def markdown(result: dict) -> list[str]:
    """The claim lines (nothing when no robustness run was given)."""
    if not result:
        return []
    lines = ["## Figs. 4.12-4.13: terrain, speeds, cross-performing", "", f"t₉₀: {result['after_how']}.", ""]
    for label, r in result["methods"].items():
        flat, none, fn = r.get("flat_same_goal"), r.get("none_same_condition"), r.get("flat_none_same_goal")
        cross = r["figure"] == "cross-performing"
        when = "over all frozen walks" if cross else f"after {result['after_s']:g} s"
        where = {"Fig. 4.12": "on the same ground", "Fig. 4.13": "at the same v_p"}.get(
            r["figure"], "at the walking speed, after " + f"{result['after_s']:g} s"
        )
        pairs = r.get("ours_vs_none")
        lines.append(
            f"- **{r['figure']}, {label}** (thesis > {r['thesis_rate']:.0%}): {when}, "
            f"{C._fmt_rate(r)} over {len(r['seeds'])} seeds, "
            f"mean distance of these walks {r['distance_mean']:.2f} m: "
            f"{r['verdict']}."
            + (f" Flat ground at the same goal: {C._fmt_rate(flat)}." if flat else "")
            + (f" No pMPC {where}: {C._fmt_rate(none)}" if none else "")
            + (_fmt_pairs(pairs) if pairs else "." if none else "")
            + (f" No pMPC on flat ground at the same goal: {C._fmt_rate(fn)}." if fn else "")
        )
    return lines + [""]


__all__ = [
    "CROSS_RATE",
    "SPEED_RATE",
    "TERRAIN_RATES",
    "claims",
    "flat_at_goal",
    "flat_threshold",
    "markdown",
]
