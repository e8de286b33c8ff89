"""Probe (issue 11): what one XLA CPU op of the moment step's size costs on this core.

Chains of 20 dependent ops on (9, 32, 32)-sized operands (the per-output D = 9, n = 32
step), pinned to core 0: a batched matrix product, the same as a broadcast-multiply-reduce,
a batched matrix-vector product, and expm1 + tanh element-wise. Prints µs per chain.

    python benchmarks/probes/xla_op_cost.py
"""

import os
import statistics
import time

os.sched_setaffinity(0, {0})
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402


def bench(name, f, *a, reps=2000):
    f = jax.jit(f)
    f(*a).block_until_ready()
    t = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f(*a).block_until_ready()
        t.append(time.perf_counter() - t0)
    print(f"{name:44s} min {1e6 * min(t):7.1f}  median {1e6 * statistics.median(t):7.1f} µs")


def chain(k, op):
    def f(x, v):
        for _ in range(k):
            v = jnp.tanh(op(x, v) * 0.01)
        return v

    return f


def main():
    x, v, w = jnp.ones((9, 32, 32)), jnp.ones((9, 32, 2)), jnp.ones((9, 32))
    bench(
        "20 x (batched (32,32)@(32,2) dot + tanh)",
        chain(20, lambda x, v: jnp.einsum("gkl,glj->gkj", x, v)),
        x,
        v,
    )
    bench(
        "20 x (same as multiply-reduce + tanh)",
        chain(20, lambda x, v: jnp.sum(x[..., None] * v[:, None], 2)),
        x,
        v,
    )
    bench(
        "20 x (batched (32,32)@(32,) dot + tanh)",
        chain(20, lambda x, w: jnp.einsum("gkl,gl->gk", x, w)),
        x,
        w,
    )
    bench(
        "20 x (same as multiply-reduce + tanh)", chain(20, lambda x, w: jnp.sum(x * w[:, None, :], 2)), x, w
    )
    bench("20 x (expm1 + tanh on 9 x 32 x 32)", chain(20, lambda x, _: jnp.expm1(x)), x, x)


if __name__ == "__main__":
    main()
