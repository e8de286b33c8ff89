"""Kinematics of the 4-DoF scooping arm: base yaw plus three pitch joints (thesis §3.3.4).

The thesis names only the topology ("a four-degree-of-freedom arm with a spoon attached to
the end-effector", gravity-compensated and velocity-controlled); the dimensions below are
ours, those of a desktop arm whose dexterous workspace holds both 15 cm containers.

Joint angles q = (ψ, q1, q2, q3), rad. ψ turns the arm about the vertical axis; q1, q2, q3
pitch in the arm's vertical plane, positive up, so the elevation of link i is the partial
sum a_i = q1 + ... + q_i and the spoon's pitch is φ = q1 + q2 + q3 (0: the spoon's bowl
is level; negative: nose down). The tool point is the centre of the spoon bowl's floor,
offset from the wrist by ``TOOL_OFFSET`` in the spoon frame (x along the bowl, z its
normal), so that the spoon's handle rises steeply from the bowl to the wrist and clears a
container's wall while the bowl is in it.

The functions take an array module (``np`` or ``jax.numpy``) so the same kinematics serve
the env, the replay controller and a differentiable objective.
"""

from __future__ import annotations

import numpy as np

from trmbrl.errors import ConfigError

SHOULDER_HEIGHT = 0.14  # m, shoulder pitch axis above the table
LINK_LENGTHS = (0.22, 0.20)  # m, shoulder->elbow and elbow->wrist
TOOL_OFFSET = (0.07, -0.08)  # m, wrist -> bowl-floor centre in the spoon frame (x, z)
NUM_JOINTS = 4


def spoon_pitch(q, xp=np):
    """Spoon pitch φ = q1 + q2 + q3 (...,) in rad from joint angles q (..., 4)."""
    return q[..., 1] + q[..., 2] + q[..., 3]


def tool_point(q, xp=np):
    """Bowl-floor centre (..., 3) in m (world frame, base at the origin) from q (..., 4)."""
    psi, q1, q2 = q[..., 0], q[..., 1], q[..., 2]
    a1, a2, phi = q1, q1 + q2, spoon_pitch(q, xp)
    (l1, l2), (dx, dz) = LINK_LENGTHS, TOOL_OFFSET
    r = l1 * xp.cos(a1) + l2 * xp.cos(a2) + dx * xp.cos(phi) - dz * xp.sin(phi)
    z = SHOULDER_HEIGHT + l1 * xp.sin(a1) + l2 * xp.sin(a2) + dx * xp.sin(phi) + dz * xp.cos(phi)
    return xp.stack([r * xp.cos(psi), r * xp.sin(psi), z], axis=-1)


def spoon_rotation(psi, phi, xp=np):
    """Spoon frame orientation (..., 3, 3), columns = its x, y, z axes in the world frame.

    R = R_z(ψ) R_y(-φ): the bowl axis points radially outward, pitched up by φ.
    """
    cps, sps, cph, sph = xp.cos(psi), xp.sin(psi), xp.cos(phi), xp.sin(phi)
    zero = xp.zeros_like(psi)
    x_axis = xp.stack([cps * cph, sps * cph, sph], axis=-1)
    y_axis = xp.stack([-sps, cps, zero], axis=-1)
    z_axis = xp.stack([-cps * sph, -sps * sph, cph], axis=-1)
    return xp.stack([x_axis, y_axis, z_axis], axis=-1)


def forward(q, xp=np):
    """(tool point (..., 3) m, spoon rotation (..., 3, 3)) from joint angles q (..., 4)."""
    return tool_point(q, xp), spoon_rotation(q[..., 0], spoon_pitch(q, xp), xp)


def inverse(p, phi: float, elbow_up: bool = True) -> np.ndarray:
    """Joint angles (4,) that put the bowl-floor centre at ``p`` (3,) m with pitch ``phi`` rad.

    The spoon points radially away from the base (ψ = atan2(y, x)); the elbow-up branch
    keeps the forearm above the containers.

    Raises:
        ConfigError: ``p`` is on the yaw axis or out of reach, naming the point.
    """
    x, y, z = (float(v) for v in p)
    r = float(np.hypot(x, y))
    if r < 1e-6:
        raise ConfigError(f"tool point {tuple(p)} is on the yaw axis; its yaw is undefined")
    psi = float(np.arctan2(y, x))
    (l1, l2), (dx, dz) = LINK_LENGTHS, TOOL_OFFSET
    wr = r - (dx * np.cos(phi) - dz * np.sin(phi))
    wz = z - SHOULDER_HEIGHT - (dx * np.sin(phi) + dz * np.cos(phi))
    c2 = (wr * wr + wz * wz - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        raise ConfigError(
            f"tool point {tuple(float(v) for v in p)} m at pitch {phi:.3f} rad is "
            f"out of reach: the wrist would be {np.hypot(wr, wz):.3f} m from the "
            f"shoulder, links {LINK_LENGTHS}"
        )
    q2 = -np.arccos(c2) if elbow_up else np.arccos(c2)
    q1 = np.arctan2(wz, wr) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return np.array([psi, q1, q2, phi - q1 - q2])
