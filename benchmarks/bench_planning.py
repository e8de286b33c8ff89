"""Planning benchmarks (issue 3): toy learning, plan latency vs state size, real-time runner.

Sections (``--only`` picks some):

* ``toy``: the toy task from scratch, 5 seeds: trials until the mean tracking error is
  < 2 cm (target: within 8 trials in >= 4 of 5 seeds), and the wall time of a full 12-trial
  run (target <= 180 s).
* ``latency``: ``plan`` latency for D = 9, 13, 16 (U = 2, M = 65, H = 3) at 43 gradient
  iterations (target p99 <= 12.5 ms), seconds per iteration (one H-step prediction + loss +
  gradient), iterations per 25 ms, and the speed-up of D = 9 and 13 over D = 16 (thesis
  Table 4.3: 1.71x and 1.19x).
* ``optimisers``: gradient vs CEM on the toy task's learnt model: mean finite-horizon loss
  reached vs plan time, over the same states.
* ``realtime``: the real-time runner at 40 Hz on the toy task (dt = 25 ms) for 2 000 ticks:
  deadline misses and jitter.

Usage: ``python benchmarks/bench_planning.py [--only toy latency ...] [--quick] [--json F]``.
The machine may be shared: timings measured under contention are pessimistic.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import subprocess
import time
import types

import jax
import jax.numpy as jnp
import numpy as np
from rich.console import Console
from rich.table import Table

from trmbrl.learning.loop import learn
from trmbrl.learning.realtime import RealTimeRunner
from trmbrl.models import LGMFF, FitOptions
from trmbrl.planning import (
    PMPC,
    Belief,
    Box,
    Budget,
    CEMOptimizer,
    GradientOptimizer,
    QuadraticLoss,
)
from trmbrl.tasks.toy.task import TOY_LOOP, make_toy


def _toy(seed=0, trials=12, max_steps=100, **kw):
    """The toy task and its parts (task, env, state, planner, space, objective, config)."""
    loop = dataclasses.replace(TOY_LOOP, seed=seed, trials=trials, max_steps=max_steps)
    task = make_toy(loop=loop, **kw)
    phase = task.phases["main"]
    return types.SimpleNamespace(
        task=task,
        env=task.environment,
        state=task.state,
        planner=phase.planner,
        space=phase.space,
        objective=phase.loss,
        config=loop,
    )


console = Console()
TARGET_M = 0.02


def _fit(restarts=3):
    def fit(X, Y, key):
        return LGMFF.fit(X, Y, num_frequencies=32, key=key, options=FitOptions(restarts=restarts))

    return fit


def bench_toy(seeds, full_trials=12) -> dict:
    rows = []
    for seed in seeds:
        toy = _toy(seed=seed, trials=8)
        errs = []
        tic = time.perf_counter()
        learn(
            toy.task,
            toy.config,
            fit=_fit(),
            on_trial_end=lambda i, log, m: errs.append(float(log.extras["tracking_error"].mean())),
            stop=lambda i, log: log.extras["tracking_error"].mean() < TARGET_M,
        )
        hit = next((i + 1 for i, e in enumerate(errs) if e < TARGET_M), None)
        rows.append(
            {"seed": seed, "trials_to_2cm": hit, "errors_m": errs, "wall_s": time.perf_counter() - tic}
        )
        console.print(f"toy seed {seed}: trials to < 2 cm = {hit}, errors {np.round(errs, 4)}")
    toy = _toy(seed=seeds[0], trials=full_trials)
    errs = []
    tic = time.perf_counter()
    learn(
        toy.task,
        toy.config,
        fit=_fit(),
        on_trial_end=lambda i, log, m: errs.append(float(log.extras["tracking_error"].mean())),
    )
    full = time.perf_counter() - tic
    console.print(f"toy {full_trials}-trial run: {full:.1f} s, errors {np.round(errs, 4)}")
    ok = sum(r["trials_to_2cm"] is not None and r["trials_to_2cm"] <= 8 for r in rows)
    return {
        "seeds": rows,
        "seeds_within_8": ok,
        "full_run_s": full,
        "full_run_errors_m": errs,
        "full_run_trials": full_trials,
    }


def _synthetic_model(d, shared, u=2, n=200, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d + u))
    A = rng.normal(size=(d + u, d)) / np.sqrt(d + u)
    Y = X[:, :d] + 0.1 * np.tanh(X @ A)
    return LGMFF.fit(
        X,
        Y,
        num_frequencies=32,
        key=jax.random.key(seed),
        shared_features=shared,
        options=FitOptions(restarts=1, max_steps=20),
    )


def _time_plans(pmpc, model, space, d, reps, seed=0):
    rng = np.random.default_rng(seed)
    ps = pmpc.init(jax.random.key(0))
    b = Belief(jnp.asarray(rng.normal(size=d)), jnp.full(d, 1e-3))
    jax.block_until_ready(pmpc.plan(ps, b, model, space, 0))  # compile
    times = []
    for t in range(reps):
        b = Belief(jnp.asarray(rng.normal(size=d)), jnp.full(d, 1e-3))
        tic = time.perf_counter()
        u, ps, info = pmpc.plan(ps, b, model, space, t)
        jax.block_until_ready(u)
        times.append(time.perf_counter() - tic)
    return np.asarray(times)


def bench_latency(dims=(9, 13, 16), iterations=43, reps=200) -> dict:
    """Per D and feature mode: gradient (43 it) and CEM (1 it x 43 samples = 43 predictions)."""
    out = {}
    for shared in (True, False):
        for d in dims:
            model = _synthetic_model(d, shared)
            loss = QuadraticLoss.create(np.eye(d), 1e-3 * np.eye(2), np.zeros(d))
            space = Box.create(-1.0, 1.0, 2)
            grad = PMPC(loss, 3, 2, GradientOptimizer(Budget(iterations=iterations)))
            one = PMPC(loss, 3, 2, GradientOptimizer(Budget(iterations=1)))
            cem = PMPC(loss, 3, 2, CEMOptimizer(Budget(iterations=1), population=iterations, elites=6))
            t_g, t_1, t_c = (_time_plans(p, model, space, d, reps) for p in (grad, one, cem))
            # min is the least contention-sensitive estimate of the cost of an iteration
            per_it = max(1e-9, (t_g.min() - t_1.min()) / (iterations - 1))
            key = f"D{d}-{'shared' if shared else 'per-output'}"
            out[key] = {
                "d": d,
                "shared": shared,
                "iterations": iterations,
                "grad_p50_ms": 1e3 * np.median(t_g),
                "grad_p99_ms": 1e3 * np.percentile(t_g, 99),
                "grad_min_ms": 1e3 * t_g.min(),
                "s_per_iteration": per_it,
                "iterations_per_25ms": 0.025 / per_it,
                "cem43_p50_ms": 1e3 * np.median(t_c),
                "cem43_p99_ms": 1e3 * np.percentile(t_c, 99),
                "cem43_min_ms": 1e3 * t_c.min(),
            }
            console.print(
                f"{key}: gradient {iterations} it p50 {out[key]['grad_p50_ms']:.2f} / "
                f"p99 {out[key]['grad_p99_ms']:.2f} ms ({1e6 * per_it:.0f} µs/it); "
                f"CEM 43 predictions p50 {out[key]['cem43_p50_ms']:.2f} / "
                f"p99 {out[key]['cem43_p99_ms']:.2f} ms"
            )
        ref = out[f"D{max(dims)}-{'shared' if shared else 'per-output'}"]["s_per_iteration"]
        for d in dims:
            k = f"D{d}-{'shared' if shared else 'per-output'}"
            out[k]["speedup_vs_16"] = ref / out[k]["s_per_iteration"]
    return out


def _learnt_toy_model(seed=0, trials=3):
    toy = _toy(seed=seed, trials=trials)
    res = learn(toy.task, toy.config, fit=_fit(1))
    return toy, res


def bench_optimisers(reps=40) -> dict:
    toy, res = _learnt_toy_model()
    log = res.trials[-1]
    configs = [("gradient", GradientOptimizer(Budget(iterations=k)), f"{k} it") for k in (5, 10, 20, 43)]
    configs += [
        ("cem", CEMOptimizer(Budget(iterations=k), population=64), f"{k} it x 64") for k in (2, 5, 10)
    ]
    rows = []
    for family, opt, label in configs:
        pmpc = PMPC(toy.objective, 3, 2, opt)
        ps = pmpc.init(jax.random.key(0))
        b0 = Belief.observed(jnp.asarray(log.states[0]))
        jax.block_until_ready(pmpc.plan(ps, b0, res.model, toy.space, 0))
        costs, times = [], []
        for t in range(reps):  # fresh (cold) start at each logged state: same problem for all
            b = Belief.observed(jnp.asarray(log.states[t]))
            tic = time.perf_counter()
            _, _, info = pmpc.plan(pmpc.init(jax.random.key(t)), b, res.model, toy.space, t)
            jax.block_until_ready(info.cost)
            times.append(time.perf_counter() - tic)
            costs.append(float(info.cost))
        rows.append(
            {
                "optimizer": family,
                "budget": label,
                "mean_cost_m": float(np.mean(costs)),
                "p50_ms": 1e3 * float(np.median(times)),
            }
        )
    return {"rows": rows}


def _bare_loop_jitter(ticks, rate) -> dict:
    """Baseline: the same sleep-then-spin tick loop with no env, worker or JAX."""
    period, lat = 1.0 / rate, []
    start = time.perf_counter()
    for t in range(ticks):
        due = start + t * period
        while (now := time.perf_counter()) < due - 0.0005:
            time.sleep(max(0.0, due - now - 0.0005))
        while time.perf_counter() < due:
            pass
        lat.append(time.perf_counter() - due)
    lat = 1e3 * np.asarray(lat)
    return {
        "bare_jitter_p99_ms": float(np.percentile(lat, 99)),
        "bare_jitter_max_ms": float(lat.max()),
        "bare_late_ticks": int(np.sum(lat > 1e3 * period)),
    }


def bench_realtime(ticks=2000, rate=40.0) -> dict:
    dt = 1.0 / rate
    toy = _toy(dt=dt, max_steps=ticks + 10, iterations=20)
    # a model of the 25 ms dynamics from 400 random samples
    rng = np.random.default_rng(0)
    obs, info = toy.env.reset(seed=0)
    X, Y = [], []
    x = toy.state(obs, info)
    for _ in range(400):
        u = rng.uniform(-toy.env.u_max, toy.env.u_max, 2)
        obs, *_, info = toy.env.step(u)
        x2 = toy.state(obs, info)
        X.append(np.concatenate([x, u]))
        Y.append(x2)
        x = x2
    model = _fit(1)(np.asarray(X), np.asarray(Y), jax.random.key(0))
    runner = RealTimeRunner(toy.task, rate_hz=rate)  # compiles before the clock starts
    _, log = runner.run_trial({"main": model}, ticks=ticks, seed=0)
    s = log.summary()
    s.update(_bare_loop_jitter(min(ticks, 400), rate))
    console.print(
        f"real-time {rate:.0f} Hz x {s['ticks']}: misses {s['deadline_misses']}, "
        f"jitter p99 {s['jitter_p99_ms']:.3f} ms, plan p99 {s['plan_p99_ms']:.2f} ms"
    )
    return s


def _meta() -> dict:
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=False
        ).stdout.strip()
    except OSError:
        sha = ""
    return {
        "git_sha": sha,
        "cpu": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "load_avg": os.getloadavg(),
        "jax": jax.__version__,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--only",
        nargs="*",
        default=["toy", "latency", "optimisers", "realtime"],
        choices=["toy", "latency", "optimisers", "realtime"],
    )
    p.add_argument("--quick", action="store_true", help="fewer seeds/reps/ticks (development)")
    p.add_argument("--json", type=str, default=None, help="write results to this file")
    a = p.parse_args()
    res = {"meta": _meta()}
    if "toy" in a.only:
        res["toy"] = bench_toy([0, 1] if a.quick else [0, 1, 2, 3, 4], 4 if a.quick else 12)
    if "latency" in a.only:
        res["latency"] = bench_latency(reps=30 if a.quick else 200)
    if "optimisers" in a.only:
        res["optimisers"] = bench_optimisers(reps=10 if a.quick else 40)
    if "realtime" in a.only:
        res["realtime"] = bench_realtime(ticks=200 if a.quick else 2000)
    res["meta"]["load_avg_end"] = os.getloadavg()

    t = Table(title="bench_planning (targets from issue 3; shared CPU, timings pessimistic)")
    for c in ("metric", "value", "target", "met"):
        t.add_column(c)

    def row(name, value, target, met):
        t.add_row(name, value, target, "yes" if met else "NO")

    if "toy" in res:
        r = res["toy"]
        n = len(r["seeds"])
        row(
            "toy: seeds < 2 cm within 8 trials",
            f"{r['seeds_within_8']}/{n}",
            f">= {4 if n == 5 else n - 1}/{n}",
            r["seeds_within_8"] >= (4 if n == 5 else n - 1),
        )
        row(
            f"toy: {r['full_run_trials']}-trial run",
            f"{r['full_run_s']:.1f} s",
            "<= 180 s",
            r["full_run_s"] <= 180,
        )
    if "latency" in res:
        for k, r in res["latency"].items():
            row(
                f"plan p99, {k}, gradient {r['iterations']} it",
                f"{r['grad_p99_ms']:.2f} ms (p50 {r['grad_p50_ms']:.2f})",
                "<= 12.5 ms",
                r["grad_p99_ms"] <= 12.5,
            )
            row(
                f"plan p99, {k}, CEM 43 predictions",
                f"{r['cem43_p99_ms']:.2f} ms (p50 {r['cem43_p50_ms']:.2f})",
                "<= 12.5 ms",
                r["cem43_p99_ms"] <= 12.5,
            )
            row(
                f"gradient iterations per 25 ms, {k}",
                f"{r['iterations_per_25ms']:.0f}",
                ">= 43",
                r["iterations_per_25ms"] >= 43,
            )
            if r["d"] in (9, 13):
                ref = {9: 1.71, 13: 1.19}[r["d"]]
                row(f"speed-up vs D=16, {k}", f"{r['speedup_vs_16']:.2f}x", f"thesis {ref}x", True)
    if "realtime" in res:
        r = res["realtime"]
        row(
            f"real-time 40 Hz misses / {r['ticks']} ticks",
            str(r["deadline_misses"]),
            "0",
            r["deadline_misses"] == 0,
        )
        row(
            "real-time jitter p99 / max",
            f"{r['jitter_p99_ms']:.3f} / {r['jitter_max_ms']:.3f} ms",
            "report",
            True,
        )
        row(
            "baseline: bare tick loop jitter p99 / max",
            f"{r['bare_jitter_p99_ms']:.3f} / {r['bare_jitter_max_ms']:.3f} ms",
            "report",
            True,
        )
    console.print(t)
    if "optimisers" in res:
        t2 = Table(title="optimisers on the toy task's learnt model (same states, cold start)")
        for c in ("optimizer", "budget", "mean H-step loss [m]", "plan p50 [ms]"):
            t2.add_column(c)
        for r in res["optimisers"]["rows"]:
            t2.add_row(r["optimizer"], r["budget"], f"{r['mean_cost_m']:.5f}", f"{r['p50_ms']:.2f}")
        console.print(t2)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=2, default=float)


if __name__ == "__main__":
    main()
