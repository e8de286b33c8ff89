"""Final fingertip distance and success against interactions, and what bounds a miss.

``python -m trmbrl.tasks.gymnasium.reacher.figures RUNS_DIR --out DIR`` reads every
``reacher`` run under RUNS_DIR (label = the folder above each seed's) and writes:

- ``reacher.png``: left, each seed's final fingertip-target distance per episode against
  the interactions collected by the episode's end (log scale, the 1 cm success radius
  dashed); right, the success rate pooled over seeds and a window of 5 episodes
  (250 interactions) centred on each episode, with the target
  (≥ 90 % after ≤ 1,000 interactions) drawn as reference lines;
- ``reacher.md`` / ``reacher.json``: per seed the success rate of the episodes starting
  after 1,000 interactions, of all model-based episodes, the median final distance and
  the run's wall time; and per model-based episode class (success / miss) the one-step
  model error of the elbow velocity q̇₂, the peak |q̇| and how many episodes touched the
  elbow's joint limit (|q₂| ≥ 2.95 rad of the env's ±3 rad).
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from datetime import datetime
from pathlib import Path

import numpy as np

from trmbrl.lab import results as R
from trmbrl.lab.plots import new_figure, save_figure
from trmbrl.tasks.gymnasium.reacher import metrics
from trmbrl.tasks.gymnasium.reacher.state import ReacherState

#: plot labels of the run folders of the README's commands
LABELS = {
    "every_trial": "search every trial (Algorithm 1, default), online every 10 steps",
    "doubling_online": "search when the data doubled, online every 10 steps",
    "doubling_no_online": "search when the data doubled, no online update",
    "space=box": "online update every 10 steps",
    "loop.online_every=0": "no online update",
}
ELBOW_LIMIT = 2.95  # rad: within 0.05 rad of Reacher's ±3 rad elbow range


def gather(directory) -> dict[str, dict[int, Path]]:
    """label -> seed -> run directory."""
    out: dict[str, dict[int, Path]] = defaultdict(dict)
    for run in R.find_runs(directory):
        if R.load_trials(run):
            out[run.parent.name][int(R.read_json(run / R.CONFIG)["seed"])] = run
    return dict(out)


def _wall_time(run: Path) -> float:
    meta = R.read_json(run / "meta.json")
    if "start" not in meta or "end" not in meta:
        return float("nan")
    return (datetime.fromisoformat(meta["end"]) - datetime.fromisoformat(meta["start"])).total_seconds()


def episode_diagnostics(run: Path) -> list[dict]:
    """Per model-based episode: success, RMS q̇₂ one-step error, peak |q̇|, elbow at limit."""
    t = R.load_trials(run)
    rows = []
    for i, k in enumerate(np.asarray(t["trial"], dtype=int)):
        if bool(t["exploration"][i]):
            continue
        a = R.load_arrays(run, int(k))
        err = a["predicted_mean"] - a["next_states"]
        q = ReacherState.angles(a["next_states"])
        rows.append(
            {
                "success": bool(t["success"][i]),
                "rms_qd2": float(np.sqrt(np.mean(err[:, 5] ** 2))),
                "peak_qd": float(np.max(np.abs(a["next_states"][:, 4:6]))),
                "elbow_limit": bool(np.any(np.abs(q[:, 1]) >= ELBOW_LIMIT)),
            }
        )
    return rows


def summarise(groups) -> dict:
    table = {}
    for label, runs in sorted(groups.items()):
        seeds, diag = {}, defaultdict(list)
        for seed, run in sorted(runs.items()):
            t = R.load_trials(run)
            rate, n = metrics.rate_after(t["success"], t["interactions_before"], t["exploration"])
            mb = ~np.asarray(t["exploration"], dtype=bool)
            seeds[seed] = {
                "rate_after_1000": rate,
                "episodes_after_1000": n,
                "rate_model_based": float(np.mean(np.asarray(t["success"])[mb]) if mb.any() else np.nan),
                "median_final_distance_after_1000": float(
                    np.median(np.asarray(t["final_distance"])[np.asarray(t["interactions_before"]) >= 1000])
                )
                if n
                else float("nan"),
                "interactions": int(np.max(t["interactions"])),
                "wall_s": _wall_time(run),
            }
            for row in episode_diagnostics(run):
                diag["success" if row["success"] else "miss"].append(row)
        classes = {
            c: {
                "episodes": len(rows),
                "median_rms_qd2": float(np.median([r["rms_qd2"] for r in rows])),
                "median_peak_qd": float(np.median([r["peak_qd"] for r in rows])),
                "elbow_limit": int(sum(r["elbow_limit"] for r in rows)),
            }
            for c, rows in diag.items()
        }
        table[label] = {"seeds": seeds, "episodes": classes}
    return table


def draw(groups, out: Path) -> Path:
    fig, (ax_d, ax_s) = new_figure(2, width=5.5, height=3.8)
    for i, (label, runs) in enumerate(sorted(groups.items())):
        color, per_episode = f"C{i}", defaultdict(list)
        for j, (_seed, run) in enumerate(sorted(runs.items())):
            t = R.load_trials(run)
            ax_d.semilogy(t["interactions"], t["final_distance"], "o-", ms=3, lw=0.8, alpha=0.6, color=color,
                          label=LABELS.get(label, label) if j == 0 else None)  # fmt: skip
            for n, s, e in zip(t["interactions"], t["success"], t["exploration"], strict=True):
                if not e:
                    per_episode[int(n)].append(bool(s))
        xs = sorted(per_episode)
        rate = [np.mean(sum((per_episode[x] for x in xs[max(0, k - 2) : k + 3]), [])) for k in range(len(xs))]
        name = LABELS.get(label, label)
        ax_s.plot(xs, rate, "o-", ms=3, color=color, label=f"{name} ({len(runs)} seeds)")
    ax_d.axhline(metrics.SUCCESS_RADIUS, color="C3", ls=":", lw=1.2, label="success radius 1 cm")
    ax_s.axhline(metrics.TARGET_RATE, color="k", ls=":", lw=1, label="target: 90 % of episodes")
    for ax in (ax_d, ax_s):
        ax.axvline(
            metrics.TARGET_INTERACTIONS, color="k", ls="--", lw=1, label="target: ≤ 1,000 interactions"
        )
        ax.set_xlabel("environment interactions (from scratch, exploration included)")
    ax_d.set(ylabel="final fingertip-target distance [m]", title="Reacher-v5: distance at each episode's end")
    ax_s.set(ylabel="success rate (< 1 cm at the end), 5 episodes", ylim=(-0.03, 1.03),
             title="Reacher-v5: success per episode")  # fmt: skip
    ax_d.legend(fontsize=7)
    ax_s.legend(fontsize=7, loc="lower right")
    return save_figure(fig, out / "reacher.png")


def write_table(table: dict, out: Path) -> Path:
    lines = ["# Reacher-v5: success per seed", "",
             "Success: fingertip within 1 cm of the target at the episode's end. Rate after 1,000: "
             "the model-based episodes that start once 1,000 interactions were collected.", "",
             "| setting | seed | rate after 1,000 (episodes) | rate, all model-based | median final "
             "distance after 1,000 [m] | interactions | wall time [s] |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for label, row in table.items():
        for seed, s in row["seeds"].items():
            lines.append(
                f"| {label} | {seed} | {s['rate_after_1000']:.2f} ({s['episodes_after_1000']}) | "
                f"{s['rate_model_based']:.2f} | {s['median_final_distance_after_1000']:.4f} | "
                f"{s['interactions']} | {s['wall_s']:.0f} |"
            )
    lines += ["", "## Successful vs missed model-based episodes", "",
              "| setting | class | episodes | median RMS one-step error of q̇₂ [rad/s] | median peak |q̇| "
              "[rad/s] | episodes touching the elbow limit |", "|---|---|---|---|---|---|"]  # fmt: skip
    for label, row in table.items():
        for c, d in sorted(row["episodes"].items()):
            lines.append(
                f"| {label} | {c} | {d['episodes']} | {d['median_rms_qd2']:.2f} | "
                f"{d['median_peak_qd']:.1f} | {d['elbow_limit']} |"
            )
    R.atomic_write_json(out / "reacher.json", table)
    path = out / "reacher.md"
    R.atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())
    return path


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", type=Path)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    groups = gather(args.runs)
    args.out.mkdir(parents=True, exist_ok=True)
    print(draw(groups, args.out))
    print(write_table(summarise(groups), args.out))


if __name__ == "__main__":
    main()
