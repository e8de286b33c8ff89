"""Cost and success against environment interactions, with the peer's published number.

``python -m trmbrl.tasks.gymnasium.figures RUNS_DIR --peer 100 --out DIR`` reads every run
under RUNS_DIR (a sweep or run directories of one Gymnasium experiment), groups them by
setting and writes:

- ``interactions.png``: left, each seed's per-episode cost against the interactions
  collected by that episode's end; right, the fraction of seeds solved against the
  interactions to success (each seed's ``settle_at``), with the peer's number drawn as a
  vertical reference line;
- ``interactions.md`` and ``interactions.json``: the interactions to success per seed and
  setting, how many seeds are within the peer's number, and per model-based episode the
  one-step model error (RMS of the predicted mean against the outcome, per state entry)
  next to the predicted standard deviation: what bounds a missed target.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np

from trmbrl.lab import results as R
from trmbrl.lab.plots import new_figure, save_figure


def gather(directory: str | Path) -> dict[str, dict[int, dict[str, np.ndarray]]]:
    """setting -> seed -> per-trial columns of every run under ``directory``; a single run
    (setting ``base``) is labelled by the folder that holds it."""
    out: dict[str, dict[int, dict]] = defaultdict(dict)
    for run in R.find_runs(directory):
        cfg = R.read_json(run / R.CONFIG)
        trials = R.load_trials(run)
        if trials:
            setting = cfg.get("setting", "base")
            out[run.parent.name if setting == "base" else setting][int(cfg["seed"])] = trials
    return dict(out)


def to_success(trials: dict[str, np.ndarray], event: str = "settle_at") -> float:
    """Interactions to the first success of one run (NaN if it never succeeded); ``event``
    is the per-trial column holding the interaction of the success (Pendulum:
    ``settle_at``, MountainCar: ``goal_at``)."""
    ok = np.asarray(trials["success"], dtype=bool)
    return float(np.asarray(trials[event])[np.argmax(ok)]) if ok.any() else float("nan")


def model_error(run_dir: str | Path) -> list[dict]:
    """Per model-based trial of a run: RMS one-step error and mean predicted std per entry."""
    rows = []
    trials = R.load_trials(run_dir)
    for k in np.asarray(trials.get("trial", []), dtype=int):
        a = R.load_arrays(run_dir, int(k))
        if bool(a["exploration"]):
            continue
        err = a["predicted_mean"] - a["next_states"]
        rows.append(
            {
                "trial": int(k),
                "rms": np.sqrt(np.mean(err**2, axis=0)).tolist(),
                "std": np.mean(np.sqrt(a["predicted_var"]), axis=0).tolist(),
            }
        )
    return rows


def summarise(groups, peer: float, event: str = "settle_at") -> dict[str, dict]:
    """Per setting: interactions to success per seed, solved count, within-peer count."""
    table = {}
    for setting, runs in sorted(groups.items()):
        per_seed = {seed: to_success(t, event) for seed, t in sorted(runs.items())}
        vals = np.array(list(per_seed.values()))
        table[setting] = {
            "interactions_to_success": per_seed,
            "seeds": len(vals),
            "solved": int(np.isfinite(vals).sum()),
            "within_peer": int(np.sum(vals <= peer)),
            "median": float(np.nanmedian(vals)) if np.isfinite(vals).any() else float("nan"),
        }
    return table


def draw(
    groups,
    peer: float,
    out: Path,
    *,
    title: str,
    cost: str = "cost",
    cost_label: str = "mean cost per step (Gymnasium's -reward)",
    event: str = "settle_at",
    reference: str = "peer",
) -> Path:
    """Write ``interactions.png`` (see the module docstring)."""
    fig, (ax_c, ax_s) = new_figure(2, width=5.5, height=3.8)
    colors = {}
    budget = max(float(np.max(t["interactions"])) for runs in groups.values() for t in runs.values())
    for i, (setting, runs) in enumerate(sorted(groups.items())):
        color = colors.setdefault(setting, f"C{i}")
        for j, (_seed, t) in enumerate(sorted(runs.items())):
            ax_c.plot(
                t["interactions"],
                t[cost],
                "o-",
                color=color,
                alpha=0.5,
                lw=1,
                label=setting if j == 0 else None,
            )
        vals = np.sort([to_success(t, event) for t in runs.values()])
        n = len(vals)
        solved = vals[np.isfinite(vals)]
        frac = np.arange(1, len(solved) + 1) / n
        ax_s.step(
            np.r_[0.0, solved, budget],
            np.r_[0.0, frac, frac[-1] if n and len(frac) else 0],
            where="post",
            color=color,
            label=f"{setting} ({len(solved)}/{n} seeds)",
        )
    for ax in (ax_c, ax_s):
        ax.axvline(peer, color="k", ls="--", lw=1, label=f"{reference}: {peer:g} interactions")
        ax.set_xlabel("environment interactions (from scratch, exploration included)")
    ax_c.set(ylabel=cost_label, title=f"{title}: {cost} per episode")
    ax_s.set(ylabel="fraction of seeds solved", ylim=(-0.03, 1.03), title=f"{title}: interactions to success")
    ax_c.legend(fontsize=8)
    ax_s.legend(fontsize=8, loc="lower right")
    return save_figure(fig, out / "interactions.png")


def write_table(table: dict, peer: float, out: Path, title: str, reference: str = "peer") -> Path:
    """``interactions.md`` and ``interactions.json``."""
    lines = [
        f"# {title}: interactions to success per seed",
        "",
        f"Reference ({reference}): {peer:g} interactions. NaN: not solved within the run's budget.",
        "",
        f"| setting | seeds solved | within {reference} | median | per seed |",
        "|---|---|---|---|---|",
    ]
    for setting, row in table.items():
        per = ", ".join(f"{s}: {v:g}" for s, v in row["interactions_to_success"].items())
        lines.append(
            f"| {setting} | {row['solved']}/{row['seeds']} | {row['within_peer']}/"
            f"{row['seeds']} | {row['median']:g} | {per} |"
        )
    R.atomic_write_json(out / "interactions.json", {"peer": peer, "settings": table})
    path = out / "interactions.md"
    R.atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())
    return path


def write_model_error(directory: str | Path, out: Path) -> Path:
    """``model_error.md``: the one-step model error of every model-based episode."""
    lines = [
        "# One-step model error per model-based episode",
        "",
        "RMS of (predicted mean - outcome) and mean predicted std, per state entry.",
        "",
        "| run | trial | RMS | predicted std |",
        "|---|---|---|---|",
    ]
    for run in R.find_runs(directory):
        for row in model_error(run):
            fmt = ", ".join
            lines.append(
                f"| {run.relative_to(directory)} | {row['trial']} | "
                f"{fmt(f'{v:.3g}' for v in row['rms'])} | "
                f"{fmt(f'{v:.3g}' for v in row['std'])} |"
            )
    path = out / "model_error.md"
    R.atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())
    return path


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", type=Path)
    p.add_argument("--peer", type=float, required=True, help="the peer's interactions")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--title", default="Pendulum-v1")
    p.add_argument("--event", default="settle_at", help="per-trial column: interaction of the success")
    p.add_argument("--cost", default="cost", help="per-trial column drawn against interactions")
    p.add_argument("--cost-label", default="mean cost per step (Gymnasium's -reward)")
    p.add_argument("--reference", default="peer", help="what the --peer line is, for its label")
    args = p.parse_args(argv)
    groups = gather(args.runs)
    args.out.mkdir(parents=True, exist_ok=True)
    table = summarise(groups, args.peer, args.event)
    print(
        draw(
            groups,
            args.peer,
            args.out,
            title=args.title,
            cost=args.cost,
            cost_label=args.cost_label,
            event=args.event,
            reference=args.reference,
        )
    )
    print(write_table(table, args.peer, args.out, args.title, args.reference))
    print(write_model_error(args.runs, args.out))


if __name__ == "__main__":
    main()
