"""Log marginal likelihood of the LGM-FF and its maximisation, thesis §2.1.3.

For one output with features Φ (N × M), targets y (N,), noise σ² and prior weight
precision λ (signal variance s_f² = 1/λ), the evidence is y ~ N(0, λ⁻¹ΦΦᵀ + σ²I_N).
In the Woodbury form only the sufficient statistics G = ΦᵀΦ, b = Φᵀy and yᵀy enter:

    S   = G + σ²λ I_M            (σ² A of Eq. (2.9), so A⁻¹ = σ² S⁻¹)
    -log p(y) = ½[(yᵀy - bᵀS⁻¹b)/σ² + (N - M) log σ² - M log λ + log|S| + N log 2π]

which costs O(NM² + M³) instead of O(N³). Everything here runs in float64: S has
eigenvalues from σ²λ up to N, and float32 loses the small end.

Hyperparameters live in an unconstrained space and are mapped into documented boxes
(in normalised units) by a sigmoid in log space, so no optimiser step can produce a
degenerate kernel: ℓ ∈ [0.02, 1000], σ_n ∈ [noise_floor, 2], s_f ∈ [0.05, 30].
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

LOG_2PI = float(jnp.log(2.0 * jnp.pi))


@dataclass(frozen=True)
class HyperBounds:
    """Boxes for the hyperparameters, in normalised units (see module docstring)."""

    lengthscale: tuple[float, float] = (0.02, 1000.0)
    noise: tuple[float, float] = (1e-3, 2.0)
    signal: tuple[float, float] = (0.05, 30.0)


def _to_box(raw: jax.Array, bounds: tuple[float, float]) -> jax.Array:
    lo, hi = jnp.log(bounds[0]), jnp.log(bounds[1])
    return jnp.exp(lo + (hi - lo) * jax.nn.sigmoid(raw))


def _from_box(value: jax.Array, bounds: tuple[float, float]) -> jax.Array:
    lo, hi = jnp.log(bounds[0]), jnp.log(bounds[1])
    t = (jnp.log(value) - lo) / (hi - lo)
    t = jnp.clip(t, 1e-6, 1.0 - 1e-6)
    return jnp.log(t) - jnp.log1p(-t)


def constrain(raw: dict, bounds: HyperBounds) -> dict:
    """Unconstrained {"lengthscales", "noise", "signal"} -> values inside their boxes."""
    return {
        "lengthscales": _to_box(raw["lengthscales"], bounds.lengthscale),
        "noise": _to_box(raw["noise"], bounds.noise),
        "signal": _to_box(raw["signal"], bounds.signal),
    }


def unconstrain(values: dict, bounds: HyperBounds) -> dict:
    """Inverse of :func:`constrain` (values are clipped just inside their boxes)."""
    return {
        "lengthscales": _from_box(values["lengthscales"], bounds.lengthscale),
        "noise": _from_box(values["noise"], bounds.noise),
        "signal": _from_box(values["signal"], bounds.signal),
    }


def spd_inverse(S: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(log|S|, S⁻¹) of SPD matrices (..., M, M) through one Cholesky factorisation.

    Used only in the forward pass: the evidence gradient is written by hand from S⁻¹, as
    autodiff through a batched Cholesky costs several times more on CPU.
    """
    chol = jnp.linalg.cholesky(S)
    eye = jnp.broadcast_to(jnp.eye(S.shape[-1], dtype=S.dtype), S.shape)
    inv = jax.scipy.linalg.cho_solve((chol, True), eye)
    return 2.0 * jnp.sum(jnp.log(jnp.diagonal(chol, axis1=-2, axis2=-1)), axis=-1), inv


def _nle_parts(gram, phi_y, yty, count, noise, signal):
    m = gram.shape[0]
    var = noise**2
    lam = 1.0 / signal**2
    logdet, s_inv = spd_inverse(gram + var * lam * jnp.eye(m, dtype=gram.dtype))
    alpha = s_inv @ phi_y
    resid = yty - phi_y @ alpha
    value = 0.5 * (resid / var + (count - m) * jnp.log(var) - m * jnp.log(lam) + logdet + count * LOG_2PI)
    return value, (s_inv, alpha, resid, var, lam)


@jax.custom_vjp
def neg_log_evidence(
    gram: jax.Array, phi_y: jax.Array, yty: jax.Array, count: jax.Array, noise: jax.Array, signal: jax.Array
) -> jax.Array:
    """-log p(y) from sufficient statistics (module docstring).

    Args:
        gram: G = ΦᵀΦ, shape (M, M).
        phi_y: b = Φᵀy, shape (M,).
        yty: yᵀy, scalar.
        count: N, scalar.
        noise: σ_n, scalar. signal: s_f, scalar.

    Returns:
        The negative log marginal likelihood, scalar. Its gradient is written by hand
        (``_nle_bwd``): it needs only S⁻¹, which the forward pass already has.
    """
    return _nle_parts(gram, phi_y, yty, count, noise, signal)[0]


def _nle_fwd(gram, phi_y, yty, count, noise, signal):
    value, res = _nle_parts(gram, phi_y, yty, count, noise, signal)
    return value, (res, count, noise, signal, gram.shape[0])


def _nle_bwd(saved, g):
    (s_inv, alpha, resid, var, lam), count, noise, signal, m = saved
    d_gram = 0.5 * (jnp.outer(alpha, alpha) / var + s_inv)  # ∂/∂S, S = G + σ²λI
    d_jitter = jnp.trace(d_gram)
    d_var = 0.5 * (-resid / var**2 + (count - m) / var) + lam * d_jitter
    d_lam = -0.5 * m / lam + var * d_jitter
    return (
        g * d_gram,
        g * (-alpha / var),
        g * 0.5 / var,
        g * 0.5 * (jnp.log(var) + LOG_2PI),
        g * d_var * 2.0 * noise,
        g * d_lam * (-2.0 / signal**3),
    )


neg_log_evidence.defvjp(_nle_fwd, _nle_bwd)


def features_normalised(xn: jax.Array, omega: jax.Array, lengthscales: jax.Array) -> jax.Array:
    """Φ for already-normalised inputs xn (N, Din), Ω (n, Din), ℓ (Din,) -> (N, M)."""
    n = omega.shape[0]
    a = xn @ (omega / lengthscales[None, :]).T
    s = 1.0 / jnp.sqrt(jnp.asarray(n, dtype=xn.dtype))
    return jnp.concatenate([jnp.ones((xn.shape[0], 1), xn.dtype), s * jnp.cos(a), s * jnp.sin(a)], axis=1)


@jax.custom_vjp
def feature_statistics(
    lengthscales: jax.Array, xn: jax.Array, y: jax.Array, mask: jax.Array, omega: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """Sufficient statistics G = ΦᵀΦ and B = ΦᵀY of masked features, differentiable in ℓ.

    Args:
        lengthscales: ℓ, (Din,). xn: normalised inputs, (N, Din). y: targets, (N, K).
        mask: 0/1 sample weights, (N,). omega: base draws, (n, Din).

    Returns:
        G (M, M) and B (M, K). The hand-written VJP reuses Φ for ∂Φ/∂a instead of
        recomputing the trigonometric terms, which halves the cost of an evidence gradient.
    """
    phi = features_normalised(xn, omega, lengthscales) * mask[:, None]
    return phi.T @ phi, phi.T @ y


def _stats_fwd(lengthscales, xn, y, mask, omega):
    phi = features_normalised(xn, omega, lengthscales) * mask[:, None]
    return (phi.T @ phi, phi.T @ y), (phi, lengthscales, xn, y, omega)


def _stats_bwd(saved, cot):
    phi, lengthscales, xn, y, omega = saved
    g_gram, g_b = cot
    n = omega.shape[0]
    phi_bar = phi @ (g_gram + g_gram.T) + y @ g_b.T  # (N, M)
    cos_part, sin_part = phi[:, 1 : n + 1], phi[:, n + 1 :]
    # dΦ_cos/da = -Φ_sin, dΦ_sin/da = Φ_cos (the mask is already inside Φ)
    a_bar = sin_part * (-phi_bar[:, 1 : n + 1]) + cos_part * phi_bar[:, n + 1 :]
    # a = xn (Ω/ℓ)ᵀ  =>  ∂a_tk/∂ℓ_j = -xn_tj Ω_kj / ℓ_j²
    l_bar = -jnp.sum((xn.T @ a_bar) * omega.T, axis=1) / lengthscales**2
    return l_bar, None, None, None, None


feature_statistics.defvjp(_stats_fwd, _stats_bwd)


def per_output_objective(
    raw: dict, xn: jax.Array, y: jax.Array, mask: jax.Array, omega: jax.Array, bounds: HyperBounds
) -> jax.Array:
    """-log p(y)/N for one output with its own features.

    Args:
        raw: unconstrained params of this output: lengthscales (Din,), noise (), signal ().
        xn: normalised inputs, (N, Din), possibly zero-padded. y: targets, (N,).
        mask: 1 for real samples, 0 for padding, (N,), so N can be padded to a fixed
            capacity and the objective compiles once per capacity.
        omega: base draws of this output, (n, Din).
    """
    p = constrain(raw, bounds)
    gram, phi_y = feature_statistics(p["lengthscales"], xn, y[:, None], mask, omega)
    count = jnp.sum(mask)
    nle = neg_log_evidence(gram, phi_y[:, 0], y @ (y * mask), count, p["noise"], p["signal"])
    return nle / count


def shared_objective(
    raw: dict, xn: jax.Array, Y: jax.Array, mask: jax.Array, omega: jax.Array, bounds: HyperBounds
) -> jax.Array:
    """Σ_i -log p(y_i)/N with one shared feature map (ℓ shared, σ_n and s_f per output).

    Shapes as :func:`per_output_objective`, with Y (N, D), noise and signal (D,).
    """
    p = constrain(raw, bounds)
    gram, phi_y = feature_statistics(p["lengthscales"], xn, Y, mask, omega)
    count = jnp.sum(mask)
    nle = jax.vmap(neg_log_evidence, in_axes=(None, 1, 0, None, 0, 0))(
        gram, phi_y, jnp.sum(Y * Y * mask[:, None], axis=0), count, p["noise"], p["signal"]
    )
    return jnp.sum(nle) / count
