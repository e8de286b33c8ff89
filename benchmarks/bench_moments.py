"""Benchmark of LGM-FF fitting and moment-matched rollouts (issue: foundation).

Measures, in one run and on this machine:
  * fit time (hyperparameters + posterior) for N in {1000, 5000, 20000}, D=9, U=2, n=32;
  * one H=3 rollout evaluation (moment matching + a quadratic loss) and its
    value-and-gradient, for D in {6, 9, 13, 16}, per-output and shared features;
  * batched throughput over 256 control sequences (vmap);
  * the literal NumPy transcription of Eq. (A.1)-(A.7) as a baseline, same run.

Rollouts run in JAX's default float32 unless --x64 is given; fitting always uses float64.

  * the peer baseline: exact moment matching through a full SE-kernel GP (PILCO's model
    class, Deisenroth & Rasmussen's equations) at N = 500 / 2,000 / 19,200, same run;
  * fit at N = 400 in a first and a second process (persistent compilation cache) and a
    new N in the same process.

    python benchmarks/bench_moments.py [--json] [--quick] [--x64] [--pin CORE] [--skip-fit]
                                       [--skip-gp] [--gp-sizes N ...]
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
                X, Y, lengthscales=1.5, noise=0.05, signal=1.0, num_frequencies=N_FREQ, shared_features=shared
            )
            loss = make_loss(model, d)
            args = (
                jnp.asarray(X[0, :d]),
                jnp.zeros(d),
                jnp.asarray(np.random.default_rng(0).uniform(-1, 1, (H, U))),
            )
            cases.append((d, shared, model, loss, args, X))
    rows = []
    for d, shared, model, loss, args, X in cases:
        f = jax.jit(loss)
        vg = jax.jit(jax.value_and_grad(loss, argnums=2))
        t_eval = timed(lambda: f(*args).block_until_ready(), reps)
        t_grad = timed(lambda: vg(*args)[0].block_until_ready(), reps)
        rows.append(
            {
                "D": d,
                "features": "shared" if shared else "per-output",
                "eval_us": 1e6 * statistics.median(t_eval),
                "eval_min_us": 1e6 * min(t_eval),
                "value_grad_min_us": 1e6 * min(t_grad),
                "eval_p99_us": 1e6 * float(np.percentile(t_eval, 99)),
                "value_grad_us": 1e6 * statistics.median(t_grad),
            }
        )
    for row, (d, shared, model, loss, args, X) in zip(rows, cases):
        batch = jnp.asarray(np.random.default_rng(1).uniform(-1, 1, (256, H, U)))
        fb = jax.jit(jax.vmap(loss, in_axes=(None, None, 0)))
        t_batch = timed(lambda: fb(args[0], args[1], batch).block_until_ready(), max(5, reps // 50))
        row["batch256_eval_per_s"] = 256 / statistics.median(t_batch)
        fm = jax.jit(lambda z: jax.lax.map(lambda c: loss(args[0], args[1], c), z, batch_size=16))
        t_map = timed(lambda: fm(batch).block_until_ready(), max(5, reps // 50))
        row["batch256_map16_eval_per_s"] = 256 / statistics.median(t_map)
        if not shared:
            ref = timed(
                lambda: rollout_reference(model, np.asarray(X[0, :d]), np.zeros(d), np.asarray(args[2])), 5
            )
            row["numpy_reference_us"] = 1e6 * statistics.median(ref)
            row["speedup_vs_numpy"] = row["numpy_reference_us"] / row["eval_us"]
    return rows


# ---------------------------------------------------------------- peer baseline: exact GP
class ExactGP:
    """A full SE-kernel GP per output (the PILCO model class), NumPy float64, raw units.

    k_a(x, x') = α_a² exp(-½ (x - x')ᵀ Λ_a⁻¹ (x - x')), β_a = (K_a + σ_a² I)⁻¹ (y_a - m_a).
    With ``solve=False`` (N = 19,200: nine 19,200² inverses take hours on one core and
    26 GB) K⁻¹ is a stand-in matrix shared by the outputs: the rollout's arithmetic, and
    so its time, does not depend on its values.
    """

    def __init__(self, X, Y, lengthscales, signal, noise, solve=True, seed=0):
        self.X, self.m = X, Y.mean(0)
        self.lam = np.asarray(lengthscales, np.float64) ** 2  # (D, Din): Λ_a diagonals
        self.alpha2 = np.asarray(signal, np.float64) ** 2
        n, d = X.shape[0], Y.shape[1]
        if solve:
            self.kinv, self.beta = [], []
            for a in range(d):
                r = (X[:, None, :] - X[None, :, :]) ** 2 / self.lam[a]
                K = self.alpha2[a] * np.exp(-0.5 * r.sum(-1)) + noise[a] ** 2 * np.eye(n)
                kinv = np.linalg.inv(K)
                self.kinv.append(kinv)
                self.beta.append(kinv @ (Y[:, a] - self.m[a]))
        else:
            rng = np.random.default_rng(seed)
            self.kinv = [rng.standard_normal((n, n)) / n] * d  # one 2.9 GB matrix at 19,200
            self.beta = [rng.normal(size=n) for _ in range(d)]

    def propagate(self, mean, var, u, chunk=2048):
        """Deisenroth & Rasmussen's exact moments for x̃ ~ N([μ, u], diag[σ², 0]):

            μ'_a = βᵀq,  q_i = α² |ΣΛ⁻¹ + I|^{-½} exp(-½ νᵢᵀ(Σ + Λ)⁻¹νᵢ),  νᵢ = xᵢ - μ̃
            σ'²_a = α² - tr((K + σ²I)⁻¹Q) + βᵀQβ - μ'²_a,
            Q_ij = k(xᵢ, μ̃) k(xⱼ, μ̃) |R|^{-½} exp(½ zᵢⱼᵀ R⁻¹ Σ zᵢⱼ),
            R = 2ΣΛ⁻¹ + I,  zᵢⱼ = Λ⁻¹(νᵢ + νⱼ).

        With diagonal Σ and Λ, ½ zᵢⱼᵀR⁻¹Σzᵢⱼ = gᵢ + gⱼ + uᵢᵀ diag(c) uⱼ with uᵢ = νᵢ/Λ,
        c = Σ/R and gᵢ = ½ Σ_d c_d u_id², so Q is built from one rank-Din product per row
        block (O(N² Din) and O(N²) exponentials per output, in row blocks of ``chunk``).
        """
        mu = np.concatenate([mean, u])
        sig = np.concatenate([var, np.zeros_like(u)])
        nu = self.X - mu
        d = len(mean)
        out_m, out_v = np.empty(d), np.empty(d)
        for a in range(d):
            lam = self.lam[a]
            q = (
                self.alpha2[a]
                / np.sqrt(np.prod(sig / lam + 1.0))
                * np.exp(-0.5 * np.sum(nu**2 / (sig + lam), axis=1))
            )
            mean_a = self.beta[a] @ q
            log_k = np.log(self.alpha2[a]) - 0.5 * np.sum(nu**2 / lam, axis=1)
            R = 2.0 * sig / lam + 1.0
            c = sig / R
            uu = nu / lam
            g = 0.5 * np.sum(c * uu**2, axis=1) + log_k
            uc = uu * c
            beta, kinv = self.beta[a], self.kinv[a]
            quad, trace = 0.0, 0.0
            for s in range(0, len(nu), chunk):
                blk = slice(s, s + chunk)
                Q = np.exp(g[blk, None] + g[None, :] + uc[blk] @ uu.T)
                quad += beta[blk] @ (Q @ beta)
                trace += np.sum(kinv[blk] * Q)
            det = 1.0 / np.sqrt(np.prod(R))
            out_m[a] = self.m[a] + mean_a
            out_v[a] = self.alpha2[a] - det * trace + det * quad - mean_a**2
        return out_m, out_v

    def rollout(self, mean, var, controls):
        for u in controls:
            mean, var = self.propagate(mean, var, u)
        return mean, var

    def predict(self, Xs):
        """Mean and variance at deterministic inputs, (B, D) each (for the MC check)."""
        d = len(self.m)
        mean, var = np.empty((len(Xs), d)), np.empty((len(Xs), d))
        for a in range(d):
            r = ((Xs[:, None, :] - self.X[None, :, :]) ** 2 / self.lam[a]).sum(-1)
            ks = self.alpha2[a] * np.exp(-0.5 * r)
            mean[:, a] = self.m[a] + ks @ self.beta[a]
            var[:, a] = self.alpha2[a] - np.einsum("bi,ij,bj->b", ks, self.kinv[a], ks)
        return mean, var


def _gp_for(n, d=9, solve=True):
    X, Y = synthetic(n, d, seed=n)
    sx, sy = X.std(0), (Y - Y.mean(0)).std(0)
    ls = np.broadcast_to(1.5 * sx, (d, d + U))
    return ExactGP(X, Y, ls, 1.0 * sy, 0.05 * sy, solve=solve), X


def check_gp_against_monte_carlo(num_mc=20000, seed=0) -> float:
    """Largest |moment-matched - Monte Carlo| / MC standard error over the outputs' means
    and variances of one step at N = 300 (guards the baseline's equations)."""
    gp, X = _gp_for(300)
    d = 9
    rng = np.random.default_rng(seed)
    mean, var, u = X[0, :d], np.full(d, 0.05), X[0, d:]
    mm, mv = gp.propagate(mean, var, u)
    xs = mean + np.sqrt(var) * rng.standard_normal((num_mc, d))
    pm, pv = gp.predict(np.concatenate([xs, np.broadcast_to(u, (num_mc, U))], axis=1))
    mc_mean = pm.mean(0)
    z = pv + (pm - mc_mean) ** 2
    err_m = np.abs(mm - mc_mean) / (pm.std(0) / np.sqrt(num_mc))
    err_v = np.abs(mv - z.mean(0)) / (z.std(0) / np.sqrt(num_mc))
    return float(max(err_m.max(), err_v.max()))


def bench_exact_gp(sizes=(500, 2000, 19200), d=9):
    rows = []
    controls = np.random.default_rng(0).uniform(-1, 1, (H, U))
    for n in sizes:
        gp, X = _gp_for(n, d, solve=n <= 2000)
        reps = 5 if n <= 2000 else 2
        t = []
        for _ in range(reps):  # NumPy: nothing to compile, so no warm-up run
            t0 = time.perf_counter()
            gp.rollout(X[0, :d], np.zeros(d), controls)
            t.append(time.perf_counter() - t0)
        rows.append(
            {
                "N": n,
                "rollout_s_min": min(t),
                "rollout_s_median": statistics.median(t),
                "reps": reps,
                "solved": n <= 2000,
            }
        )
    return rows


_FIT_PROCESS = """
import sys, time
t0 = time.perf_counter()
from trmbrl import compilation_cache
compilation_cache.enable()
import jax, numpy as np
sys.path.insert(0, {here!r})
from bench_moments import synthetic
from trmbrl.models import LGMFF
t1 = time.perf_counter()
X, Y = synthetic(400, 1, seed=1)
LGMFF.fit(X, Y, num_frequencies=32)
t2 = time.perf_counter()
X, Y = synthetic(1000, 1, seed=2)
LGMFF.fit(X, Y, num_frequencies=32)
t3 = time.perf_counter()
print(t2 - t1, t3 - t2, t1 - t0)
"""


def bench_fit_processes(reps=2):
    """Fit at N = 400 (3 inputs: 1 state + 2 controls) in a fresh process with an empty
    compilation cache, then in a second process with the cache it left, and a new N =
    1,000 after it in the same process. Returns min over ``reps`` of each."""
    import subprocess
    import tempfile

    here = os.path.dirname(os.path.abspath(__file__))
    code = _FIT_PROCESS.format(here=here)
    rows = []
    for _ in range(reps):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, TRMBRL_COMPILATION_CACHE=cache)
            env.pop("JAX_COMPILATION_CACHE_DIR", None)
            runs = [
                subprocess.run(
                    [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
                ).stdout.split()
                for _ in range(2)
            ]
        first, second = (list(map(float, r)) for r in runs)
        rows.append(
            {
                "first_process_s": first[0],
                "second_process_s": second[0],
                "new_n_same_process_s": second[1],
                "import_s": second[2],
            }
        )
    return {k: min(r[k] for r in rows) for k in rows[0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON instead of tables")
    ap.add_argument("--quick", action="store_true", help="smaller sizes, fewer repetitions")
    ap.add_argument("--x64", action="store_true", help="run rollouts in float64")
    ap.add_argument(
        "--pin",
        type=int,
        default=None,
        metavar="CORE",
        help="pin the process to one core (steadier latency on small VMs)",
    )
    ap.add_argument("--skip-fit", action="store_true", help="no fitting benchmarks")
    ap.add_argument("--skip-gp", action="store_true", help="no exact-GP peer baseline")
    ap.add_argument(
        "--gp-sizes",
        type=int,
        nargs="*",
        default=[500, 2000, 19200],
        metavar="N",
        help="training set sizes of the exact-GP baseline",
    )
    args = ap.parse_args(argv)
    if args.x64:
        jax.config.update("jax_enable_x64", True)
    sizes = (1000, 5000) if args.quick else (1000, 5000, 20000)
    reps = 200 if args.quick else 2000
    result = {
        "host": platform.node(),
        "cpus": os.cpu_count(),
        "jax": jax.__version__,
        "dtype": "float64" if args.x64 else "float32",
        "rollouts": bench_rollouts((6, 9, 13, 16), reps),
        "fit": [] if args.skip_fit else bench_fit(sizes),
        "fit_processes": None if args.skip_fit else bench_fit_processes(),
        "gp_mc_check_se": None if args.skip_gp else check_gp_against_monte_carlo(),
        "exact_gp": [] if args.skip_gp else bench_exact_gp(tuple(args.gp_sizes)),
        "pinned_core": args.pin,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    con = Console()
    pin = "all cores" if args.pin is None else f"pinned to core {args.pin}"
    t = Table(
        title=f"H={H} rollout + quadratic loss ({result['dtype']}, M={2 * N_FREQ + 1}, "
        f"U={U}, {pin}), median (min)"
    )
    for col in (
        "D",
        "features",
        "eval µs",
        "value+grad µs",
        "256-batch evals/s (vmap)",
        "256-batch evals/s (blocks of 16)",
        "NumPy ref µs",
        "speed-up",
    ):
        t.add_column(col, justify="right")
    for r in result["rollouts"]:
        t.add_row(
            str(r["D"]),
            r["features"],
            f"{r['eval_us']:.1f} ({r['eval_min_us']:.1f})",
            f"{r['value_grad_us']:.1f} ({r['value_grad_min_us']:.1f})",
            f"{r['batch256_eval_per_s']:.0f}",
            f"{r['batch256_map16_eval_per_s']:.0f}",
            f"{r['numpy_reference_us']:.0f}" if "numpy_reference_us" in r else "-",
            f"{r['speedup_vs_numpy']:.0f}×" if "speedup_vs_numpy" in r else "-",
        )
    con.print(t)
    if result["exact_gp"]:
        ours = next(r for r in result["rollouts"] if r["D"] == 9 and r["features"] == "per-output")
        t = Table(
            title=f"Peer baseline: exact moment matching through a full SE-kernel GP "
            f"(Deisenroth & Rasmussen), NumPy float64, D=9, U={U}, H={H}; its "
            f"equations agree with Monte Carlo to "
            f"{result['gp_mc_check_se']:.1f} standard errors"
        )
        for col in ("N", "exact GP rollout s (min / median)", "trmbrl per-output eval µs", "trmbrl speed-up"):
            t.add_column(col, justify="right")
        for r in result["exact_gp"]:
            t.add_row(
                str(r["N"]) + ("" if r["solved"] else " (stand-in K⁻¹)"),
                f"{r['rollout_s_min']:.3f} / {r['rollout_s_median']:.3f}",
                f"{ours['eval_us']:.1f}",
                f"{r['rollout_s_min'] * 1e6 / ours['eval_us']:,.0f}×",
            )
        con.print(t)
    if result["fit_processes"]:
        r = result["fit_processes"]
        t = Table(
            title="Fit at N=400 (D=1, U=2, M=65) across processes, persistent compilation cache (min of 2)"
        )
        for col in ("first process s", "second process s", "new N=1000, same process s", "import s"):
            t.add_column(col, justify="right")
        t.add_row(
            f"{r['first_process_s']:.2f}",
            f"{r['second_process_s']:.2f}",
            f"{r['new_n_same_process_s']:.2f}",
            f"{r['import_s']:.2f}",
        )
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
