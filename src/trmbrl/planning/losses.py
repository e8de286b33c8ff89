"""Generic stage losses ℓ(s_next, u, t_next) on the reformulated state s = [μ, diag Σ].

The pMPC (Eq. 2.15 / 3.4) sums a stage loss over the H predicted states. A stage loss is any
jit-able callable ``loss(s_next (2D,), u (U,), t_next ()) -> ()``; t_next is the time index of
s_next, so time-varying references (e.g. the circle of Eq. 3.9) need no extra arguments.
Task objectives live with their tasks (``trmbrl.tasks``); this module holds the generic ones:
:class:`QuadraticLoss` and Eq. 3.9's :class:`PoseTracking` of a time-indexed position and
orientation reference (:class:`SampledReference` replays a demonstration).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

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
    def create(cls, q, r, target=None) -> QuadraticLoss:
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
    QuadraticLoss, data_fields=["q", "r", "target"], meta_fields=[]
)


# Smooths ‖e‖₂ at e = 0 so its gradient exists; 0.1 mm (or 1e-4 rad) is far below any target.
_EPS = 1e-4

# pose(mean (D,)) -> (p (P,), o (O,) or None); reference(t ()) -> (p* (P,), o* (O,) or None)
PoseFn = Callable[[jax.Array], tuple]


@dataclasses.dataclass(frozen=True)
class PoseTracking:
    """Eq. 3.9: ℓ(s_t) = k_p ‖p*_t - p_t‖₂ + k_o ‖o*_t - o_t‖₂ on the predicted mean.

    p_t, o_t are the end-effector position and orientation from forward kinematics of the
    mean (Eq. 3.10 recovers the joint angles). Each norm is smoothed at 0 so its gradient
    exists. With ``k_o = 0`` or no orientation (``o = None``) the orientation term is left
    out. Eq. 3.9 has no control term (§3.3.2).

    Attributes:
        pose: ``mean (D,) -> (p, o)``, jit-able; o may be None.
        reference: ``t -> (p*, o*)`` at time index t, jit-able; o* may be None.
        state_dim: D (s = [μ, diag Σ] has 2D entries).
        k_p, k_o: position and orientation weights (>= 0).
    """

    pose: PoseFn
    reference: Callable[[jax.Array], tuple]
    state_dim: int
    k_p: float = 1.0
    k_o: float = 0.0

    def __post_init__(self):
        if not (self.k_p >= 0 and self.k_o >= 0):
            raise ConfigError(f"need k_p >= 0 and k_o >= 0, got {self.k_p}, {self.k_o}")

    def __call__(self, s: jax.Array, u: jax.Array, t: jax.Array) -> jax.Array:
        del u
        p, o = self.pose(s[: self.state_dim])
        p_ref, o_ref = self.reference(t)
        e = p_ref - p
        loss = self.k_p * jnp.sqrt(e @ e + _EPS**2)
        if self.k_o > 0 and o is not None and o_ref is not None:
            eo = o_ref - o
            loss = loss + self.k_o * jnp.sqrt(eo @ eo + _EPS**2)
        return loss


@dataclasses.dataclass(frozen=True)
class SampledReference:
    """A demonstrated reference: positions (T, P) and orientations (T, O) every ``dt`` s.

    ``reference(t)`` interpolates linearly at time index t of the controller (period
    ``control_dt``) and holds the last sample after the end, so a trial may outlast it.
    """

    positions: jax.Array
    orientations: jax.Array | None
    dt: float
    control_dt: float

    @classmethod
    def create(cls, positions, orientations=None, *, dt: float, control_dt: float):
        p = np.asarray(positions, float)
        if p.ndim != 2 or p.shape[0] < 1:
            raise ConfigError(f"positions must have shape (T, P), got {p.shape}")
        o = None if orientations is None else np.asarray(orientations, float)
        if o is not None and (o.ndim != 2 or o.shape[0] != p.shape[0]):
            raise ConfigError(f"orientations must have shape ({p.shape[0]}, O), got {o.shape}")
        if not (dt > 0 and control_dt > 0):
            raise ConfigError(f"need dt > 0 and control_dt > 0, got {dt}, {control_dt}")
        return cls(jnp.asarray(p), None if o is None else jnp.asarray(o), float(dt), float(control_dt))

    def _at(self, table, t):
        x = jnp.clip(jnp.asarray(t) * self.control_dt / self.dt, 0.0, table.shape[0] - 1)
        i = jnp.clip(jnp.floor(x).astype(jnp.int32), 0, max(table.shape[0] - 2, 0))
        w = x - i
        j = jnp.minimum(i + 1, table.shape[0] - 1)
        return (1.0 - w) * table[i] + w * table[j]

    def __call__(self, t):
        o = None if self.orientations is None else self._at(self.orientations, t)
        return self._at(self.positions, t), o
