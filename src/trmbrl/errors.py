"""One error hierarchy for the whole package, so users can catch ``TrmbrlError``.

Every error names the offending value (its argument name, shape or key) so that a user can
fix the call without reading our source.
"""

from __future__ import annotations

import numpy as np


class TrmbrlError(Exception):
    """Base class of every error raised by trmbrl."""


class ShapeError(TrmbrlError, ValueError):
    """An array has the wrong number of dimensions or the wrong size."""


class NonFiniteError(TrmbrlError, ValueError):
    """An array holds NaN or inf where finite numbers are required."""


class InsufficientDataError(TrmbrlError, ValueError):
    """Too few samples for the requested fit."""


class InvalidBeliefError(TrmbrlError, ValueError):
    """A Gaussian belief has a negative or non-finite variance."""


class ConfigError(TrmbrlError, ValueError):
    """A configuration has an unknown key or an invalid value."""


class ModelFileError(TrmbrlError, ValueError):
    """A saved model file is missing fields, has the wrong version, or is corrupt."""


def check_finite(name: str, array) -> np.ndarray:
    """Return ``array`` as a NumPy array, raising if it holds NaN or inf.

    The message names the argument and the first offending index, e.g.
    ``X[12, 3] is nan``.
    """
    arr = np.asarray(array)
    if arr.dtype.kind not in "fciu":
        raise TrmbrlError(f"{name} must be numeric, got dtype {arr.dtype}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f"{name}[{', '.join(map(str, idx))}]" if idx else name
        raise NonFiniteError(
            f"{where} is {float(arr[idx]) if arr.dtype.kind == 'f' else arr[idx]}; {int(bad.sum())} non-finite value(s) in {name} "
            f"of shape {arr.shape}"
        )
    return arr


def check_ndim(name: str, array, ndim: int | tuple[int, ...]) -> np.ndarray:
    """Return ``array`` as a NumPy array, raising a ShapeError unless its ndim matches."""
    arr = np.asarray(array)
    allowed = (ndim,) if isinstance(ndim, int) else ndim
    if arr.ndim not in allowed:
        raise ShapeError(f"{name} must have ndim in {allowed}, got shape {arr.shape}")
    return arr


def check_action(action, size: int):
    """An env action as a finite float64 vector (size,).

    Raises:
        ConfigError: not numbers; ShapeError: wrong shape; NonFiniteError: NaN or inf.
    """
    import numpy as np

    try:
        u = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"action must be {size} numbers, got {action!r}") from e
    if u.shape != (size,):
        raise ShapeError(f"action must have shape ({size},), got {u.shape}")
    return check_finite("action", u)
