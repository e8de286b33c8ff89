"""Role-ordered readings of the biped (thesis Eq. 4.26-4.27, Fig. 4.4): pure NumPy.

The env reports per-leg readings (indexed left/right); states, the phase controllers and
the losses read them by role (support/swing). :func:`role_readings` makes that view for a
given support leg, with the energy vector E of Eq. 4.27. It is the one place where the
energies are computed: the env calls it for its own info, and a learning task calls it
again with the roles of time t to express a sample's target after a role swap (Eq. 4.13).
It needs no simulator, so a hardware driver can use it too.
"""

from __future__ import annotations

import numpy as np

from trmbrl.tasks.biped import energies

#: Per-leg entries of the env's info that the role view is made from.
PER_LEG_KEYS = ("phi", "psi", "psi_w", "phi_dot", "psi_dot", "theta_spr", "foot_pos", "com_pos", "com_vel")


def role_readings(
    info: dict,
    support: int,
    mass: float = energies.MASS,
    gravity: float = energies.GRAVITY,
    stiffness: float = energies.SPRING_K,
) -> dict:
    """The role-ordered entries for support leg ``support`` (0 left, 1 right).

    Args:
        info: per-leg readings (:data:`PER_LEG_KEYS`): φ, ψ, ψ^w, φ̇, ψ̇ (2,) [rad, rad/s],
            spring deflections (2, 2) [rad], feet xz (2, 2) [m], hip xz and velocity [m, m/s].
        support: the support leg's index; the other leg swings.
        mass, gravity, stiffness: the robot's m [kg], |g| [m/s²] and spring k [Nm/rad].

    Returns:
        support, swing, φ/ψ/φ̇/ψ̇/ψ^w of each role, ``spring_roles`` [swg, sup] (4,),
        ``com_height`` above the support foot, ``pr_dot``/``pt_dot`` and ``energy`` (4,).
    """
    sup, swg = int(support), 1 - int(support)
    phi, psi, psi_w = info["phi"], info["psi"], info["psi_w"]
    phi_dot, psi_dot = info["phi_dot"], info["psi_dot"]
    spr, feet = np.asarray(info["theta_spr"]), np.asarray(info["foot_pos"])
    hip, hip_vel = np.asarray(info["com_pos"]), np.asarray(info["com_vel"])
    height = float(hip[1] - feet[sup, 1])
    pr, pt = energies.radial_tangential(hip, hip_vel, feet[sup])
    spr_roles = np.concatenate([spr[swg], spr[sup]])
    energy = energies.energy_vector(height, pr, pt, spr_roles, mass, gravity, stiffness)
    return {
        "support": sup,
        "swing": swg,
        "phi_swg": float(phi[swg]),
        "psi_swg": float(psi[swg]),
        "phi_sup": float(phi[sup]),
        "psi_sup": float(psi[sup]),
        "phi_dot_swg": float(phi_dot[swg]),
        "psi_dot_swg": float(psi_dot[swg]),
        "phi_dot_sup": float(phi_dot[sup]),
        "psi_dot_sup": float(psi_dot[sup]),
        "psi_w_swg": float(psi_w[swg]),
        "psi_w_sup": float(psi_w[sup]),
        "spring_roles": spr_roles,
        "com_height": height,
        "pr_dot": float(pr),
        "pt_dot": float(pt),
        "energy": energy,
    }
