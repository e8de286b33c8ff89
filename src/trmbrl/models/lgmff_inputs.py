"""Checks of what a user passes to :class:`~trmbrl.models.lgmff.LGMFF`: data, keys, beliefs.

Every check raises an error that names the offending array and entry (``X[:, 3]``,
``var[2]``), never a NaN deep inside a fit; a loaded model's parameters are checked too, so
a corrupted file fails on load, not in a plan.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import (
    ConfigError,
    InsufficientDataError,
    NonFiniteError,
    ShapeError,
    check_finite,
    check_ndim,
)

if TYPE_CHECKING:
    from trmbrl.models.lgmff import LGMFF


def check_parameters(model: LGMFF) -> None:
    """Hyperparameters and scales must be finite and > 0, the statistics finite."""
    for name in ("lengthscales", "noise", "signal", "x_std", "y_std"):
        a = np.asarray(getattr(model, name), np.float64)
        if not np.all(np.isfinite(a) & (a > 0)):
            i = tuple(int(k) for k in np.argwhere(~(np.isfinite(a) & (a > 0)))[0])
            raise ConfigError(f"{name}{list(i)} = {float(a[i])}: must be finite and > 0")
    for name in ("omega", "x_mean", "y_mean", "gram", "phi_y", "yty"):
        check_finite(name, np.asarray(getattr(model, name)))
    if not float(model.count) >= 1:
        raise ConfigError(f"count = {float(model.count)}: a posterior needs at least one sample")


def as_key(key) -> jax.Array:
    """A PRNG key from None (key(0)), an int seed or a JAX key; anything else is a ConfigError."""
    if key is None:
        return jax.random.key(0)
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        if not 0 <= int(key) < 2**63:
            raise ConfigError(f"key must be a jax.random.key or an int seed in [0, 2**63), got {key}")
        return jax.random.key(int(key))
    if isinstance(key, jax.Array) and (
        jnp.issubdtype(key.dtype, jax.dtypes.prng_key) or (key.dtype == jnp.uint32 and key.shape == (2,))
    ):
        return key
    raise ConfigError(f"key must be a jax.random.key(...) or an int seed, got {key!r}")


def real_matrix(name: str, A) -> np.ndarray:
    """A finite real (N, K) float64 matrix, or an error naming ``name`` and the offence."""
    A = check_ndim(name, A, 2)
    if A.dtype.kind not in "fiu":
        raise ConfigError(f"{name} must hold real numbers, got dtype {A.dtype}")
    A = check_finite(name, A).astype(np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        spread = A.std(axis=0) if len(A) else np.zeros(A.shape[1])
    if not np.all(np.isfinite(spread)):
        j = int(np.argmax(~np.isfinite(spread)))
        raise NonFiniteError(
            f"{name}[:, {j}] overflows float64 when normalised (values up to "
            f"{float(np.max(np.abs(A[:, j]))):.3g}); rescale it"
        )
    return A


def validate_data(X, Y, num_frequencies, expect=None):
    X = real_matrix("X", X)
    Y = real_matrix("Y", Y)
    if X.shape[0] != Y.shape[0]:
        raise ShapeError(f"X and Y must have the same number of rows, got X {X.shape} and Y {Y.shape}")
    if X.shape[1] < Y.shape[1]:
        raise ShapeError(
            f"X must hold [state, control] with at least Y's {Y.shape[1]} state columns, got X {X.shape}"
        )
    if expect is not None and (X.shape[1], Y.shape[1]) != expect:
        raise ShapeError(
            f"expected X (N, {expect[0]}) and Y (N, {expect[1]}), got X {X.shape} and Y {Y.shape}"
        )
    if num_frequencies is not None:
        if isinstance(num_frequencies, bool) or not isinstance(num_frequencies, (int, np.integer)):
            raise ConfigError(f"num_frequencies must be an int, got {num_frequencies!r}")
        if int(num_frequencies) < 1:
            raise ShapeError(f"num_frequencies must be ≥ 1, got {num_frequencies}")
        if X.shape[0] < 2:
            raise InsufficientDataError(
                f"fitting needs at least 2 samples to normalise, got N = {X.shape[0]}"
            )
    elif X.shape[0] < 1:
        raise InsufficientDataError("update needs at least 1 sample, got N = 0")
    return X, Y


def check_belief(mean, var, u, d, nu):
    for name, arr, size in (("mean", mean, d), ("var", var, d), ("u", u, nu)):
        if jnp.shape(arr) != (size,):
            raise ShapeError(f"{name} must have shape ({size},), got {jnp.shape(arr)}")
    if not isinstance(var, jax.core.Tracer) and not isinstance(mean, jax.core.Tracer):
        from trmbrl.errors import InvalidBeliefError

        v = np.asarray(var)
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            i = int(np.argmax(~np.isfinite(v) | (v < 0)))
            raise InvalidBeliefError(f"var[{i}] = {float(v[i])}: belief variances must be finite and ≥ 0")
        check_finite("mean", mean)
        check_finite("u", u)
