"""PD holds and task-to-actuator velocity commands (thesis §4.3.3).

The motors are velocity-controlled, so a PD "hold" outputs a velocity command: the
position error scaled by ``kp`` [1/s] minus a ``kd``-scaled measured rate (which damps
the spring oscillation that the series springs would otherwise ring with). Everything is
a pure function on NumPy arrays; rates in [rad/s].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trmbrl.tasks.biped import kinematics as kin


@dataclass(frozen=True)
class PDGains:
    """Gains of a velocity-output PD hold.

    Attributes:
        kp: Position gain [1/s]: commanded rate per rad of error.
        kd: Rate gain [-]: fraction of the measured rate subtracted.
        limit: Command clip [rad/s].
    """

    kp: float = 20.0
    kd: float = 0.0
    limit: float = 6.0


def pd_velocity(target, current, rate, gains: PDGains = PDGains()):
    """Velocity command u = clip(kp (target - current) - kd rate, ±limit) [rad/s]."""
    u = gains.kp * (np.asarray(target) - np.asarray(current)) - gains.kd * np.asarray(rate)
    return np.clip(u, -gains.limit, gains.limit)


def leg_command(phi_dot, psi_dot, limit: float = 6.0):
    """Task-space rates of one leg -> its two actuator velocity commands, shape (..., 2).

    θ̇1 = -ψ̇ - φ̇ and θ̇2 = -ψ̇ + φ̇ (inverse of Eq. A.9-A.10), clipped to ±``limit``.
    """
    t1, t2 = kin.task_to_joint_rates(np.asarray(phi_dot), np.asarray(psi_dot))
    return np.clip(np.stack([t1, t2], axis=-1), -limit, limit)


def action_from_roles(support: int, sup_cmd, swg_cmd) -> np.ndarray:
    """Assemble the env action [θ̇1_left, θ̇2_left, θ̇1_right, θ̇2_right] from role commands.

    Args:
        support: Index of the support leg (0 left, 1 right).
        sup_cmd, swg_cmd: Actuator commands of the support and swing leg, shape (2,).
    """
    legs = [None, None]
    legs[support] = np.asarray(sup_cmd, dtype=np.float64)
    legs[1 - support] = np.asarray(swg_cmd, dtype=np.float64)
    return np.concatenate(legs)
