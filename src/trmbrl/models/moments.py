"""Exact moment matching through the LGM-FF, thesis Eq. (2.10)-(2.14) and (A.1)-(A.7).

Given a belief x ~ N(μ, diag σ²) of shape (D,) and a deterministic control u (U,), the
state-control input x̃ = [x, u] ~ N(μ̃, diag[σ², 0]). Each feature set has frequencies
a(x̃) = W x̃ + b (W (n, Din), b (n,)). With C = W Σ̃ Wᵀ, d = diag C and f = exp(-½d):

    q = E[Φ] = [1, n^{-1/2} f∘cos(a(μ̃)), n^{-1/2} f∘sin(a(μ̃))]           Eq. (A.1)

and, instead of Q = E[ΦΦᵀ] of Eq. (A.2)-(A.7), we form the feature *covariance*
Cov[Φ] = Q - qqᵀ directly, using expm1 so that it stays exact and non-negative as σ² → 0:

    Cov[cos_k, cos_l] = (f_k f_l / 2n)[expm1(C_kl) cos(a_k - a_l) + expm1(-C_kl) cos(a_k + a_l)]
    Cov[sin_k, sin_l] = (f_k f_l / 2n)[expm1(C_kl) cos(a_k - a_l) - expm1(-C_kl) cos(a_k + a_l)]
    Cov[cos_k, sin_l] = (f_k f_l / 2n)[expm1(-C_kl) sin(a_k + a_l) - expm1(C_kl) sin(a_k - a_l)]

(the G, H terms of Eq. (A.6)-(A.7); the bias row of Cov is zero). Then, per output i,

    μ'_i  = m_i + w_iᵀ q                                                    Eq. (2.10)
    σ'²_i = tr(A_i⁻¹Q) + w_iᵀQw_i - (w_iᵀq)²                                Eq. (2.11)
          = ⟨A_i⁻¹ + w_i w_iᵀ, Cov[Φ]⟩ + qᵀA_i⁻¹q

which is the same quantity written as a sum of non-negative terms. The last term is taken
as ‖R_i q‖² with A_i⁻¹ = R_iᵀR_i (orthogonal rows, :class:`Predictive`), so a variance far
below the entries of A_i⁻¹ is not lost to cancellation in float32 (issue 11). The trigonometric
terms come from outer products of cos(a), sin(a), so the cost is O(n² Din) per feature
set and independent of the number of training samples N.

With delta targets the model predicts Δ = x' - x, and x' = x + Δ is propagated exactly:
var(x'_i) = σ_i² + var(Δ_i) + 2 cov(x_i, Δ_i), where Stein's lemma gives
cov(x_i, Δ_i) = σ_i² ∂E[Δ_i]/∂μ_i in closed form. Like the thesis, only the diagonal of
the output covariance is propagated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import jax
import jax.numpy as jnp


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Predictive:
    """The arrays moment matching needs, in raw (user) units.

    Attributes:
        W: frequencies, shape (G, n, Din); G = D per-output, G = 1 shared.
        b: phase offsets, shape (G, n).
        weights: posterior mean weights w_i scaled to output units, shape (D, M).
        weight_cov: A_i⁻¹ scaled to output units², shape (D, M, M).
        weight_root: R_i with R_iᵀR_i = A_i⁻¹ (output units) and orthogonal rows, shape
            (D, M, M): quadratic forms in A_i⁻¹ are taken as sums of squares ‖R_i φ‖², which
            keeps variances far below ‖A_i⁻¹‖ exact in float32 (see LGMFF._with_posterior).
        s_blocks: blocks of S_i = A_i⁻¹ + w_i w_iᵀ without its bias row and column,
            S = [[S_cc, S_cs], [S_csᵀ, S_ss]], stored as [½(S_cc + S_ss), ½(S_cc - S_ss),
            2 S_cs], shape (D, 3, n, n), so that ⟨S, Cov[Φ]⟩ is one contraction.
        out_mean: output normalisation offset m_i, shape (D,).
        noise_var: σ²_{n,i} in output units², shape (D,).
        shared: one feature set for all outputs (static).
        delta: targets are x' - x (static).
    """

    W: jax.Array
    b: jax.Array
    weights: jax.Array
    weight_cov: jax.Array
    weight_root: jax.Array
    s_blocks: jax.Array
    out_mean: jax.Array
    noise_var: jax.Array
    shared: bool = field(metadata=dict(static=True), default=False)
    delta: bool = field(metadata=dict(static=True), default=False)


def _mean_features(W, b, mean_in, var_in):
    """q = E[Φ] of Eq. (A.1), C = W Σ̃ Wᵀ, cos a and sin a at the mean."""
    n = W.shape[0]
    a = W @ mean_in + b
    C = (W * var_in[None, :]) @ W.T
    f = jnp.exp(-0.5 * jnp.diagonal(C))
    c, s = jnp.cos(a), jnp.sin(a)
    inv_sqrt_n = 1.0 / jnp.sqrt(jnp.asarray(n, dtype=a.dtype))
    q = jnp.concatenate([jnp.ones((1,), a.dtype), inv_sqrt_n * f * c, inv_sqrt_n * f * s])
    return q, C, c, s


def feature_moments(W: jax.Array, b: jax.Array, mean_in: jax.Array, var_in: jax.Array):
    """E[Φ] and the blocks of Cov[Φ] for x̃ ~ N(mean_in, diag var_in).

    Args:
        W: (n, Din). b: (n,). mean_in: (Din,). var_in: (Din,), non-negative.

    Returns:
        q (M,), and (cov_cc, cov_cs, cov_ss), each (n, n), with cov_cs[k, l] =
        Cov[cos_k, sin_l].
    """
    n = W.shape[0]
    q, C, c, s = _mean_features(W, b, mean_in, var_in)
    em, ep = _damped_expm1(C)
    P = 0.5 / n
    cc, ss, sc = jnp.outer(c, c), jnp.outer(s, s), jnp.outer(s, c)
    cos_minus, cos_plus = cc + ss, cc - ss
    sin_plus, sin_minus = sc + sc.T, sc - sc.T
    cov_cc = P * (em * cos_minus + ep * cos_plus)
    cov_ss = P * (em * cos_minus - ep * cos_plus)
    cov_cs = P * (ep * sin_plus - em * sin_minus)
    return q, (cov_cc, cov_cs, cov_ss)


_EXPM1_SWITCH = 30.0  # above this, ffᵀ∘expm1(C) is computed as a difference of exps


@jax.custom_jvp
def _damped_expm1(C: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(ffᵀ∘expm1(C), ffᵀ∘expm1(-C)) without overflow, with f = exp(-½ diag C).

    One transcendental per entry: with t = |C_kl| below the switch, e = expm1(t) keeps full
    relative precision as σ² → 0 and expm1(-t) = -e / (1 + e) exactly (a division). Beyond
    the switch expm1 would overflow, but there f_k f_l ≤ exp(-t) (Cauchy-Schwarz), so the
    exact difference exp(t - ½(d_k + d_l)) - f_k f_l, whose exponent is ≤ 0, is used.
    ffᵀ itself is an outer product of n exponentials.
    """
    d = jnp.diagonal(C)
    f = jnp.exp(-0.5 * d)
    F = f[:, None] * f[None, :]
    pos = C >= 0
    t = jnp.where(pos, C, -C)  # |C| whose derivative is ±1 at 0 (abs has 0 there)
    small = t < _EXPM1_SWITCH
    e = jnp.expm1(jnp.where(small, t, t - 0.5 * (d[:, None] + d[None, :])))
    up = jnp.where(small, F * e, e + 1.0 - F)
    down = jnp.where(small, -F * e / jnp.where(small, 1.0 + e, 1.0), -F)  # no 0/0 in grads
    return jnp.where(pos, up, down), jnp.where(pos, down, up)


@_damped_expm1.defjvp
def _damped_expm1_jvp(primals, tangents):
    """E∓ = F∘expm1(±C), F = exp(-½(d_k + d_l)): ∂E∓/∂C = ±(F + E∓), ∂E∓/∂d_k = -½E∓.

    Exact in both branches and free of transcendentals and selects, so the backward pass
    is a few products per entry instead of autodiff through both branches."""
    (C,), (dC,) = primals, tangents
    em, ep = _damped_expm1(C)
    f = jnp.exp(-0.5 * jnp.diagonal(C))
    F = f[:, None] * f[None, :]
    dd = jnp.diagonal(dC)
    half = 0.5 * (dd[:, None] + dd[None, :])
    return (em, ep), ((F + em) * dC - em * half, -(F + ep) * dC - ep * half)


def _shared_second_moment(pred: Predictive, W, b, mean_in, var_in):
    """q (M,) and ⟨S_i, Cov[Φ]⟩ for every output i of a shared feature set -> (D,)."""
    q, (cov_cc, cov_cs, cov_ss) = feature_moments(W, b, mean_in, var_in)
    stack = jnp.stack([cov_cc + cov_ss, cov_cc - cov_ss, cov_cs]).reshape(-1)
    d = pred.s_blocks.shape[0]
    return q, pred.s_blocks.reshape(d, -1) @ stack


def _output_second_moment(W, b, s_blocks, mean_in, var_in):
    """q (M,) and ⟨S, Cov[Φ]⟩ for one output with its own features, as quadratic forms.

    With c = cos a, s = sin a, E∓ = ffᵀ∘expm1(±C) and s_blocks = [B₀, B₁, B₂], the Cov
    blocks of the module docstring contract with S to (1/n)[cᵀ(E₋∘B₀)c + sᵀ(E₋∘B₀)s
    + cᵀ(E₊∘B₁)c - sᵀ(E₊∘B₁)s] + (1/2n)[sᵀ((E₊ - E₋)∘B₂)c + cᵀ((E₊ + E₋)∘B₂)s],
    which needs about ten n × n element-wise products instead of the ~25 of forming Cov.
    """
    n = W.shape[0]
    q, C, ct, st = _mean_features(W, b, mean_in, var_in)
    em, ep = _damped_expm1(C)
    m1, m2 = em * s_blocks[0], ep * s_blocks[1]
    m3, m4 = (ep - em) * s_blocks[2], (ep + em) * s_blocks[2]
    z = jnp.stack([ct, st], axis=1)  # (n, 2)
    r1, r2 = m1 @ z, m2 @ z
    even = ct @ r1[:, 0] + st @ r1[:, 1] + ct @ r2[:, 0] - st @ r2[:, 1]
    odd = st @ (m3 @ ct) + ct @ (m4 @ st)
    return q, even / n + odd / (2 * n)


def propagate(
    pred: Predictive, mean: jax.Array, var: jax.Array, u: jax.Array, include_noise: bool = False
) -> tuple[jax.Array, jax.Array]:
    """One exact moment-matching step, Eq. (2.14).

    Args:
        pred: the model's :class:`Predictive` arrays.
        mean: belief mean μ, shape (D,).
        var: diagonal of the belief covariance σ², shape (D,), ≥ 0.
        u: deterministic control, shape (U,).
        include_noise: add the learnt observation noise σ²_n to the output variance.

    Returns:
        (μ', σ'²), each shape (D,).
    """
    mean_in = jnp.concatenate([mean, u])
    var_in = jnp.concatenate([var, jnp.zeros_like(u)])
    if pred.shared:
        q, inner = _shared_second_moment(pred, pred.W[0], pred.b[0], mean_in, var_in)
        qs = jnp.broadcast_to(q, pred.weights.shape)
    else:
        qs, inner = jax.vmap(_output_second_moment, in_axes=(0, 0, 0, None, None))(
            pred.W, pred.b, pred.s_blocks, mean_in, var_in
        )
    out_mean = pred.out_mean + jnp.sum(pred.weights * qs, axis=1)
    out_var = inner + jnp.sum(jnp.square(jnp.einsum("ijk,ik->ij", pred.weight_root, qs)), axis=1)
    return _finish_moments(pred, out_mean, out_var, qs, mean, var, include_noise)


def _finish_moments(pred: Predictive, out_mean, out_var, qs, mean, var, include_noise: bool = False):
    """Add the noise, the Δ-target terms and the variance floor to the outputs' moments."""
    if include_noise:
        out_var = out_var + pred.noise_var
    if pred.delta:
        out_mean = out_mean + mean
        out_var = out_var + var + 2.0 * _state_delta_cov(pred, qs, var)
    return out_mean, jnp.maximum(out_var, 0.0)


def _state_delta_cov(pred: Predictive, qs: jax.Array, var: jax.Array) -> jax.Array:
    """cov(x_i, Δ_i) = σ_i² ∂E[Δ_i]/∂μ_i (Stein's lemma), shape (D,)."""
    d = var.shape[0]
    n = pred.W.shape[1]
    qc, qsn = qs[:, 1 : n + 1], qs[:, n + 1 :]
    wc, ws = pred.weights[:, 1 : n + 1], pred.weights[:, n + 1 :]
    # ∂q_cos/∂μ_i = -q_sin W[:, i],  ∂q_sin/∂μ_i = q_cos W[:, i]
    W_state = jnp.broadcast_to(pred.W, (d,) + pred.W.shape[1:])[:, :, :d]
    w_ii = jnp.diagonal(W_state, axis1=0, axis2=2).T  # (D, n): W_i[k, i]
    dmean = jnp.sum((ws * qc - wc * qsn) * w_ii, axis=1)
    return var * dmean


def rollout(
    model, mean: jax.Array, var: jax.Array, controls: jax.Array, include_noise: bool = False
) -> tuple[jax.Array, jax.Array]:
    """Multi-step moment-matched prediction p(x̂_{k+1}) = f_MM(p(x̂_k), u_k).

    Args:
        model: an LGMFF (or anything with ``.predictive``) or a :class:`Predictive`.
        mean: initial mean, shape (D,). var: initial variance, shape (D,).
        controls: control sequence, shape (H, U).

    Returns:
        (means, vars), each shape (H, D): the beliefs after each control.
    """
    pred = getattr(model, "predictive", model)

    def step(carry, u):
        m, v = propagate(pred, carry[0], carry[1], u, include_noise)
        return (m, v), (m, v)

    horizon = controls.shape[0]
    # MPC horizons are short: unrolling removes the CPU loop overhead of scan
    _, (means, variances) = jax.lax.scan(step, (mean, var), controls, unroll=horizon if horizon <= 16 else 1)
    return means, variances
