"""Type-II maximum likelihood for the LGM-FF hyperparameters, with restarts (float64).

Strategy, chosen so that N = 20 000 fits in seconds (see benchmarks/bench_moments.py):

1. ``candidates`` initialisations (the first is the usual default ℓ = 1, σ_n = 0.1,
   s_f = 1 in normalised units; the others are log-normal perturbations) are scored by
   their evidence on a random subset of at most ``subset`` samples, one cheap forward
   pass. The best ``restarts`` per problem are then optimised on that subset. Every
   (restart, output) pair is an independent problem; we hand their *sum* to SciPy's
   L-BFGS-B with an exact JAX gradient, which solves them jointly because the Hessian is
   block diagonal.
2. Escape: every problem restarts once more from its optimum with a much smaller noise
   (issue 11: a fit could settle where a learnable output is explained as noise), and
   the optimum with the higher evidence is kept.
3. The best restart per output (by evidence on that subset) is refined for at most
   ``refine_steps`` L-BFGS-B iterations on all N samples (skipped when N ≤ subset).

Sample counts are zero-padded (with a mask) to one of two capacities per octave, so a
learning loop whose data grows every trial compiles the objective once per capacity, not
once per N.
Shared features couple the outputs through one lengthscale vector, so there each restart
is one problem over all outputs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import scipy.optimize
from jax.flatten_util import ravel_pytree

from trmbrl.models.evidence import (
    HyperBounds,
    constrain,
    per_output_objective,
    shared_objective,
    unconstrain,
)


@dataclass(frozen=True)
class FitOptions:
    """How hard to search for hyperparameters.

    Attributes:
        restarts: initialisations optimised per problem (≥ 1).
        candidates: initialisations screened by evidence to pick the restarts (≥ restarts).
        subset: max samples used by the screening and restart stages.
        max_steps: L-BFGS-B iterations of the restart stage.
        refine_steps: L-BFGS-B iterations of the full-data refinement (N > subset only).
        escape: also restart every problem from its optimum with a 30× smaller σ_n (and
            halved ℓ), keeping the better optimum (see :func:`_escape_starts`).
        tolerance: relative objective decrease at which L-BFGS-B stops (``ftol``).
        bounds: hyperparameter boxes in normalised units.
    """

    restarts: int = 2
    candidates: int = 16
    subset: int = 1000
    max_steps: int = 80
    refine_steps: int = 6
    escape: bool = True
    tolerance: float = 1e-7
    bounds: HyperBounds = HyperBounds()


def _initial_values(
    key: jax.Array, restarts: int, lead: tuple[int, ...], input_dim: int, num_outputs: int, shared: bool
) -> dict:
    """Initial hyperparameters with leading axes (restarts, *lead); restart 0 is default."""
    k1, k2, k3 = jax.random.split(key, 3)
    shape_l = (restarts, *lead, input_dim)
    shape_o = (restarts, num_outputs) if shared else (restarts, *lead)
    first_l = (jnp.arange(restarts) > 0).reshape((restarts,) + (1,) * (len(shape_l) - 1))
    first_o = (jnp.arange(restarts) > 0).reshape((restarts,) + (1,) * (len(shape_o) - 1))
    ls = jnp.exp(jnp.where(first_l, 0.7 * jax.random.normal(k1, shape_l), 0.0))
    noise = 0.1 * jnp.exp(jnp.where(first_o, jax.random.normal(k2, shape_o), 0.0))
    signal = jnp.exp(jnp.where(first_o, 0.5 * jax.random.normal(k3, shape_o), 0.0))
    return {"lengthscales": ls, "noise": noise, "signal": signal}


@partial(jax.jit, static_argnames=("shared", "bounds"))
def _values(raw, xn, yn, mask, omega, shared, bounds):
    """Per-problem objectives: (R, D) per-output or (R,) shared."""
    if shared:
        return jax.vmap(shared_objective, in_axes=(0, None, None, None, None, None))(
            raw, xn, yn, mask, omega[0], bounds
        )
    per_out = jax.vmap(per_output_objective, in_axes=(0, None, 1, None, 0, None))
    return jax.vmap(per_out, in_axes=(0, None, None, None, None, None))(raw, xn, yn, mask, omega, bounds)


@partial(jax.jit, static_argnames=("shared", "bounds"))
def _total_and_grad(raw, xn, yn, mask, omega, shared, bounds):
    return jax.value_and_grad(lambda r: jnp.sum(_values(r, xn, yn, mask, omega, shared, bounds)))(raw)


def _lbfgs(raw0: dict, data: tuple, shared: bool, bounds: HyperBounds, max_steps: int, tolerance: float):
    """Minimise the summed objective with SciPy L-BFGS-B; returns (raw, per-problem values)."""
    flat0, unravel = ravel_pytree(raw0)

    def fun(v):
        value, grad = _total_and_grad(unravel(jnp.asarray(v)), *data, shared, bounds)
        value = float(value)
        grad = np.asarray(ravel_pytree(grad)[0], dtype=np.float64)
        if not np.isfinite(value) or not np.all(np.isfinite(grad)):
            return 1e30, np.zeros_like(grad)  # forces the line search to step back
        return value, grad

    res = scipy.optimize.minimize(
        fun,
        np.asarray(flat0, np.float64),
        jac=True,
        method="L-BFGS-B",
        options={"maxiter": max_steps, "ftol": tolerance, "gtol": 1e-6},
    )
    raw = unravel(jnp.asarray(res.x))
    values = np.asarray(_values(raw, *data, shared, bounds))
    return raw, np.where(np.isfinite(values), values, np.inf)


def _take_best(x: jax.Array, order: np.ndarray, shared: bool) -> jax.Array:
    """Rows of ``x`` (leading axis: candidates) chosen per problem by ``order``."""
    if shared:
        return x[order]
    cols = np.arange(order.shape[1])
    return x[order, cols[None, :]]


def _keep_best(raw: dict, values: np.ndarray, shared: bool):
    """Per problem, the restart with the lowest objective; leading axis 1 afterwards."""
    best = np.argmin(values, axis=0)
    if shared:
        return jax.tree.map(lambda x: x[best][None], raw), values[best][None]
    cols = np.arange(values.shape[1])
    return jax.tree.map(lambda x: x[best, cols][None], raw), values[best, cols][None]


def _escape_starts(raw: dict, bounds: HyperBounds) -> dict:
    """Fresh starts next to each optimum that a noise-dominated optimum cannot reach.

    The evidence has a broad optimum that explains a learnable output as noise (large σ_n,
    long ℓ: issue 11's arm fit, RMSE 60× the best key's). Restarting each problem from its
    optimum with σ_n / 30, and with σ_n / 30 and ℓ / 2, and keeping whichever optimum has
    the higher evidence escapes it; on a good optimum the restarts climb back.
    """
    p = constrain(raw, bounds)
    lo = 1.5 * bounds.noise[0]
    starts = []
    for ls_scale in (1.0, 0.5):
        starts.append(
            {
                "lengthscales": p["lengthscales"] * ls_scale,
                "noise": jnp.maximum(p["noise"] / 30.0, lo),
                "signal": p["signal"],
            }
        )
    values = jax.tree.map(lambda *xs: jnp.concatenate(xs), *starts)
    return unconstrain(values, bounds)


def capacity(n: int) -> int:
    """The padded sample count for n: 64, then two sizes per octave (≤ 50 % padding).

    Compiled statistics and objectives depend on the sample count only through this, so a
    learning loop whose data grow every trial compiles once per capacity, not once per N.
    """
    if n <= 64:
        return 64
    top = 1 << (n - 1).bit_length()  # the next power of two ≥ n
    return 3 * top // 4 if n <= 3 * top // 4 else top


def padded(xn: np.ndarray, yn: np.ndarray) -> tuple:
    """Zero-pad rows to :func:`capacity` and return (xn, yn, mask) as JAX arrays.

    Padded rows carry mask 0 and are multiplied out of every sum (Φ is masked before
    ΦᵀΦ and Φᵀy), so results equal those of the unpadded data exactly.
    """
    n = xn.shape[0]
    cap = capacity(n)
    mask = np.zeros(cap)
    mask[:n] = 1.0
    pad = ((0, cap - n), (0, 0))
    return jnp.asarray(np.pad(xn, pad)), jnp.asarray(np.pad(yn, pad)), jnp.asarray(mask)


def fit_hyperparameters(
    xn: np.ndarray,
    yn: np.ndarray,
    omega: np.ndarray,
    shared: bool,
    key: jax.Array,
    options: FitOptions,
    init: dict | None = None,
) -> dict:
    """Maximise the evidence for normalised data (call inside ``jax.enable_x64``).

    Args:
        xn: normalised inputs, shape (N, Din). yn: normalised targets, shape (N, D).
        omega: base draws, shape (D, n, Din) (per-output) or (1, n, Din) (shared).
        shared: whether one feature set serves all outputs.
        key: PRNG key for the restarts and the subset.
        options: search settings.
        init: optional warm start {"lengthscales": (G, Din), "noise": (D,), "signal": (D,)}
            in normalised units (e.g. the previous trial's model); it replaces the default
            candidate, so a learning loop's refits converge in a few steps.

    Returns:
        {"lengthscales": (G, Din), "noise": (D,), "signal": (D,)} as float64 NumPy arrays
        in normalised units, and "neg_log_evidence": the per-sample objective on the data
        the last stage used, (D,) per-output or () shared.
    """
    n_samples, input_dim = xn.shape
    num_outputs = yn.shape[1]
    k_init, k_sub = jax.random.split(key)
    bounds = options.bounds
    restarts = max(1, int(options.restarts))
    candidates = max(restarts, int(options.candidates))
    lead = () if shared else (num_outputs,)
    values0 = _initial_values(k_init, candidates, lead, input_dim, num_outputs, shared)
    if init is not None:
        ls0 = np.asarray(init["lengthscales"])
        values0 = {
            "lengthscales": values0["lengthscales"].at[0].set(ls0[0] if shared else ls0),
            "noise": values0["noise"].at[0].set(np.asarray(init["noise"])),
            "signal": values0["signal"].at[0].set(np.asarray(init["signal"])),
        }
    raw0 = unconstrain(values0, bounds)
    subsampled = n_samples > options.subset
    if subsampled:  # NumPy draws the subset: a jax permutation would compile for every N
        rng = np.random.default_rng(np.asarray(jax.random.key_data(k_sub)))
        idx = np.sort(rng.permutation(n_samples)[: options.subset])
        data = (*padded(xn[idx], yn[idx]), jnp.asarray(omega))
    else:
        data = (*padded(xn, yn), jnp.asarray(omega))
    if candidates > restarts:  # keep the best-scoring initialisations of each problem
        scores = np.asarray(_values(raw0, *data, shared, bounds))
        order = np.argsort(np.where(np.isfinite(scores), scores, np.inf), axis=0)[:restarts]
        raw0 = jax.tree.map(lambda x: _take_best(x, order, shared), raw0)
    raw, values = _keep_best(
        *_lbfgs(raw0, data, shared, bounds, options.max_steps, options.tolerance), shared
    )
    if options.escape:
        raw_e, values_e = _lbfgs(
            _escape_starts(raw, bounds), data, shared, bounds, options.max_steps, options.tolerance
        )
        raw, values = _keep_best(
            jax.tree.map(lambda a, b: jnp.concatenate([a, b]), raw, raw_e),
            np.concatenate([values, values_e]),
            shared,
        )
    if subsampled and options.refine_steps > 0:
        raw, values = _lbfgs(
            raw,
            (*padded(xn, yn), jnp.asarray(omega)),
            shared,
            bounds,
            options.refine_steps,
            options.tolerance,
        )
    out = constrain(jax.tree.map(lambda x: x[0], raw), bounds)
    ls = np.asarray(out["lengthscales"], dtype=np.float64)
    return {
        "lengthscales": ls[None] if shared else ls,
        "noise": np.asarray(out["noise"], dtype=np.float64),
        "signal": np.asarray(out["signal"], dtype=np.float64),
        "neg_log_evidence": np.asarray(values[0], dtype=np.float64),
    }
