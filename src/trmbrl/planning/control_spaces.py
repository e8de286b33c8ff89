"""State-dependent control spaces U'_k = g(U, ŝ_k) (thesis Eq. 3.4-3.7 and Eq. 4.32).

Each control space is a small frozen object, registered as a JAX pytree, that implements
the :class:`ControlSpace` protocol: ``bounds(s) -> Bounds`` maps a deterministic
reformulated state s = [μ, diag Σ] (Eq. 3.2, shape (2D,)) to per-entry control bounds
(lo, hi), shape (U,), together with the K_s and K_t they were built from (what the loop
logs, so nothing is recomputed); ``box`` is the standard space U; ``for_trial(N)`` is the
one per-trial update (the sample count of :class:`LinearChanging`). Numeric parameters are
pytree leaves, so a per-trial update never recompiles a jitted planner.

* :class:`Box` - the standard space U = [u_min, u_max].
* :class:`UncertaintyAware` - Eq. 3.5-3.7: U' = [K_s u_min - K_t, K_s u_max - K_t] with
  K_s = (1-β_s) exp(-α_s ‖Σ_p‖₂) + β_s and K_t = (1 - exp(-α_t ‖Σ_p‖₂)) γ_t μ_ṗ.
  Σ_p is the vector of position variances read from s; with a diagonal Σ, ‖Σ_p‖₂ is the
  Euclidean norm of that vector. ``α = 0`` gives the "fixed" baseline.
* :class:`LinearChanging` - the thesis' baseline: ‖Σ_p‖₂ replaced by 1/N.
* :class:`EnergyStateAware` - Eq. 4.32: [u* - δ, u* + δ] around a task-supplied theoretical
  control u*(s). u* is clipped into U before ±δ is applied, so the space is never empty.

Eq. 3.5 and Eq. 4.32 require U' ⊂ U; with ``clip=True`` (the default) the bounds are
clipped into [u_min, u_max], which keeps lo <= hi because K_s > 0.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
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


def _scale_translate(box: Box, measure, mu_vel, alpha_s, alpha_t, beta_s, gamma_t, clip):
    """Eq. 3.5-3.7 given the uncertainty measure (‖Σ_p‖₂ or 1/N)."""
    k_s = (1.0 - beta_s) * jnp.exp(-alpha_s * measure) + beta_s
    k_t = (1.0 - jnp.exp(-alpha_t * measure)) * gamma_t * mu_vel
    lo = k_s * box.u_min - k_t
    hi = k_s * box.u_max - k_t
    if clip:  # Eq. 3.5 requires U' ⊂ U
        lo = jnp.clip(lo, box.u_min, box.u_max)
        hi = jnp.clip(hi, box.u_min, box.u_max)
    return Bounds(lo, hi, k_s, k_t)


def _indices(name: str, idx, limit: int | None = None) -> tuple[int, ...]:
    out = tuple(int(i) for i in np.atleast_1d(idx))
    if not out or any(i < 0 for i in out) or len(set(out)) != len(out):
        raise ConfigError(f"{name} must be distinct non-negative indices, got {idx!r}")
    return out


@dataclasses.dataclass(frozen=True)
class UncertaintyAware:
    """Uncertainty-aware control space, thesis Eq. 3.5-3.7.

    Attributes:
        box: the standard space U.
        alpha_s, alpha_t: uncertainty sensitivities (>= 0; the thesis' ln α = 6 is α = e⁶).
        beta_s: minimum scaling value, in [0, 1).
        gamma_t: velocity sensitivity (>= 0), in control units per velocity unit.
        position_indices: entries of μ that are positions p (their variances form Σ_p).
        velocity_indices: entries of μ that are velocities ṗ, one per control entry.
        clip: clip the bounds into U (Eq. 3.5's U' ⊂ U).
    """

    box: Box
    alpha_s: jax.Array
    alpha_t: jax.Array
    beta_s: jax.Array
    gamma_t: jax.Array
    position_indices: tuple[int, ...]
    velocity_indices: tuple[int, ...]
    clip: bool = True

    @classmethod
    def create(
        cls,
        u_min,
        u_max,
        *,
        alpha_s: float,
        alpha_t: float,
        beta_s: float = 0.3,
        gamma_t: float = 0.2,
        position_indices,
        velocity_indices,
        clip: bool = True,
    ) -> UncertaintyAware:
        """Validate and build (thesis defaults β_s = 0.3, γ_t = 0.2)."""
        vel = _indices("velocity_indices", velocity_indices)
        if max(np.size(u_min), np.size(u_max)) not in (1, len(vel)):
            raise ConfigError(
                f"need one velocity index per control entry, got "
                f"velocity_indices={vel} for u_min={u_min!r}, u_max={u_max!r}"
            )
        box = Box.create(u_min, u_max, len(vel))
        if not 0.0 <= beta_s < 1.0:
            raise ConfigError(f"beta_s must be in [0, 1) so that K_s is in (0, 1], got {beta_s!r}")
        if beta_s == 0.0:
            raise ConfigError("beta_s = 0 lets K_s reach 0 (an empty control space, A2); use > 0")
        return cls(
            box,
            _check_nonneg("alpha_s", alpha_s),
            _check_nonneg("alpha_t", alpha_t),
            jnp.asarray(float(beta_s)),
            _check_nonneg("gamma_t", gamma_t),
            _indices("position_indices", position_indices),
            vel,
            bool(clip),
        )

    def uncertainty(self, s: jax.Array) -> jax.Array:
        """‖Σ_p‖₂: Euclidean norm of the position variances in s = [μ, diag Σ], shape ().

        A non-finite norm reads as the largest finite one, so K_s takes its most cautious
        value β_s.
        """
        var_p = _read(s, self.position_indices, "position_indices", s.shape[-1] // 2)
        norm = jnp.linalg.norm(var_p)
        return _finite_or(norm, jnp.finfo(norm.dtype).max)

    @property
    def control_dim(self) -> int:
        return self.box.control_dim

    def bounds(self, s: jax.Array) -> Bounds:
        mu_vel = _finite_or(_read(s, self.velocity_indices, "velocity_indices"), 0.0)
        return _scale_translate(
            self.box,
            self.uncertainty(s),
            mu_vel,
            self.alpha_s,
            self.alpha_t,
            self.beta_s,
            self.gamma_t,
            self.clip,
        )

    def for_trial(self, num_samples: int) -> UncertaintyAware:
        del num_samples
        return self


@dataclasses.dataclass(frozen=True)
class LinearChanging:
    """Baseline of thesis §3.3.3: Eq. 3.5-3.7 with ‖Σ_p‖₂ replaced by 1/N.

    Attributes mirror :class:`UncertaintyAware`; ``num_samples`` (N, a leaf) is updated
    between trials with :meth:`with_num_samples`, which does not recompile a planner.
    """

    box: Box
    alpha_s: jax.Array
    alpha_t: jax.Array
    beta_s: jax.Array
    gamma_t: jax.Array
    num_samples: jax.Array
    velocity_indices: tuple[int, ...]
    clip: bool = True

    @classmethod
    def create(
        cls,
        u_min,
        u_max,
        *,
        alpha_s: float,
        alpha_t: float,
        beta_s: float = 0.3,
        gamma_t: float = 0.2,
        velocity_indices,
        num_samples: int = 1,
        clip: bool = True,
    ) -> LinearChanging:
        ua = UncertaintyAware.create(
            u_min,
            u_max,
            alpha_s=alpha_s,
            alpha_t=alpha_t,
            beta_s=beta_s,
            gamma_t=gamma_t,
            position_indices=(0,),
            velocity_indices=velocity_indices,
            clip=clip,
        )
        out = cls(
            ua.box,
            ua.alpha_s,
            ua.alpha_t,
            ua.beta_s,
            ua.gamma_t,
            jnp.asarray(1.0),
            ua.velocity_indices,
            ua.clip,
        )
        return out.with_num_samples(num_samples)

    def with_num_samples(self, num_samples: int) -> LinearChanging:
        """A copy with N = ``num_samples`` (>= 1) collected samples."""
        if not (num_samples >= 1 and math.isfinite(num_samples)):
            raise ConfigError(f"num_samples must be a finite count >= 1, got {num_samples!r}")
        return dataclasses.replace(self, num_samples=jnp.asarray(float(num_samples)))

    @property
    def control_dim(self) -> int:
        return self.box.control_dim

    def bounds(self, s: jax.Array) -> Bounds:
        mu_vel = _finite_or(_read(s, self.velocity_indices, "velocity_indices"), 0.0)
        return _scale_translate(
            self.box,
            1.0 / self.num_samples,
            mu_vel,
            self.alpha_s,
            self.alpha_t,
            self.beta_s,
            self.gamma_t,
            self.clip,
        )

    def for_trial(self, num_samples: int) -> LinearChanging:
        """The per-trial update: N = ``num_samples``."""
        return self.with_num_samples(num_samples)


@dataclasses.dataclass(frozen=True)
class EnergyStateAware:
    """Energy-state-aware control space, thesis Eq. 4.32: u ∈ [u*(s) - δ, u*(s) + δ] ∩ U.

    Attributes:
        box: the standard space U (the result is clipped into it).
        delta: half-widths δ, shape (U,), > 0 (the thesis uses 1.2 rad/s).
        theoretical: task-supplied u*(s): (2D,) -> (U,), jit-able (Eq. 4.33-4.36).
    """

    box: Box
    delta: jax.Array
    theoretical: Callable[[jax.Array], jax.Array]

    @classmethod
    def create(cls, u_min, u_max, *, delta, theoretical) -> EnergyStateAware:
        size = max(np.size(u_min), np.size(u_max), np.size(delta))
        box = Box.create(u_min, u_max, size)
        d = _as_vector("delta", delta, box.control_dim)
        if not bool(np.all(np.asarray(d) > 0)):
            raise ConfigError(f"delta must be > 0 entry-wise, got {d}")
        if not callable(theoretical):
            raise ConfigError(f"theoretical must be callable s -> u*, got {theoretical!r}")
        return cls(box, d, theoretical)

    @property
    def control_dim(self) -> int:
        return self.box.control_dim

    def bounds(self, s: jax.Array) -> Bounds:
        # No u* (non-finite): centre on the middle of U, so the space stays 2δ wide.
        u_star = _finite_or(self.theoretical(s), 0.5 * (self.box.u_min + self.box.u_max))
        u_star = jnp.clip(u_star, self.box.u_min, self.box.u_max)
        lo = jnp.clip(u_star - self.delta, self.box.u_min, self.box.u_max)
        hi = jnp.clip(u_star + self.delta, self.box.u_min, self.box.u_max)
        return Bounds(lo, hi, jnp.ones(()), jnp.zeros_like(self.delta))

    def for_trial(self, num_samples: int) -> EnergyStateAware:
        del num_samples
        return self


Box = _pytree(Box, ("u_min", "u_max"), ())
UncertaintyAware = _pytree(
    UncertaintyAware,
    ("box", "alpha_s", "alpha_t", "beta_s", "gamma_t"),
    ("position_indices", "velocity_indices", "clip"),
)
LinearChanging = _pytree(
    LinearChanging,
    ("box", "alpha_s", "alpha_t", "beta_s", "gamma_t", "num_samples"),
    ("velocity_indices", "clip"),
)
EnergyStateAware = _pytree(EnergyStateAware, ("box", "delta"), ("theoretical",))


SPACE_NAMES = ("box", "fixed", "linear", "uncertainty")


def space_from_name(
    name: str,
    u_max: float,
    *,
    ln_alpha_s: float | None,
    ln_alpha_t: float | None,
    position_indices,
    velocity_indices,
    beta_s: float = 0.3,
    gamma_t: float = 0.2,
):
    """The control spaces of thesis §3.3.3 by name, on U = [-u_max, u_max] per entry.

    ``"box"``: U itself; ``"fixed"``: Eq. 3.5-3.7 with α_s = α_t = 0 (K_s = 1, K_t = 0, the
    contact-unsafe baseline); ``"uncertainty"``: Eq. 3.5-3.7 on ‖Σ_p‖₂ (ours);
    ``"linear"``: ‖Σ_p‖₂ replaced by 1/N. ``ln_alpha_*`` = None means α = 0.
    """

    def alpha(ln):
        return 0.0 if ln is None else math.exp(ln)

    common = dict(beta_s=beta_s, gamma_t=gamma_t, velocity_indices=velocity_indices)
    if name == "box":
        return Box.create(-u_max, u_max, len(tuple(velocity_indices)))
    if name == "fixed":
        return UncertaintyAware.create(
            -u_max, u_max, alpha_s=0.0, alpha_t=0.0, position_indices=position_indices, **common
        )
    if name == "uncertainty":
        return UncertaintyAware.create(
            -u_max,
            u_max,
            alpha_s=alpha(ln_alpha_s),
            alpha_t=alpha(ln_alpha_t),
            position_indices=position_indices,
            **common,
        )
    if name == "linear":
        return LinearChanging.create(
            -u_max, u_max, alpha_s=alpha(ln_alpha_s), alpha_t=alpha(ln_alpha_t), **common
        )
    raise ConfigError(f"unknown control space {name!r}; valid: {', '.join(SPACE_NAMES)}")
