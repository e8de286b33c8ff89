"""Uncertainty-aware control spaces, thesis Eq. 3.5-3.7, and the linear-changing baseline.

* :class:`UncertaintyAware`: U' = [K_s u_min - K_t, K_s u_max - K_t] with
  K_s = (1-β_s) exp(-α_s ‖Σ_p‖₂) + β_s and K_t = (1 - exp(-α_t ‖Σ_p‖₂)) γ_t μ_ṗ.
  Σ_p is the vector of position variances read from s; with a diagonal Σ, ‖Σ_p‖₂ is the
  Euclidean norm of that vector. ``α = 0`` gives the "fixed" baseline.
* :class:`LinearChanging`: the thesis' baseline (§3.3.3), ‖Σ_p‖₂ replaced by 1/N.
* :func:`space_from_name`: the spaces of §3.3.3 by name.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.planning.control_spaces.base import (
    Bounds,
    Box,
    _check_nonneg,
    _finite_or,
    _pytree,
    _read,
)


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
