"""A literal NumPy transcription of thesis Eq. (A.1)-(A.7) and (2.10)-(2.11).

This forms the full second-moment matrix Q = E[ΦΦᵀ] of Eq. (A.2) per output and evaluates
σ'² = tr(A⁻¹Q) + wᵀQw - (wᵀq)² exactly as printed. It is deliberately straightforward:
it is the independent reference the tests check :mod:`trmbrl.models.moments` against, and
the baseline ``benchmarks/bench_moments.py`` measures our implementation against. Do not
use it for planning.
"""

from __future__ import annotations

import numpy as np


def propagate_reference(model, mean: np.ndarray, var: np.ndarray, u: np.ndarray):
    """One moment-matching step. mean, var: (D,); u: (U,) -> (mean', var'), each (D,)."""
    p = model.predictive
    mu = np.concatenate([mean, u])
    sig = np.concatenate([var, np.zeros_like(u)])
    out_m = np.empty(mean.shape[0])
    out_v = np.empty(mean.shape[0])
    for i in range(mean.shape[0]):
        g = 0 if model.shared else i
        V, b = np.asarray(p.W[g]), np.asarray(p.b[g])
        n = V.shape[0]
        a = V @ mu + b
        decay = np.exp(-0.5 * np.einsum("kj,j,kj->k", V, sig, V))
        q = np.concatenate([[1.0], n**-0.5 * decay * np.cos(a), n**-0.5 * decay * np.sin(a)])
        dm = V[:, None, :] - V[None, :, :]
        dp = V[:, None, :] + V[None, :, :]
        G = np.exp(-0.5 * np.einsum("klj,j,klj->kl", dm, sig, dm)) / (2 * n)  # Eq. (A.6)
        H = np.exp(-0.5 * np.einsum("klj,j,klj->kl", dp, sig, dp)) / (2 * n)  # Eq. (A.7)
        am, ap = a[:, None] - a[None, :], a[:, None] + a[None, :]
        CC = G * np.cos(am) + H * np.cos(ap)  # Eq. (A.3)
        SS = G * np.cos(am) - H * np.cos(ap)  # Eq. (A.5)
        CS = H * np.sin(ap) - G * np.sin(am)  # Eq. (A.4), CS[k, l] = E[cos_k sin_l]
        Q = np.block([[np.ones((1, 1)), q[None, 1:]], [q[1:, None], np.block([[CC, CS], [CS.T, SS]])]])
        w, Ainv = np.asarray(p.weights[i]), np.asarray(p.weight_cov[i])
        out_m[i] = p.out_mean[i] + w @ q
        out_v[i] = np.trace(Ainv @ Q) + w @ Q @ w - (w @ q) ** 2  # Eq. (2.11)
    if model.delta:
        raise NotImplementedError("the reference covers next-state targets only")
    return out_m, out_v


def rollout_reference(model, mean, var, controls):
    """H steps of :func:`propagate_reference`; controls (H, U) -> means, vars (H, D)."""
    means, variances = [], []
    for u in np.asarray(controls):
        mean, var = propagate_reference(model, mean, var, u)
        means.append(mean)
        variances.append(var)
    return np.array(means), np.array(variances)
