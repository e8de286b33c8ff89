"""Energies and CoM velocity signals of the biped (thesis Eq. 4.4-4.6, 4.27, Fig. 4.4).

Pure functions on NumPy arrays (float64); a leading batch shape is allowed everywhere.
Masses in [kg], lengths in [m], velocities in [m/s], energies in [J].
"""

from __future__ import annotations

import numpy as np

#: Table 4.1.
MASS = 11.25
GRAVITY = 9.807
SPRING_K = 150.0


def gravitational(height, mass=MASS, gravity=GRAVITY):
    """E_g = m |g| h, Eq. (4.4). ``height`` [m] -> [J]."""
    return mass * gravity * np.asarray(height)


def kinetic(velocity, mass=MASS):
    """E_k = ½ m v∘², Eq. (4.5), elementwise. ``velocity`` (...) [m/s] -> (...) [J]."""
    v = np.asarray(velocity)
    return 0.5 * mass * v * v


def elastic(spring_deflections, stiffness=SPRING_K):
    """E_S = ½ Θ_Sᵀ K Θ_S, Eq. (4.6), with K = k·I. ``spring_deflections`` (..., k) [rad]."""
    s = np.asarray(spring_deflections)
    return 0.5 * stiffness * np.sum(s * s, axis=-1)


def radial_tangential(com_pos, com_vel, foot_pos):
    """CoM velocity along and across the support leg (Fig. 4.4).

    Args:
        com_pos: CoM (hip) position in the world xz-plane, shape (..., 2) [m].
        com_vel: CoM velocity, shape (..., 2) [m/s].
        foot_pos: Support-foot position, shape (..., 2) [m].

    Returns:
        (Ṗ_R, Ṗ_T), each shape (...) [m/s]. Ṗ_R > 0 when the hip moves away from the foot
        (the leg extends); Ṗ_T > 0 when it moves forward about the foot, e_T = (r_z, -r_x)/|r|.
    """
    r = np.asarray(com_pos) - np.asarray(foot_pos)
    v = np.asarray(com_vel)
    norm = np.linalg.norm(r, axis=-1)
    pr = (r[..., 0] * v[..., 0] + r[..., 1] * v[..., 1]) / norm
    pt = (r[..., 1] * v[..., 0] - r[..., 0] * v[..., 1]) / norm
    return pr, pt


def energy_vector(height, pr_dot, pt_dot, spring_deflections, mass=MASS, gravity=GRAVITY, stiffness=SPRING_K):
    """E = [E_g, E_R, sign(Ṗ_T)·E_T, E_S], Eq. (4.27), shape (..., 4) [J].

    Args:
        height: CoM height above the support foot, shape (...) [m].
        pr_dot, pt_dot: Radial and tangential CoM velocity, shape (...) [m/s].
        spring_deflections: All four spring deflections, shape (..., 4) [rad].
    """
    pt = np.asarray(pt_dot)
    return np.stack(
        [
            gravitational(height, mass, gravity),
            kinetic(pr_dot, mass),
            np.sign(pt) * kinetic(pt, mass),
            elastic(spring_deflections, stiffness),
        ],
        axis=-1,
    )
