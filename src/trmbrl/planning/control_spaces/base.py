"""The control-space protocol, its bounds and the standard box U (thesis Eq. 3.4).

Shared checks of the state-dependent spaces (:mod:`.uncertainty`, :mod:`.energy`) live
here too: each reads entries of s = [μ, diag Σ] by index and validates its parameters.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple, Protocol, runtime_checkable

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError, ShapeError


class Bounds(NamedTuple):
    """Per-entry control bounds and the factors of Eq. 3.6-3.7 that produced them.

    Attributes:
        lo, hi: bounds, shape (U,) (or (..., U)).
        k_s: scaling factor K_s, shape () (1 for spaces without scaling).
        k_t: translating factor K_t, shape (U,) (0 for spaces without translating).
    """

    lo: jax.Array
    hi: jax.Array
    k_s: jax.Array
    k_t: jax.Array


@runtime_checkable
class ControlSpace(Protocol):
    """U'_k = g(U, ŝ_k): everything the planner and the MBRL loop use of a control space."""

    @property
    def control_dim(self) -> int:
        """U, the number of control entries."""
        ...

    @property
    def box(self) -> Box:
        """The standard space U (exploration samples in it)."""
        ...

    def bounds(self, s: jax.Array) -> Bounds:
        """Bounds (U,) and K_s, K_t at a reformulated state s (2D,)."""
        ...

    def for_trial(self, num_samples: int) -> ControlSpace:
        """The space for the next trial, given the samples collected so far (>= 1)."""
        ...


def _as_vector(name: str, value, size: int | None = None) -> jax.Array:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1:
        raise ConfigError(f"{name} must be a scalar or a vector, got shape {arr.shape}")
    if size is not None and arr.shape[0] not in (1, size):
        raise ConfigError(f"{name} must have {size} entries, got shape {arr.shape}")
    if size is not None and arr.shape[0] == 1:
        arr = np.full(size, arr[0])
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} must be finite, got {arr}")
    return jnp.asarray(arr)


def _check_box(u_min, u_max, size: int | None = None) -> tuple[jax.Array, jax.Array]:
    if size is None:
        size = max(np.size(u_min), np.size(u_max))
    lo = _as_vector("u_min", u_min, size)
    hi = _as_vector("u_max", u_max, size)
    if not bool(np.all(np.asarray(lo) < np.asarray(hi))):
        raise ConfigError(f"need u_min < u_max entry-wise, got u_min={lo}, u_max={hi}")
    return lo, hi


def _concrete(leaf) -> bool:
    return isinstance(leaf, (np.ndarray, jax.Array)) and not isinstance(leaf, jax.core.Tracer)


def _read(s: jax.Array, indices: tuple[int, ...], name: str, offset: int = 0) -> jax.Array:
    """``s[offset + indices]``, refusing indices past the state (JAX would clamp them)."""
    if s.shape[-1] % 2:
        raise ShapeError(f"a reformulated state s = [μ, diag Σ] has even length 2D, got shape {s.shape}")
    d = s.shape[-1] // 2  # static under jit: the check runs once, at trace time
    if max(indices) >= d:
        raise ConfigError(f"{name}={indices} index past the state's D = {d} entries")
    return s[offset + jnp.asarray(indices)]


def _finite_or(x: jax.Array, fallback) -> jax.Array:
    # NaN/inf readings (a diverged belief) give the most cautious finite space, not NaN
    # bounds; the planner reports the non-finite belief itself.
    return jnp.where(jnp.isfinite(x), x, fallback)


def _check_nonneg(name: str, value: float) -> jax.Array:
    if not np.isfinite(value) or value < 0:
        raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}")
    return jnp.asarray(float(value))


def _pytree(cls, data: tuple[str, ...], meta: tuple[str, ...]):
    return jax.tree_util.register_dataclass(cls, data_fields=list(data), meta_fields=list(meta))


@dataclasses.dataclass(frozen=True)
class Box:
    """The standard control space U = [u_min, u_max], independent of the state.

    Attributes:
        u_min: lower bounds, shape (U,).
        u_max: upper bounds, shape (U,).
    """

    u_min: jax.Array
    u_max: jax.Array

    def __post_init__(self):
        # Built directly (not by create) with concrete bounds: the same checks. Inside jit,
        # and when JAX rebuilds the pytree with placeholders, the leaves are not arrays.
        if _concrete(self.u_min) and _concrete(self.u_max):
            lo, hi = np.asarray(self.u_min), np.asarray(self.u_max)
            if lo.ndim != 1 or lo.shape != hi.shape:
                raise ConfigError(
                    f"Box needs u_min and u_max of one shape (U,), got {lo.shape} and {hi.shape}"
                )
            _check_box(lo, hi, lo.shape[0])

    @classmethod
    def create(cls, u_min, u_max, control_dim: int | None = None) -> Box:
        """Validate and build; scalar bounds are broadcast to ``control_dim`` entries."""
        return cls(*_check_box(u_min, u_max, control_dim))

    @property
    def control_dim(self) -> int:
        return int(self.u_min.shape[0])

    @property
    def box(self) -> Box:
        return self

    def bounds(self, s: jax.Array) -> Bounds:
        del s
        return Bounds(self.u_min, self.u_max, jnp.ones(()), jnp.zeros_like(self.u_min))

    def for_trial(self, num_samples: int) -> Box:
        del num_samples
        return self


Box = _pytree(Box, ("u_min", "u_max"), ())
