"""Figs. 4.7 and 4.9 as the thesis draws them, from the claims' pooled results.

Both figures are bars of the distance walked per trial, one bar per method, with the
pooled 20 m success rate written above each bar (thesis lines 1038, 1062). We draw one
group of bars per stage of learning, binned by the samples collected before the trial
(:data:`~trmbrl.tasks.biped.claims.BINS`), so "learns more slowly" is visible, and a
second panel with the pooled success rate per stage and its Wilson 95 % interval.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import colormaps

from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.lab.plots import new_figure, save_figure

#: Fig. 4.9's order of the methods: No pMPC, standard pMPC, ours.
ORDER = {"none": 0, "box": 1, "energy": 2}
#: Fig. 4.7's order of the states: energy, TDE2 (both readings), standard.
STATE_ORDER = {"energy": 0, "tde2": 1, "tde2-elastic": 2, "standard": 3}
#: Up to this many methods, each axes carries its own legend; more go below the figure.
LEGEND_INSIDE = 4


def longest_learnt_trial(run_dir: Path) -> int:
    """The trial of a biped run that walked furthest among those planned with a model."""
    t = R.load_trials(run_dir)
    learnt = ~np.asarray(t["exploration"], bool)
    if not learnt.any():
        raise ConfigError(f"{run_dir} has no trial planned with a model yet")
    dist = np.where(learnt, np.asarray(t["distance"], np.float64), -np.inf)
    return int(np.asarray(t["trial"])[np.argmax(dist)])


def _stages(methods: dict) -> list[tuple[float, float]]:
    """The sample-time bins that hold a trial of some method."""
    first = next(iter(methods.values()))["bins"]
    keep = [i for i in range(len(first)) if any(m["bins"][i]["n"] for m in methods.values())]
    return [(first[i]["from_s"], first[i]["to_s"]) for i in keep]


def _stage_name(lo: float, hi: float) -> str:
    return f"≥ {lo:g} s" if not np.isfinite(hi) else f"{lo:g}–{hi:g} s"


def _thesis_order(m: dict) -> tuple:
    return (
        ORDER.get(m.get("space"), 3),
        STATE_ORDER.get(m.get("state", "energy"), 4),
        m.get("iterations", 0),
    )


def _condition(m: dict) -> tuple:
    """Figs. 4.12-4.13's condition of a method: its ground, then v_p, the frozen cross
    walks last."""
    speed = m.get("speed", "0.4")
    return (m.get("terrain", 0.0), "->" in speed, speed)


def _styles(methods: dict, names: list[str]) -> dict[str, dict]:
    """Bar and line styles. Where a figure compares conditions (Figs. 4.12, 4.13), each
    condition has one hue, and No pMPC is drawn pale and hatched beside ours in that hue, so
    the pairs the claims compare read at a glance; otherwise matplotlib's colour cycle."""
    conditions = list(dict.fromkeys(_condition(methods[k]) for k in names))
    if len(conditions) == 1:
        return {k: {"bar": {}, "line": {}} for k in names}
    hues = colormaps["tab10"].colors
    out = {}
    for k in names:
        hue = np.asarray(hues[conditions.index(_condition(methods[k])) % len(hues)])
        if methods[k].get("space") == "none":
            bar = {"color": 0.45 * hue + 0.55, "edgecolor": hue, "hatch": "////", "linewidth": 0}
            line = {"color": hue, "ls": "--", "mfc": "white"}
        else:
            bar, line = {"color": hue}, {"color": hue}
        out[k] = {"bar": bar, "line": line}
    return out


def success_bars(methods: dict, path: Path, title: str) -> Path:
    """Distance bars with success labels (left) and pooled success per stage (right)."""
    stages = _stages(methods)
    names = sorted(methods, key=lambda k: (_condition(methods[k]), _thesis_order(methods[k]), k))
    styles = _styles(methods, names)
    crowded = len(names) > LEGEND_INSIDE  # labels stand upright, or they run into each other
    goals = sorted({float(m.get("goal", 20.0)) for m in methods.values()})
    goal = goals[-1]  # the longest walk sets the axis; the labels say when goals differ
    goal_name = f"{goal:g} m" if len(goals) == 1 else "goal"
    fig, (ax, ax2) = new_figure(2, width=6.5, height=4.2 if len(names) <= LEGEND_INSIDE else 5.0)
    width = 0.8 / max(1, len(names))
    x = np.arange(len(stages))
    for j, name in enumerate(names):
        bins = {(b["from_s"], b["to_s"]): b for b in methods[name]["bins"]}
        rows = [bins[s] for s in stages]
        mean = np.array([b["distance_mean"] for b in rows])
        sem = np.array([b["distance_sem"] for b in rows])
        pos = x - 0.4 + width * (j + 0.5)
        bars = ax.bar(
            pos,
            np.nan_to_num(mean),
            width,
            yerr=np.where(np.isfinite(sem), 1.96 * sem, 0.0),
            capsize=2,
            label=name,
            **styles[name]["bar"],
        )
        for bar, b, top in zip(bars, rows, np.nan_to_num(mean + 1.96 * np.nan_to_num(sem))):
            if b["n"]:
                ax.annotate(
                    f"{b['rate']:.0%} ({b['k']}/{b['n']})"
                    if crowded
                    else f"{b['rate']:.0%}\n({b['k']}/{b['n']})",
                    (bar.get_x() + bar.get_width() / 2, min(top, (1.1 if crowded else 1.25) * goal)),
                    xytext=(0, 3),
                    textcoords="offset points",
                    ha="center",
                    va="bottom",
                    fontsize=5.5 if crowded else 6,
                    rotation=90 if crowded else 0,
                )
        rate = np.array([b["rate"] for b in rows])
        lo = np.array([b["ci"][0] for b in rows])
        hi = np.array([b["ci"][1] for b in rows])
        ax2.errorbar(
            x + (j - (len(names) - 1) / 2) * 0.06,
            100 * rate,
            yerr=100 * np.clip(np.nan_to_num(np.array([rate - lo, hi - rate])), 0.0, None),
            marker="o",
            capsize=3,
            label=name,
            **(styles[name]["line"] or {"color": bars.patches[0].get_facecolor() if bars.patches else None}),
        )
    labels = [_stage_name(*s) for s in stages]
    ax.set(
        ylabel="distance walked per trial [m] (mean ± 95 % CI)",
        title=f"{title}\nwalked distance, {goal_name} success above",
        ylim=(0, 1.5 * goal),
    )
    for g in goals:
        ax.axhline(g, color="0.6", lw=0.8, ls="--")
    ax2.set(
        ylabel=f"pooled {goal_name} success [%] (Wilson 95 %)",
        title=f"{title}\npooled success vs sample time",
        ylim=(-3, 103),
    )
    ax2.axhline(90.0, color="0.6", lw=0.8, ls=":")
    for a in (ax, ax2):
        a.set(xticks=x, xticklabels=labels, xlabel="samples collected before the trial")
        a.tick_params(axis="x", labelsize=7)
        if not crowded:
            a.legend(fontsize=7, loc="upper left")
    if crowded:  # one legend below both axes, clear of the bars
        fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=7)
    return save_figure(fig, path)


def _state_label(label: str, method: dict) -> str:
    """Fig. 4.7 names every state: ours on the 9-dim state is "ours (energy-9[, K it])"."""
    if method.get("state", "energy") != "energy":
        return label
    k = method.get("iterations")
    return f"ours (energy-9{f', {k} it' if k else ''})"


#: File name prefix of each figure's bars (Fig. 4.9's keeps its original name).
PREFIXES = {
    "Fig. 4.9": "success_bars",
    "Fig. 4.7": "fig4_7_success_bars",
    "Fig. 4.12": "fig4_12_success_bars",
    "Fig. 4.13": "fig4_13_success_bars",
}


def split_figures(methods: dict) -> dict[str, dict]:
    """Fig. 4.9 compares the spaces on the energy state at its own iterations; Fig. 4.7
    compares the states within the energy-aware space (with the equal-iterations control).
    Fig. 4.7 is drawn only where a second state was run, Fig. 4.9 where a second space was
    (or where there is nothing else to draw)."""
    flat = {k: m for k, m in methods.items() if _flat_default(m)}
    own_budget = {k: m for k, m in flat.items() if not m.get("iterations")}
    fig4_9 = {k: m for k, m in own_budget.items() if m.get("state", "energy") == "energy"}
    fig4_7 = {k: m for k, m in flat.items() if m.get("space") == "energy"}
    out = {}
    if len({m.get("state", "energy") for m in fig4_7.values()}) > 1:
        out["Fig. 4.7"] = {_state_label(k, m): m for k, m in fig4_7.items()}
    if fig4_9 and (len({m.get("space") for m in fig4_9.values()}) > 1 or not out):
        out = {"Fig. 4.9": fig4_9, **out}
    terrain = {k: m for k, m in methods.items() if m.get("terrain", 0.0)}
    speeds = {k: m for k, m in methods.items() if m.get("speed", "0.4") != "0.4" and k not in terrain}
    if terrain:
        out["Fig. 4.12"] = terrain
    if speeds:
        out["Fig. 4.13"] = speeds
    return out


def _flat_default(m: dict) -> bool:
    return m.get("goal", 20.0) == 20.0 and not m.get("terrain", 0.0) and m.get("speed", "0.4") == "0.4"


def draw(result: dict, out_dir: Path) -> list[Path]:
    """Figs. 4.9 and 4.7 per (holds, start) context of a claims result (``claims.analyse``),
    so that only methods run under the same holds and start share a figure."""
    contexts: dict[tuple[str, str], dict] = {}
    for label, m in result["methods"].items():
        contexts.setdefault((m.get("holds", "fixed"), m.get("start", "rest")), {})[label] = m
    paths = []
    for (holds, start), methods in sorted(contexts.items()):
        for title, shown in split_figures(methods).items():
            prefix = PREFIXES[title]
            path = Path(out_dir) / f"{prefix}_holds-{holds}_start-{start}.png"
            paths.append(success_bars(shown, path, f"{title}, holds={holds}, start={start}"))
    return paths


__all__ = ["draw", "split_figures", "success_bars"]
