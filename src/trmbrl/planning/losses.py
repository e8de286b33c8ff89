"""Generic stage losses ℓ(s_next, u, t_next) on the reformulated state s = [μ, diag Σ].

The pMPC (Eq. 2.15 / 3.4) sums a stage loss over the H predicted states. A stage loss is any
jit-able callable ``loss(s_next (2D,), u (U,), t_next ()) -> ()``; t_next is the time index of
s_next, so time-varying references (e.g. the circle of Eq. 3.9) need no extra arguments.
Task objectives live with their tasks (``trmbrl.tasks``); this module holds the generic ones.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError


@dataclasses.dataclass(frozen=True)
class QuadraticLoss:
    """Expected quadratic loss E[(x-x*)ᵀQ(x-x*)] + uᵀRu under x ~ N(μ, diag Σ).

    E[(x-x*)ᵀQ(x-x*)] = (μ-x*)ᵀQ(μ-x*) + Σ_i Q_ii Σ_ii, so the loss reads the variance
    entries of s as ordinary state entries (Eq. 3.2).

    Attributes:
        q: state weight Q, shape (D, D), symmetric positive semi-definite.
        r: control weight R, shape (U, U), symmetric positive semi-definite.
        target: x*, shape (D,).
    """

    q: jax.Array
    r: jax.Array
    target: jax.Array

    @classmethod
    def create(cls, q, r, target=None) -> "QuadraticLoss":
        q, r = np.asarray(q, float), np.asarray(r, float)
        for name, m in (("q", q), ("r", r)):
            if m.ndim != 2 or m.shape[0] != m.shape[1]:
                raise ConfigError(f"{name} must be a square matrix, got shape {m.shape}")
            if not np.allclose(m, m.T):
                raise ConfigError(f"{name} must be symmetric")
        tgt = np.zeros(q.shape[0]) if target is None else np.asarray(target, float)
        if tgt.shape != (q.shape[0],):
            raise ConfigError(f"target must have shape ({q.shape[0]},), got {tgt.shape}")
        return cls(jnp.asarray(q), jnp.asarray(r), jnp.asarray(tgt))

    def __call__(self, s: jax.Array, u: jax.Array, t: jax.Array) -> jax.Array:
        del t
        d = self.q.shape[0]
        e = s[:d] - self.target
        return e @ self.q @ e + jnp.diagonal(self.q) @ s[d:] + u @ self.r @ u


QuadraticLoss = jax.tree_util.register_dataclass(
    QuadraticLoss, data_fields=["q", "r", "target"], meta_fields=[])
