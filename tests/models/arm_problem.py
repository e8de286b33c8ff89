"""A 2-DoF arm in the thesis' Eq. 3.8 state x = [sin Θ, cos Θ, Θ̇], sampled along one
periodic joint path (concentrated data: the samples lie near a closed curve in R^8).

Joint accelerations are the controls (dt = 0.1 s, like the toy task); the next state is the
exact double-integrator step, plus optional observation noise. No simulator is involved, so
the tests that use it depend on nothing above ``trmbrl.models``.
"""

import numpy as np

DT = 0.1


def _state(q, dq):
    return np.concatenate([np.sin(q), np.cos(q), dq], axis=-1)


def periodic_path(
    num_samples: int = 1200, *, period_steps: int = 60, phase: float = 0.0, noise: float = 0.0, seed: int = 0
):
    """X (N, 8) = [x, u] and Y (N, 6) = next x along a closed Lissajous-like joint path."""
    t = (np.arange(num_samples) + phase) * DT
    w = 2 * np.pi / (period_steps * DT)
    q = np.stack([0.6 * np.sin(w * t) + 0.3, 0.8 * np.sin(2 * w * t + 0.5) - 0.2], axis=1)
    dq = np.stack([0.6 * w * np.cos(w * t), 1.6 * w * np.cos(2 * w * t + 0.5)], axis=1)
    ddq = np.stack([-0.6 * w**2 * np.sin(w * t), -3.2 * w**2 * np.sin(2 * w * t + 0.5)], axis=1)
    u = ddq
    q2 = q + DT * dq + 0.5 * DT**2 * u
    dq2 = dq + DT * u
    X = np.concatenate([_state(q, dq), u], axis=1)
    Y = _state(q2, dq2)
    if noise:
        Y = Y + noise * np.random.default_rng(seed).normal(size=Y.shape)
    return X, Y


def uniform_data(num_samples: int = 1200, *, noise: float = 0.0, seed: int = 0):
    """The same dynamics at joint states and controls drawn uniformly (spread data)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (num_samples, 2))
    dq = rng.uniform(-2, 2, (num_samples, 2))
    u = rng.uniform(-2, 2, (num_samples, 2))
    X = np.concatenate([_state(q, dq), u], axis=1)
    Y = _state(q + DT * dq + 0.5 * DT**2 * u, dq + DT * u)
    if noise:
        Y = Y + noise * rng.normal(size=Y.shape)
    return X, Y


def predictive_var64(model, x: np.ndarray) -> np.ndarray:
    """Independent float64 NumPy Eq. (2.7): y_std² σ² φᵀ(ΦᵀΦ + σ²λI)⁻¹φ, shape (B, D)."""
    omega = np.asarray(model.omega, np.float64)
    ls = np.asarray(model.lengthscales, np.float64)
    xn = (x - np.asarray(model.x_mean, np.float64)) / np.asarray(model.x_std, np.float64)
    noise2 = np.asarray(model.noise, np.float64) ** 2
    lam = 1.0 / np.asarray(model.signal, np.float64) ** 2
    d = model.state_dim
    out = np.empty((x.shape[0], d))
    for i in range(d):
        g = 0 if model.shared else i
        a = xn @ (omega[g] / ls[g]).T
        n = omega.shape[1]
        phi = np.concatenate([np.ones((len(x), 1)), np.cos(a) / np.sqrt(n), np.sin(a) / np.sqrt(n)], axis=1)
        S = np.asarray(model.gram[g], np.float64) + noise2[i] * lam[i] * np.eye(phi.shape[1])
        sol = np.linalg.solve(S, phi.T)
        out[:, i] = noise2[i] * np.einsum("bm,mb->b", phi, sol)
    return out * np.asarray(model.y_std, np.float64) ** 2


def _posterior64(model, i):
    """(W, b, w, A⁻¹) of output i in float64 user units.

    w and A⁻¹ are the model's own float64 arrays: the multi-step variance depends on w's
    components along directions the data leave unconstrained (the gradient of the mean
    across the data manifold), so re-solving for w, accurate only to cond(S)·1e-16, would
    change the model itself rather than test moment matching.
    """
    g = 0 if model.shared else i
    omega = np.asarray(model.omega, np.float64)[g]
    scale = np.asarray(model.lengthscales, np.float64)[g] * np.asarray(model.x_std, np.float64)
    W = omega / scale[None, :]
    b = -W @ np.asarray(model.x_mean, np.float64)
    p = model.predictive
    return W, b, np.asarray(p.weights, np.float64)[i], np.asarray(p.weight_cov, np.float64)[i]


def propagate64(model, mean, var, u):
    """Independent float64 moment matching in the dense covariance form (NumPy).

    var' = ⟨A⁻¹ + wwᵀ, Cov[Φ]⟩ + qᵀA⁻¹q with the full M × M Cov[Φ] from expm1, so that no
    term cancels (the literal Eq. (2.11) loses ~|wᵀq|²·1e-16 to cancellation even in float64).
    """
    mu = np.concatenate([mean, u])
    sig = np.concatenate([var, np.zeros_like(u)])
    d = model.state_dim
    out_m, out_v = np.empty(d), np.empty(d)
    for i in range(d):
        W, b, w, Ainv = _posterior64(model, i)
        n = W.shape[0]
        a = W @ mu + b
        C = (W * sig) @ W.T
        f = np.exp(-0.5 * np.diag(C))
        c, s = np.cos(a), np.sin(a)
        q = np.concatenate([[1.0], f * c, f * s]) / np.r_[1.0, np.full(2 * n, np.sqrt(n))]
        F = np.outer(f, f) / (2 * n)
        em, ep = F * np.expm1(C), F * np.expm1(-C)
        cm = np.outer(c, c) + np.outer(s, s)  # cos(a_k - a_l)
        cp = np.outer(c, c) - np.outer(s, s)  # cos(a_k + a_l)
        sp = np.outer(s, c) + np.outer(c, s)  # sin(a_k + a_l)
        sm = np.outer(s, c) - np.outer(c, s)  # sin(a_k - a_l)
        cov = np.zeros((2 * n + 1, 2 * n + 1))
        cov[1 : n + 1, 1 : n + 1] = em * cm + ep * cp
        cov[n + 1 :, n + 1 :] = em * cm - ep * cp
        cs = ep * sp - em * sm
        cov[1 : n + 1, n + 1 :] = cs
        cov[n + 1 :, 1 : n + 1] = cs.T
        out_m[i] = float(np.asarray(model.y_mean, np.float64)[i]) + w @ q
        out_v[i] = np.sum((Ainv + np.outer(w, w)) * cov) + q @ Ainv @ q
    return out_m, out_v


def rollout64(model, mean, var, controls):
    """H steps of :func:`propagate64` -> means, vars (H, D)."""
    ms, vs = [], []
    for u in np.asarray(controls, np.float64):
        mean, var = propagate64(model, mean, var, u)
        ms.append(mean)
        vs.append(var)
    return np.array(ms), np.array(vs)


def exploration_data(
    num_steps: int = 400, *, u_max: float = 0.2, v_max: float = 2.0, noise: float = 1e-3, seed: int = 0
):
    """A velocity-commanded arm (like the toy task's): random increments u of the joint
    velocity command, clipped to ±v_max, one 0.1 s Euler step each; X (N, 8), Y (N, 6)."""
    rng = np.random.default_rng(seed)
    q, dq = rng.uniform(-1, 1, 2), np.zeros(2)
    X, Y = [], []
    for _ in range(num_steps):
        u = rng.uniform(-u_max, u_max, 2)
        dq2 = np.clip(dq + u, -v_max, v_max)
        q2 = q + DT * 0.5 * (dq + dq2)
        X.append(np.concatenate([_state(q, dq), u]))
        Y.append(_state(q2, dq2))
        q, dq = q2, dq2
    Y = np.asarray(Y)
    return np.asarray(X), Y + noise * rng.normal(size=Y.shape)
