"""The energy-state-aware control space, thesis Eq. 4.32: [u*(s) - δ, u*(s) + δ] ∩ U.

u* is a task-supplied theoretical control (the biped's Eq. 4.33-4.36). It is clipped into
U before ±δ is applied, so the space is never empty.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.planning.control_spaces.base import Bounds, Box, _as_vector, _finite_or, _pytree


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


EnergyStateAware = _pytree(EnergyStateAware, ("box", "delta"), ("theoretical",))
