"""What the uneven ground did to each step of a learnt walk (Fig. 4.12, issue 13).

The robot does not see the ground (thesis line 1090: "unknown to the robot"). Its energy
state measures the CoM height above the support foot (Eq. 4.39's P_z), so a step onto a
higher or lower patch moves the potential energy it tracks by m|g|Δh, and the DS kick of
Eqs. 4.33-4.34 aims at E* from there. For the learnt trials started after ``--after`` s of
samples, per method, split into walks that reached their goal and walks that did not, this
replays each trial's saved ``qpos`` on its own ground (``info.terrain_seed``) and reads:

* **Δh**: at each touchdown (SS → DS), the ground under the landing foot minus the ground
  under the support foot [mm] (+: a step up);
* **the last touchdown before a failure**: |Δh| and whether it stepped down;
* **Spearman ρ** between |Δh| of a touchdown and |1ᵀE − E*| at the end of the DS that
  follows it: does the kick miss E* because of the step?

Usage::

    python scripts/biped_terrain_steps.py runs/fig4_12 --out docs/results/biped/robustness

Prints one table and writes ``<out>/terrain_steps.json`` (atomically) when ``--out`` is given.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from scipy.stats import spearmanr

from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab.config import config_from_dict
from trmbrl.tasks.biped import claims as C
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.gait import target_energy
from trmbrl.tasks.biped.phases import DS, SS
from trmbrl.tasks.biped.speeds import SpeedSchedule


def touchdowns(phase: np.ndarray) -> np.ndarray:
    """Indices of the first DS step after each SS."""
    phase = np.asarray(phase)
    return np.flatnonzero((phase[1:] == DS) & (phase[:-1] == SS)) + 1


def step_heights(env, arrays: dict) -> tuple[np.ndarray, np.ndarray]:
    """Per touchdown of one trial: Δh [m] and its index. The landing foot is the one that
    rose highest over the ground during the SS before it (the support foot stays on it)."""
    env.reset(options={"terrain_seed": int(np.asarray(arrays["info.terrain_seed"]).ravel()[0])})
    raw = env.unwrapped
    phase, qpos = np.asarray(arrays["info.phase"]), np.asarray(arrays["qpos"], dtype=np.float64)
    clearance = np.asarray(arrays["info.foot_clearance"], dtype=np.float64)
    idx = touchdowns(phase)
    dh = np.empty(len(idx))
    for j, i in enumerate(idx):
        ss_start = i - 1
        while ss_start > 0 and phase[ss_start - 1] == SS:
            ss_start -= 1
        landing = int(np.argmax(clearance[ss_start:i].max(axis=0)))
        raw.data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(raw.model, raw.data)
        x = np.array([raw.data.site_xpos[s][0] for s in raw._foot_site])
        ground = np.asarray(raw.ground_height(x), dtype=np.float64)
        dh[j] = ground[landing] - ground[1 - landing]
    return dh, idx


def ds_end_errors(arrays: dict, starts: np.ndarray, e_star: float) -> np.ndarray:
    """|1ᵀE − E*| [J] at the last step of the DS that begins at each of ``starts`` (NaN when
    the trial ended inside it)."""
    phase = np.asarray(arrays["info.phase"])
    total = np.asarray(arrays["info.energy"], dtype=np.float64).sum(axis=1)
    target = np.asarray(arrays.get("info.target_energy", np.full(len(phase), e_star)), dtype=np.float64)
    out = np.full(len(starts), np.nan)
    for j, i in enumerate(starts):
        end = i
        while end + 1 < len(phase) and phase[end + 1] == DS:
            end += 1
        if end + 1 < len(phase):
            out[j] = abs(total[end] - target[end])
    return out


def method_steps(runs: list[C.Run], after_s: float) -> dict:
    """Touchdown statistics over the late learnt trials of one terrain method."""
    exp = registry.get("fig4_12")
    groups = {k: {"trials": 0, "dh": [], "err": []} for k in ("reached", "failed")}
    last = []
    for run in runs:
        cfg = R.read_json(run.path / R.CONFIG)["config"]
        env = SpringBipedEnv(**config_from_dict(exp.config_cls, cfg).env_options())
        schedule = SpeedSchedule.parse(str(cfg.get("speed", "0.4")))
        e_star = target_energy(schedule.gait(schedule.speed(0)))
        for t, arrays in C.late_learnt_trials(run, after_s):
            dh, idx = step_heights(env, arrays)
            g = groups["reached" if t["success"] else "failed"]
            g["trials"] += 1
            g["dh"] += dh.tolist()
            g["err"] += ds_end_errors(arrays, idx, e_star).tolist()
            if not t["success"] and len(dh):
                last.append(float(dh[-1]))
    out: dict = {"seeds": [r.seed for r in runs]}
    for k, g in groups.items():
        dh, err = np.abs(np.array(g["dh"])), np.array(g["err"])
        ok = np.isfinite(err)
        rho = spearmanr(dh[ok], err[ok]) if ok.sum() > 2 else None
        out[k] = {
            "trials": g["trials"],
            "touchdowns": len(dh),
            "median_abs_dh_mm": float(np.median(dh) * 1e3) if len(dh) else float("nan"),
            "spearman_abs_dh_vs_ds_end_error": None if rho is None else float(rho.statistic),
            "spearman_p": None if rho is None else float(rho.pvalue),
        }
    last = np.array(last)
    failed = out["failed"]
    failed["last_touchdown_median_abs_dh_mm"] = float(np.median(np.abs(last)) * 1e3) if len(last) else None
    failed["last_touchdown_step_down_share"] = float((last < 0).mean()) if len(last) else None
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+", type=Path, help="sweep or run directories")
    ap.add_argument("--after", type=float, default=C.CLAIM_AFTER_S, help="samples before a trial [s]")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    groups = C.collect(R.finished_runs(args.dirs))
    terrain = {m: v for m, v in groups.items() if m.terrain and m.space != "none"}
    result = {m.label: method_steps(v, args.after) for m, v in terrain.items()}
    table = Table(title=f"Touchdowns of learnt trials started after {args.after:g} s of samples")
    for col in ("method", "walks", "trials", "touchdowns", "median |Δh| [mm]", "ρ(|Δh|, DS-end error)"):
        table.add_column(escape(col))
    table.add_column(escape("last touchdown before the failure: median |Δh| [mm], step-down share"))
    for label, r in result.items():
        for k in ("reached", "failed"):
            g = r[k]
            rho = g["spearman_abs_dh_vs_ds_end_error"]
            tail = ""
            if k == "failed" and g.get("last_touchdown_median_abs_dh_mm") is not None:
                share = g["last_touchdown_step_down_share"]
                tail = f"{g['last_touchdown_median_abs_dh_mm']:.1f}, {share:.0%}"
            rho_text = "–" if rho is None else f"{rho:+.2f} (p = {g['spearman_p']:.2g})"
            row = (label, k, str(g["trials"]), str(g["touchdowns"]), f"{g['median_abs_dh_mm']:.1f}", rho_text)
            table.add_row(*row, tail)
    Console(width=200).print(table)
    if args.out is not None:
        R.atomic_write_json(args.out / "terrain_steps.json", {"after_s": args.after, "methods": result})
    return result


if __name__ == "__main__":
    main()
