"""Benchmark of LGM-FF fitting and moment-matched rollouts (issue: foundation).

Measures, in one run and on this machine:
  * fit time (hyperparameters + posterior) for N in {1000, 5000, 20000}, D=9, U=2, n=32;
  * one H=3 rollout evaluation (moment matching + a quadratic loss) and its
    value-and-gradient, for D in {6, 9, 13, 16}, per-output and shared features;
  * batched throughput over 256 control sequences (vmap);
  * the literal NumPy transcription of Eq. (A.1)-(A.7) as a baseline, same run.

Rollouts run in JAX's default float32 unless --x64 is given; fitting always uses float64.

    python benchmarks/bench_moments.py [--json] [--quick] [--x64] [--pin CORE] [--skip-fit]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

if "--pin" in sys.argv:  # before JAX is imported, so every thread it starts inherits it
    os.sched_setaffinity(0, {int(sys.argv[sys.argv.index("--pin") + 1])})

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

from trmbrl.models import LGMFF, rollout  # noqa: E402
from trmbrl.models.reference import rollout_reference  # noqa: E402

U, N_FREQ, H = 2, 32, 3


def synthetic(n: int, d: int, seed: int = 0):
    """Smooth nonlinear dynamics x' = x + 0.1 tanh(A [x, u]) + noise."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, d + U))
    A = rng.normal(size=(d + U, d))
    Y = X[:, :d] + 0.1 * np.tanh(X @ A) + 0.01 * rng.normal(size=(n, d))
    return X, Y


def timed(fn, reps: int) -> list[float]:
    fn()  # compile and warm up
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def bench_fit(sizes, d=9):
    rows = []
    for n in sizes:
        X, Y = synthetic(n, d, seed=n)
        t0 = time.perf_counter()
        LGMFF.fit(X, Y, num_frequencies=N_FREQ, key=jax.random.key(0))
        first = time.perf_counter() - t0
        X2, Y2 = synthetic(n, d, seed=n + 1)  # same shapes, new data: no compilation
        t0 = time.perf_counter()
        LGMFF.fit(X2, Y2, num_frequencies=N_FREQ, key=jax.random.key(1))
        rows.append({"N": n, "first_s": first, "warm_s": time.perf_counter() - t0})
    return rows


def make_loss(model, d):
    target = jnp.linspace(-0.5, 0.5, d)

    def loss(mean0, var0, controls):
        means, variances = rollout(model, mean0, var0, controls)
        return jnp.sum((means - target) ** 2) + jnp.sum(variances)

    return loss


def bench_rollouts(dims, reps):
    """Single evaluations first for every size, then the batched and NumPy passes: a large
    batched computation leaves XLA's worker threads spinning, which would slow the
    single-evaluation timings that follow it on a small machine."""
    cases = []
    for d in dims:
        X, Y = synthetic(400, d, seed=d)
        for shared in (False, True):
            model = LGMFF.with_hyperparameters(
                X, Y, lengthscales=1.5, noise=0.05, signal=1.0, num_frequencies=N_FREQ,
                shared_features=shared)
            loss = make_loss(model, d)
            args = (jnp.asarray(X[0, :d]), jnp.zeros(d),
                    jnp.asarray(np.random.default_rng(0).uniform(-1, 1, (H, U))))
            cases.append((d, shared, model, loss, args, X))
    rows = []
    for d, shared, model, loss, args, X in cases:
        f = jax.jit(loss)
        vg = jax.jit(jax.value_and_grad(loss, argnums=2))
        t_eval = timed(lambda: f(*args).block_until_ready(), reps)
        t_grad = timed(lambda: vg(*args)[0].block_until_ready(), reps)
        rows.append({"D": d, "features": "shared" if shared else "per-output",
                     "eval_us": 1e6 * statistics.median(t_eval),
                     "eval_p99_us": 1e6 * float(np.percentile(t_eval, 99)),
                     "value_grad_us": 1e6 * statistics.median(t_grad)})
    for row, (d, shared, model, loss, args, X) in zip(rows, cases):
        batch = jnp.asarray(np.random.default_rng(1).uniform(-1, 1, (256, H, U)))
        fb = jax.jit(jax.vmap(loss, in_axes=(None, None, 0)))
        t_batch = timed(lambda: fb(args[0], args[1], batch).block_until_ready(),
                        max(5, reps // 50))
        row["batch256_eval_per_s"] = 256 / statistics.median(t_batch)
        if not shared:
            ref = timed(lambda: rollout_reference(model, np.asarray(X[0, :d]), np.zeros(d),
                                                  np.asarray(args[2])), 5)
            row["numpy_reference_us"] = 1e6 * statistics.median(ref)
            row["speedup_vs_numpy"] = row["numpy_reference_us"] / row["eval_us"]
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON instead of tables")
    ap.add_argument("--quick", action="store_true", help="smaller sizes, fewer repetitions")
    ap.add_argument("--x64", action="store_true", help="run rollouts in float64")
    ap.add_argument("--pin", type=int, default=None, metavar="CORE",
                    help="pin the process to one core (steadier latency on small VMs)")
    ap.add_argument("--skip-fit", action="store_true", help="only the rollout benchmarks")
    args = ap.parse_args(argv)
    if args.x64:
        jax.config.update("jax_enable_x64", True)
    sizes = (1000, 5000) if args.quick else (1000, 5000, 20000)
    reps = 200 if args.quick else 2000
    result = {
        "host": platform.node(), "cpus": os.cpu_count(), "jax": jax.__version__,
        "dtype": "float64" if args.x64 else "float32",
        "rollouts": bench_rollouts((6, 9, 13, 16), reps),
        "fit": [] if args.skip_fit else bench_fit(sizes),
        "pinned_core": args.pin,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    con = Console()
    pin = "all cores" if args.pin is None else f"pinned to core {args.pin}"
    t = Table(title=f"H={H} rollout + quadratic loss ({result['dtype']}, M={2 * N_FREQ + 1}, "
                    f"U={U}, {pin}), median")
    for col in ("D", "features", "eval µs", "value+grad µs", "256-batch evals/s",
                "NumPy ref µs", "speed-up"):
        t.add_column(col, justify="right")
    for r in result["rollouts"]:
        t.add_row(str(r["D"]), r["features"], f"{r['eval_us']:.1f}", f"{r['value_grad_us']:.1f}",
                  f"{r['batch256_eval_per_s']:.0f}",
                  f"{r['numpy_reference_us']:.0f}" if "numpy_reference_us" in r else "-",
                  f"{r['speedup_vs_numpy']:.0f}×" if "speedup_vs_numpy" in r else "-")
    con.print(t)
    t = Table(title=f"Fit with hyperparameters (D=9, U={U}, M={2 * N_FREQ + 1}, float64)")
    for col in ("N", "first call s (incl. compile)", "warm s"):
        t.add_column(col, justify="right")
    for r in result["fit"]:
        t.add_row(str(r["N"]), f"{r['first_s']:.2f}", f"{r['warm_s']:.2f}")
    con.print(t)
    return 0


if __name__ == "__main__":
    sys.exit(main())
