"""The biped's pMPC losses and theoretical velocities on the Gaussian belief (§4.3.3).

The planner's state is s = [μ, σ²] (2D,) of one of the three robot states
(:mod:`trmbrl.tasks.biped.states`): ``energy`` 9-dim [Θ, θ_T, E] (Eq. 4.41), ``tde2``
13-dim [Θ, θ_T, Θ̇, E] (Eq. 4.40; ``tde2-elastic`` is line 1014's reading,
[Θ, θ_T, Θ̇, P_z, Ṗ_R, Ṗ_T, E_S]), ``standard`` 16-dim [Θ, θ_T, Θ̇, P_z, Ṗ_R, Ṗ_T, Θ_S]
(Eq. 4.39). All start with Θ = [φ_swg, ψ_swg, φ_sup, ψ_sup] and θ_T.

**Energy from each state's own entries.** For ``energy``/``tde2``, 1ᵀE is the sum of the
four E entries: Gaussian with mean Σμ and variance Σσ² (the belief is diagonal). For
``standard`` (and ``tde2-elastic``, whose E_S is an entry) it is
m|g|P_z + ½mṖ_R² + ½m sign(Ṗ_T)Ṗ_T² + ½kΣΘ_S²; each term's mean and variance are exact
Gaussian moments (E[v²] = μ² + σ², Var[v²] = 4μ²σ² + 2σ⁴,
E[v|v|] = (μ² + σ²)(2Φ(μ/σ) - 1) + 2μσφ(μ/σ), E[v⁴] = μ⁴ + 6μ²σ² + 3σ⁴), summed as
independent, and 1ᵀE is then taken as Gaussian with those two moments.

**Expected losses (closed form).** For Y ~ N(m, v),

    E[exp(-|Y|)] = e^{v/2} [e^{-m} Φ((m - v)/√v) + e^{m} Φ((-m - v)/√v)],

evaluated with ``log_ndtr`` so that it stays finite for any m and v → 0 (where it becomes
exp(-|m|)). ℓ_DS = -E[exp(-|E* - 1ᵀE|)] (Eq. 4.30) is exact for the 9/13-dim states.
ℓ_SS (Eq. 4.31) uses Y_φ = φ*(ψ^w_sup) - φ_swg and Y_ψ = ψ^w*(ψ^w_sup) - (ψ_swg + θ_T),
with the swing references S_L, S_ψ at the predicted ψ^w_sup = ψ_sup + θ_T linearised at
the mean (delta method: var Y = Σ (∂Y/∂x_i)² σ²_i), then the same closed form.

**Theoretical velocities u*(s)** (the centre of the energy-aware space, Eq. 4.32-4.38) are
evaluated at the mean of every predicted state: DS φ̇*_sup from E_R* = max(E* - E_g -
sign(Ṗ_T)E_T, 0) (Eq. 4.33-4.34, A.12; for ``standard``, E_g and E_T from their entries
with E[v²] = μ² + σ²); SS α(φ* - φ_swg), α(ψ^w* - ψ^w_swg) (Eq. 4.35-4.36, ψ in world
space, SPEC §6).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
from jax.scipy.special import log_ndtr, ndtr

from trmbrl.errors import ConfigError
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped import kinematics as kin
from trmbrl.tasks.biped.energies import SPRING_K

#: state name -> dimension (Eq. 4.41, 4.40, 4.39).
STATE_DIMS = {"energy": 9, "tde2": 13, "tde2-elastic": 13, "standard": 16}
PHI_SWG, PSI_SWG, PHI_SUP, PSI_SUP, THETA_T = range(5)
_P_Z, _PR, _PT, _SPRINGS = 9, 10, 11, slice(12, 16)  # standard state entries
_E_S = 12  # tde2-elastic
_TINY = 1e-12


def check_state(name: str) -> int:
    """The dimension of state ``name``; a clear error for an unknown one."""
    if name not in STATE_DIMS:
        raise ConfigError(f"unknown biped state {name!r}; valid: {sorted(STATE_DIMS)}")
    return STATE_DIMS[name]


def expected_neg_abs_exp(m, v):
    """E[exp(-|Y|)] for Y ~ N(m, v), closed form (module docstring)."""
    v = jnp.maximum(v, 0.0)
    sd = jnp.sqrt(v + _TINY)
    a = 0.5 * v - m + log_ndtr((m - v) / sd)
    b = 0.5 * v + m + log_ndtr((-m - v) / sd)
    return jnp.exp(a) + jnp.exp(b)


def _sq_moments(mu, var):
    """(E[v²], Var[v²]) for v ~ N(mu, var)."""
    return mu * mu + var, 4.0 * mu * mu * var + 2.0 * var * var


def _signed_sq_moments(mu, var):
    """(E[v|v|], Var[v|v|]) for v ~ N(mu, var)."""
    sd = jnp.sqrt(var + _TINY)
    z = mu / sd
    pdf = jnp.exp(-0.5 * z * z) / jnp.sqrt(2.0 * jnp.pi)
    mean = (mu * mu + var) * (2.0 * ndtr(z) - 1.0) + 2.0 * mu * sd * pdf
    fourth = mu**4 + 6.0 * mu * mu * var + 3.0 * var * var
    return mean, jnp.maximum(fourth - mean * mean, 0.0)


@dataclass(frozen=True)
class EnergyView:
    """Reads the energies of one state layout from a belief s = [μ, σ²].

    Attributes:
        state: "energy", "tde2" or "standard".
        gait: gait parameters (mass, gravity, E*).
        stiffness: spring constant k [Nm/rad] (Table 4.1).
    """

    state: str = "energy"
    gait: gt.GaitParams = gt.GaitParams()
    stiffness: float = SPRING_K

    def __post_init__(self):
        check_state(self.state)

    @property
    def dim(self) -> int:
        return STATE_DIMS[self.state]

    def split(self, s):
        d = self.dim
        return s[:d], s[d : 2 * d]

    def moments(self, s):
        """(E[E_g], E[sign(Ṗ_T)E_T], E[1ᵀE], Var[1ᵀE]) of belief ``s`` [J], [J²]."""
        mu, var = self.split(s)
        if self.state in ("energy", "tde2"):
            e_mu, e_var = mu[-4:], var[-4:]
            return e_mu[0], e_mu[2], jnp.sum(e_mu), jnp.sum(e_var)
        m, g = self.gait.mass, self.gait.gravity
        e_g, v_g = m * g * mu[_P_Z], (m * g) ** 2 * var[_P_Z]
        r2, r2v = _sq_moments(mu[_PR], var[_PR])
        t2, t2v = _signed_sq_moments(mu[_PT], var[_PT])
        half_m, half_k = 0.5 * m, 0.5 * self.stiffness
        if self.state == "tde2-elastic":  # E_S is an entry of its own (line 1014)
            e_s, v_s = mu[_E_S], var[_E_S]
        else:
            s2, s2v = _sq_moments(mu[_SPRINGS], var[_SPRINGS])
            e_s, v_s = half_k * jnp.sum(s2), half_k**2 * jnp.sum(s2v)
        mean = e_g + half_m * (r2 + t2) + e_s
        variance = v_g + half_m**2 * (r2v + t2v) + v_s
        return e_g, half_m * t2, mean, variance


@dataclass(frozen=True)
class DSLoss:
    """ℓ_DS = -E[exp(-|E* - 1ᵀE|)], Eq. (4.30), over the Gaussian belief.

    ``e_star``: None uses E* of ``view.gait`` (Eq. 4.28); a number is a target of its own,
    a traced leaf when the loss is passed per reading (``Phase.loss_of``, Fig. 4.13).
    """

    view: EnergyView = EnergyView()
    e_star: Any = None

    def __call__(self, s, u, t):
        del u, t
        _, _, mean, var = self.view.moments(s)
        e_star = gt.target_energy(self.view.gait) if self.e_star is None else self.e_star
        return -expected_neg_abs_exp(e_star - mean, var)


jax.tree_util.register_dataclass(DSLoss, data_fields=["e_star"], meta_fields=["view"])


def _references(psi_w_sup, p: gt.GaitParams):
    _, phi_ref, psi_ref = gt.swing_reference(psi_w_sup, p)
    return phi_ref, psi_ref


@dataclass(frozen=True)
class SSLoss:
    """ℓ_SS of Eq. (4.31) at the predicted ψ^w_sup, expected over the belief."""

    gait: gt.GaitParams = gt.GaitParams()
    dim: int = 9

    def __call__(self, s, u, t):
        del u, t
        d = self.dim
        mu, var = s[:d], s[d : 2 * d]
        psi_w_sup = mu[PSI_SUP] + mu[THETA_T]
        (phi_ref, psi_ref), (dphi, dpsi) = jax.jvp(
            lambda x: _references(x, self.gait), (psi_w_sup,), (jnp.ones_like(psi_w_sup),)
        )
        y_phi = phi_ref - mu[PHI_SWG]
        y_psi = psi_ref - mu[PSI_SWG] - mu[THETA_T]
        v_sup, v_t = var[PSI_SUP], var[THETA_T]
        v_phi = dphi**2 * (v_sup + v_t) + var[PHI_SWG]
        v_psi = dpsi**2 * v_sup + (dpsi - 1.0) ** 2 * v_t + var[PSI_SWG]
        return -0.5 * expected_neg_abs_exp(y_phi, v_phi) - 0.5 * expected_neg_abs_exp(y_psi, v_psi)


@dataclass(frozen=True)
class DSTheoretical:
    """u*_DS(s) = [φ̇*_sup] of Eq. (4.33)-(4.34) and (A.12) at the belief mean."""

    view: EnergyView = EnergyView()

    def __call__(self, s):
        p = self.view.gait
        e_g, e_t, _, _ = self.view.moments(s)
        e_r = jnp.maximum(gt.target_energy(p) - e_g - e_t, 0.0)
        l_dot = jnp.sqrt(jnp.maximum(2.0 * e_r / p.mass, _TINY))
        sin_phi = jnp.maximum(jnp.sin(s[PHI_SUP]), 0.05)  # off the straight-leg singularity
        return jnp.reshape(-l_dot / (kin.L_LEG * sin_phi), (1,))


@dataclass(frozen=True)
class SSTheoretical:
    """u*_SS(s) = α[φ* - φ_swg, ψ^w* - ψ^w_swg], Eq. (4.35)-(4.36), at the belief mean."""

    gait: gt.GaitParams = gt.GaitParams()

    def __call__(self, s):
        phi_ref, psi_ref = _references(s[PSI_SUP] + s[THETA_T], self.gait)
        a = self.gait.alpha
        return jnp.stack([a * (phi_ref - s[PHI_SWG]), a * (psi_ref - s[PSI_SWG] - s[THETA_T])])


__all__ = [
    "DSLoss",
    "DSTheoretical",
    "EnergyView",
    "SSLoss",
    "SSTheoretical",
    "STATE_DIMS",
    "check_state",
    "expected_neg_abs_exp",
]
