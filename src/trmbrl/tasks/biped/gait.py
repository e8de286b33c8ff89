"""Gait parameters, reference energy, swing references, requirements and theoretical
velocities of the biped walk (thesis §4.2.4, §4.3.3, Eq. 4.17-4.22, 4.28, 4.33-4.36).

Angles [rad], lengths [m], energies [J], velocities [rad/s]. World-space orientations
ψ^w follow kinematics.py: positive when the foot is in front of the hip.

DS/SS requirements (the thesis' Eq. 4.14-4.16 are missing; reconstructed from §4.2.4,
§4.3.3 and Fig. 4.2):

* R^DS: (a) the angle between the legs matches the stride, ψ^w_swg - ψ^w_sup = θ_stride;
  (b) the swing (front) leg holds the stance configuration, L_swg = L_stan. The support
  (rear) leg's φ_sup is the control (the kick, Eq. 4.29); ψ_sup, ψ_swg and φ_swg are held
  by PD.
* R^SS: (a) the support leg holds L_sup = L_stan; (b) the torso holds θ_T = -5°, which
  the support hip achieves by tracking ψ_sup ← ψ_sup + (θ_T - θ_T*) (with the foot
  planted, θ_T = ψ^w_sup - ψ_sup). The swing leg is the control (Eq. 4.31).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trmbrl.tasks.biped import kinematics as kin
from trmbrl.tasks.biped.energies import GRAVITY, MASS


@dataclass(frozen=True)
class GaitParams:
    """The four gait parameters of §4.2.4 with the values of §4.3.3.

    Attributes:
        phi_stance: φ of the stance leg length L_stan [rad] (14°).
        phi_lift: φ of the lifted leg length L_lift [rad] (37°).
        theta_stride: Target angle between the legs at touchdown [rad] (28°).
        v_peak: Target CoM speed at the peak (x only) [m/s] (0.4).
        torso_pitch: Torso pitch held in SS [rad] (-5°).
        alpha: SS velocity scale of Eq. 4.35-4.36 [1/s] (= the 40 Hz control rate).
        settle: Fraction of the support-leg sweep after which the swing leg holds its
            touchdown configuration (θ_set of Fig. 4.5).
        mass: Robot mass m [kg]. gravity: |g| [m/s^2].
    """

    phi_stance: float = math.radians(14.0)
    phi_lift: float = math.radians(37.0)
    theta_stride: float = math.radians(28.0)
    v_peak: float = 0.4
    torso_pitch: float = math.radians(-5.0)
    alpha: float = 40.0
    settle: float = 0.8
    mass: float = MASS
    gravity: float = GRAVITY

    @property
    def l_stance(self) -> float:
        """L_stan = (l_thigh + l_shin) cos φ_min [m]."""
        return float(kin.leg_length(self.phi_stance))

    @property
    def l_lift(self) -> float:
        """L_lift = (l_thigh + l_shin) cos φ_max [m]."""
        return float(kin.leg_length(self.phi_lift))


def target_energy(p: GaitParams = GaitParams()) -> float:
    """E* = m|g|L_stan + ½ m 1ᵀv_p∘², Eq. (4.28) [J] (≈ 54.426 J for the defaults)."""
    return p.mass * p.gravity * p.l_stance + 0.5 * p.mass * p.v_peak**2


def reference_energies(p: GaitParams = GaitParams()) -> tuple[float, float]:
    """(E_g*, E_k*) of the DS reference trajectory, Eq. (4.17)-(4.18) [J]."""
    return p.mass * p.gravity * p.l_stance, 0.5 * p.mass * p.v_peak**2


def ds_kick_velocity(energy, phi_sup, p: GaitParams = GaitParams(), with_springs: bool = False):
    """Theoretical DS kick φ̇*_sup, Eq. (4.33)-(4.34) and (A.12).

    E_R* = max(E* - E_g - sign(Ṗ_T)E_T, 0) and L̇* = sqrt(2 E_R*/m); the leg extends at
    L̇*, so φ̇*_sup = -L̇* / ((l_thigh + l_shin) sin φ_sup) ≤ 0.

    ``with_springs`` also counts the elastic energy E_S as already provided,
    E_R* = max(E* - E_g - sign(Ṗ_T)E_T - E_S, 0): the deficit of the 1ᵀE that the DS loss
    (Eq. 4.30) scores. Eq. 4.33 leaves E_S out; the oracle showed that this forces kicks
    at DS steps where 1ᵀE is already above E* (docs/results/biped/oracle.md). A diagnostic
    variant, not the default.

    Args:
        energy: The energy vector of Eq. 4.27, shape (..., 4) [J].
        phi_sup: Support-leg φ, shape (...) [rad].

    Returns:
        (φ̇*_sup [rad/s], L̇*_sup [m/s]), each shape (...).
    """
    e = np.asarray(energy)
    stored = e[..., 3] if with_springs else 0.0
    e_r = np.maximum(target_energy(p) - e[..., 0] - e[..., 2] - stored, 0.0)
    l_dot = np.sqrt(2.0 * e_r / p.mass)
    return kin.phi_rate_from_extension(np.asarray(phi_sup), l_dot), l_dot


def ss_velocities(phi_ref, psi_w_ref, phi_swg, psi_w_swg, p: GaitParams = GaitParams()):
    """Theoretical SS swing velocities, Eq. (4.35)-(4.36): α (target - current) [rad/s].

    ψ is compared in world space, the space of the reference (Eq. 4.31); since
    ψ̇^w = ψ̇ + θ̇_T, the same rate drives the local ψ_swg.
    """
    return p.alpha * (phi_ref - phi_swg), p.alpha * (psi_w_ref - psi_w_swg)


def smooth_step(x, start, end):
    """Sigmoid-shaped quintic ramp: 0 for x ≤ start, 1 for x ≥ end, C² in between.

    NumPy or JAX arrays (jit-able, so the planner's losses can call the references).
    """
    xp = kin._np(x)
    t = xp.clip((xp.asarray(x) - start) / (end - start), 0.0, 1.0)
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


def swing_progress(psi_w_sup, p: GaitParams = GaitParams()):
    """Progress s of the SS sweep: 0 when ψ^w_sup = +θ_s/2 (support leg in front), 1 at -θ_s/2."""
    return (0.5 * p.theta_stride - kin._np(psi_w_sup).asarray(psi_w_sup)) / p.theta_stride


def swing_reference(psi_w_sup, p: GaitParams = GaitParams()):
    """Swing-leg references L*_swg = S_L(ψ^w_sup), ψ*_swg = S_ψ(ψ^w_sup), Eq. (4.20)-(4.22).

    Sigmoid-shaped ramps (:func:`smooth_step`) in the spirit of Fig. 4.5: the leg shortens
    to L_lift in the first quarter of the sweep and is back at L_stan by ``settle``; the
    angle to the support leg goes from
    -θ_stride (behind) to +θ_stride (in front) and is held there from ``settle`` on, so
    the touchdown configuration satisfies R^DS.

    Args:
        psi_w_sup: Support-leg world orientation, shape (...) [rad].

    Returns:
        (L*_swg [m], φ*_swg [rad], ψ^w*_swg [rad]), each shape (...).
    """
    s = swing_progress(psi_w_sup, p)
    lift = smooth_step(s, 0.0, 0.25) - smooth_step(s, p.settle - 0.3, p.settle)
    length = p.l_stance - (p.l_stance - p.l_lift) * lift
    turn = smooth_step(s, 0.05, p.settle)
    psi_w = kin._np(psi_w_sup).asarray(psi_w_sup) + p.theta_stride * (2.0 * turn - 1.0)
    return length, kin.phi_from_length(length), psi_w


def ds_requirement(psi_w_swg, psi_w_sup, phi_swg, p: GaitParams = GaitParams()):
    """Residuals of R^DS: (ψ^w_swg - ψ^w_sup - θ_stride [rad], L_swg - L_stan [m])."""
    return psi_w_swg - psi_w_sup - p.theta_stride, kin.leg_length(phi_swg) - p.l_stance


def ss_requirement(phi_sup, theta_t, p: GaitParams = GaitParams()):
    """Residuals of R^SS: (L_sup - L_stan [m], θ_T - θ_T* [rad])."""
    return kin.leg_length(phi_sup) - p.l_stance, theta_t - p.torso_pitch
