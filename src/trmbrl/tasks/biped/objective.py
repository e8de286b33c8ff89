"""The biped's per-phase stage losses, thesis Eq. (4.30) and (4.31), on the energy state.

Both read the predicted mean of the Eq. 4.25 energy state x = [Θ, θ_T, E]
(:class:`~trmbrl.tasks.biped.states.EnergyState`; role-ordered, Eq. 4.26):

* DS, Eq. (4.30): ℓ_DS = -exp(-|E* - 1ᵀE|), E* of Eq. (4.28): the kick should bring the
  total energy to the walking reference;
* SS, Eq. (4.31): ℓ_SS = -½ exp(-|φ* - φ_swg|) - ½ exp(-|ψ^w* - ψ^w_swg|), the swing leg
  follows its references φ* = S_L(ψ^w_sup) (as φ, A.11), ψ^w* = S_ψ(ψ^w_sup) (Eq. 4.20-4.22,
  :func:`~trmbrl.tasks.biped.gait.swing_reference`), with ψ^w = ψ + θ_T (A.8).

Neither has a control term. A time index is accepted and unused (the references are
functions of the state, not of time).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from trmbrl.states.base import index_of
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped.states import ENERGY_NAMES, EnergyState


@dataclasses.dataclass(frozen=True)
class DSLoss:
    """Eq. (4.30) on the energy state; ``gait`` gives E* (Eq. 4.28)."""

    gait: gt.GaitParams = gt.GaitParams()

    def __call__(self, s: jax.Array, u: jax.Array, t: jax.Array) -> jax.Array:
        del u, t
        e = s[jnp.asarray(index_of(EnergyState(), *ENERGY_NAMES))]
        return -jnp.exp(-jnp.abs(gt.target_energy(self.gait) - jnp.sum(e)))


@dataclasses.dataclass(frozen=True)
class SSLoss:
    """Eq. (4.31) on the energy state; ``gait`` gives the swing references."""

    gait: gt.GaitParams = gt.GaitParams()

    def __call__(self, s: jax.Array, u: jax.Array, t: jax.Array) -> jax.Array:
        del u, t
        phi_swg, psi_swg, psi_sup, theta_t = (
            s[i] for i in index_of(EnergyState(), "phi_swg", "psi_swg", "psi_sup", "theta_T"))
        _, phi_ref, psi_w_ref = gt.swing_reference(psi_sup + theta_t, self.gait)
        return (-0.5 * jnp.exp(-jnp.abs(phi_ref - phi_swg))
                - 0.5 * jnp.exp(-jnp.abs(psi_w_ref - (psi_swg + theta_t))))
