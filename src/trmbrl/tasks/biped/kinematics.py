"""Joint / task / world-space conversions of the spring-loaded biped (thesis Appendix A.2).

Every function is pure and works elementwise on NumPy or ``jax.numpy`` arrays of any
(matching) shape; angles are in [rad], lengths in [m], velocities in [rad/s] or [m/s].

Sign conventions (shared with the MJCF built in :mod:`trmbrl.tasks.biped.model`):

* Sagittal plane: x forward, z up.
* ``theta1`` is the thigh angle and ``theta2`` the lever angle, both relative to the torso,
  measured from the torso's forward axis, positive when the link rotates downward
  (about +y). Both include their spring deflection, Eq. (A.13): θ_i = θ_i^act + θ_i^spr.
* ``psi`` (leg orientation) and ``theta_T`` (torso pitch) are measured from the downward
  vertical about -y: a positive ψ puts the foot in front of the hip, a positive θ_T
  leans the torso back. Hence ψ^w = ψ + θ_T, Eq. (A.8).
* ``phi`` is half the knee's outer angle: the thigh is at ψ + φ and the shin at ψ - φ from
  the leg axis, so L = (l_thigh + l_shin) cos φ, Eq. (A.11).

The parallel linkage is a parallelogram (l_rod = l_thigh, l_lever = l_knee), so the shin
keeps a fixed angle θ_knee to the lever: the knee joint angle is θ_knee + θ2 - θ1 = 2φ.
"""

from __future__ import annotations

import math

import numpy as np

#: Table 4.1 geometry [m] and knee angle [rad].
L_THIGH = 0.25
L_SHIN = 0.25
L_ROD = 0.25
L_LEVER = 0.0705
L_KNEE = 0.0705
THETA_KNEE = math.radians(110.0)
L_LEG = L_THIGH + L_SHIN


def _np(x):
    # dispatch to jax.numpy for jax arrays so that the functions stay jit-able
    mod = type(x).__module__
    if mod.startswith("jax") or mod.startswith("jaxlib"):
        import jax.numpy as jnp

        return jnp
    return np


def world_orientation(psi, theta_t):
    """ψ^w = ψ + θ_T, Eq. (A.8). Shapes broadcast; [rad]."""
    return psi + theta_t


def inner_angle(theta1, theta2, theta_knee=THETA_KNEE):
    """φ = ½(θ_knee - θ1 + θ2), Eq. (A.9). [rad]."""
    return 0.5 * (theta_knee - theta1 + theta2)


def orientation(theta1, theta2, theta_knee=THETA_KNEE):
    """ψ = ½(π - θ_knee - θ1 - θ2), Eq. (A.10). [rad]."""
    return 0.5 * (math.pi - theta_knee - theta1 - theta2)


def leg_length(phi, l_leg=L_LEG):
    """L = (l_thigh + l_shin) cos φ, Eq. (A.11). [m]."""
    return l_leg * _np(phi).cos(phi)


def leg_length_rate(phi, phi_dot, l_leg=L_LEG):
    """Speed of leg shortening, Eq. (A.12): (l_thigh + l_shin) φ̇ sin φ [m/s].

    Eq. (A.12) drops the sign of dL/dt = -(l_thigh + l_shin) φ̇ sin φ: a positive value
    here means the leg *shortens* (φ grows). Use :func:`extension_rate` for dL/dt.
    """
    return l_leg * phi_dot * _np(phi).sin(phi)


def extension_rate(phi, phi_dot, l_leg=L_LEG):
    """dL/dt = -(l_thigh + l_shin) φ̇ sin φ [m/s] (positive when the leg extends)."""
    return -leg_length_rate(phi, phi_dot, l_leg)


def phi_from_length(length, l_leg=L_LEG):
    """Inverse of Eq. (A.11): φ = arccos(L / (l_thigh + l_shin)) [rad]; L in [0, l_leg]."""
    xp = _np(length)
    return xp.arccos(xp.clip(length / l_leg, -1.0, 1.0))


def phi_rate_from_extension(phi, length_dot, l_leg=L_LEG):
    """Inverse of Eq. (A.12): φ̇ = -dL/dt / ((l_thigh + l_shin) sin φ) [rad/s].

    Singular at φ = 0 (straight leg); callers keep φ away from 0 (the gait uses φ ≥ 14°).
    """
    return -length_dot / (l_leg * _np(phi).sin(phi))


def joints_to_task(theta1, theta2, theta_knee=THETA_KNEE):
    """(θ1, θ2) -> (φ, ψ), Eq. (A.9)-(A.10)."""
    return inner_angle(theta1, theta2, theta_knee), orientation(theta1, theta2, theta_knee)


def task_to_joints(phi, psi, theta_knee=THETA_KNEE):
    """Inverse of Eq. (A.9)-(A.10): (φ, ψ) -> (θ1, θ2) [rad].

    θ1 = π/2 - ψ - φ and θ2 = π/2 - θ_knee - ψ + φ.
    """
    half_pi = 0.5 * math.pi
    return half_pi - psi - phi, half_pi - theta_knee - psi + phi


def task_to_joint_rates(phi_dot, psi_dot):
    """Task-space velocities (φ̇, ψ̇) -> joint / actuator velocities (θ̇1, θ̇2) [rad/s].

    The map is linear and constant: θ̇1 = -ψ̇ - φ̇ and θ̇2 = -ψ̇ + φ̇. With the springs at
    rest (θ̇^spr = 0) these are the actuator velocity commands.
    """
    return -psi_dot - phi_dot, -psi_dot + phi_dot


def joint_to_task_rates(theta1_dot, theta2_dot):
    """(θ̇1, θ̇2) -> (φ̇, ψ̇) [rad/s], the derivative of Eq. (A.9)-(A.10)."""
    return 0.5 * (theta2_dot - theta1_dot), -0.5 * (theta1_dot + theta2_dot)


def knee_angle(theta1, theta2, theta_knee=THETA_KNEE):
    """Knee joint angle of the parallelogram (shin relative to thigh) = 2φ [rad]."""
    return theta_knee + theta2 - theta1


def foot_offset(phi, psi_w, l_leg=L_LEG):
    """Foot centre relative to the hip in the world xz-plane, shape (..., 2) [m].

    (x, z) = L(φ) (sin ψ^w, -cos ψ^w).
    """
    xp = _np(phi)
    length = leg_length(phi, l_leg)
    return xp.stack([length * xp.sin(psi_w), -length * xp.cos(psi_w)], axis=-1)
