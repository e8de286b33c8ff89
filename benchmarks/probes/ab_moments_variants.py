"""A/B probe (issue 11): today's per-output moment step against restructured variants
(moments_variants.py), interleaved in one process and pinned to core 0, so the ratios hold
under load even where the absolute times do not. Not a ``trmbrl bench`` benchmark.

    python benchmarks/probes/ab_moments_variants.py [--dims 9 13 16] [--reps 400]
"""

import argparse
import os
import sys
from pathlib import Path

os.sched_setaffinity(0, {0})
sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from moments_variants import make  # noqa: E402

from bench_moments import synthetic  # noqa: E402
from trmbrl.models import LGMFF, rollout  # noqa: E402

U, H = 2, 3
VARIANTS = {"now": None, "A (C and a in one dot)": (1, 0, 0), "B (R and w in one dot)": (0, 1, 0)}
VARIANTS |= {"C (four n x n products in one dot)": (0, 0, 1), "A+B": (1, 1, 0), "A+B+C": (1, 1, 1)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dims", type=int, nargs="+", default=[9])
    ap.add_argument("--reps", type=int, default=400)
    args = ap.parse_args()
    for d in args.dims:
        X, Y = synthetic(400, d, seed=d)
        pred = LGMFF.with_hyperparameters(X, Y, lengthscales=1.5, noise=0.05, signal=1.0, num_frequencies=32)
        pred = pred.predictive
        target = jnp.linspace(-0.5, 0.5, d)
        rng = np.random.default_rng(0)
        args_ = (jnp.asarray(X[0, :d], jnp.float32), jnp.full(d, 0.01, jnp.float32))
        args_ += (jnp.asarray(rng.uniform(-1, 1, (H, U)), jnp.float32),)
        fns = {}
        for name, flags in VARIANTS.items():
            ro = rollout if flags is None else make(*flags)

            def loss(p, m0, v0, c, ro=ro):
                ms, vs = ro(p, m0, v0, c)
                return jnp.sum((ms - target) ** 2) + jnp.sum(vs)

            f, vg = jax.jit(loss), jax.jit(jax.value_and_grad(loss, argnums=3))
            f(pred, *args_).block_until_ready()
            vg(pred, *args_)[0].block_until_ready()
            fns[name] = (f, vg)
        times = {k: ([], []) for k in fns}
        import time

        for _ in range(args.reps):
            for k, (f, vg) in fns.items():
                t0 = time.perf_counter()
                f(pred, *args_).block_until_ready()
                times[k][0].append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                vg(pred, *args_)[0].block_until_ready()
                times[k][1].append(time.perf_counter() - t0)
        base_e, base_g = (np.median(t) for t in times["now"])
        print(f"D = {d}: median µs (ratio to now)")
        for k, (te, tg) in times.items():
            e, g = np.median(te), np.median(tg)
            print(
                f"  {k:36s} eval {1e6 * e:7.0f} ({e / base_e:.2f})"
                f"   value+grad {1e6 * g:7.0f} ({g / base_g:.2f})"
            )


if __name__ == "__main__":
    main()
