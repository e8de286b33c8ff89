"""The scoop-and-pour reference: spoon positions and orientations over 65 x 0.2 s (§3.3.4).

The thesis' reference is a human demonstration (Fig. 3.13) that we do not have; this one is
designed from the phases a person goes through: dip the spoon nose-down into the pile,
drag it through the pile, level it, lift it, carry it over to the other container
(a 90° turn of the base), tilt it to pour, and return it upright.

The spoon is described in cylindrical coordinates around the base: yaw ψ, radius r and
height z of the bowl-floor centre, and pitch φ (see :mod:`.kinematics`). Each coordinate
moves between its own keyframes by minimum-jerk (quintic) segments that start and end at
rest, so the motion is smooth (C²) and the phases may overlap (the pour starts tilting
while the yaw is finishing). Segment times keep every joint's acceleration below the
control bound of Eq. 3.8's command, 0.2 rad/s per 0.2 s step = 1 rad/s² (a test checks
the sampled joint trajectory), so a perfect controller can follow it.

Positions and orientations are sampled at the control times t_k = k·0.2 s, k = 0..65
(66 poses: the state after each of the 65 steps has a reference).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.tasks.scooping import kinematics
from trmbrl.tasks.scooping.model import CONTAINER_YAW

DT = 0.2
NUM_STEPS = 65
_DEG = math.pi / 180.0

# (time s, value) keyframes per coordinate; between two keyframes the coordinate follows
# a minimum-jerk segment. The dip stops the nose ~1 cm above the container floor (the
# bowl floor is then 2.5 cm up, inside the pile); the drag levels it to -10° at 1.8 cm.
# The phases overlap: the spoon levels while it starts to rise, the base starts turning
# as the lift ends, and the pour tilt starts during the turn (it passes the particles'
# 27° sliding angle, friction 0.5, after the turn has ended).
KEYFRAMES = {
    "yaw": (
        (0.0, CONTAINER_YAW[0]),
        (5.2, CONTAINER_YAW[0]),
        (8.6, CONTAINER_YAW[1]),
        (10.6, CONTAINER_YAW[1]),
        (13.0, 0.5 * CONTAINER_YAW[1]),
    ),
    "radius": ((0.0, 0.27), (1.2, 0.27), (3.0, 0.33), (3.4, 0.33), (5.2, 0.30), (10.6, 0.29), (13.0, 0.26)),
    "height": ((0.0, 0.10), (1.4, 0.025), (3.0, 0.018), (5.6, 0.12), (10.6, 0.12), (13.0, 0.16)),
    "pitch": (
        (0.0, -25 * _DEG),
        (1.2, -25 * _DEG),
        (3.0, -10 * _DEG),
        (5.0, 15 * _DEG),
        (7.0, 15 * _DEG),
        (10.6, -50 * _DEG),
        (13.0, 0.0),
    ),
}

# Labels only (for plots and reports); the motion is defined by KEYFRAMES.
PHASES = (
    ("dip", 0.0, 1.4),
    ("drag", 1.4, 3.0),
    ("level", 3.0, 4.0),
    ("lift", 4.0, 5.2),
    ("transport", 5.2, 8.6),
    ("pour", 8.6, 10.6),
    ("return", 10.6, 13.0),
)


def _min_jerk(time, keyframes) -> np.ndarray:
    """Piecewise minimum-jerk interpolation of ``keyframes`` at ``time`` (...,) s."""
    t = np.asarray(time, dtype=np.float64)
    times = np.array([k[0] for k in keyframes])
    values = np.array([k[1] for k in keyframes])
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    tau = np.clip((t - times[i]) / (times[i + 1] - times[i]), 0.0, 1.0)
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    return values[i] + (values[i + 1] - values[i]) * s


def cylindrical(time) -> dict[str, np.ndarray]:
    """ψ (rad), r (m), z (m) and φ (rad) of the reference at ``time`` (...,) s."""
    return {name: _min_jerk(time, frames) for name, frames in KEYFRAMES.items()}


@dataclasses.dataclass(frozen=True)
class ScoopReference:
    """The reference sampled at t_k = k·dt, k = 0..num_steps.

    Attributes:
        positions: bowl-floor centre p*_k (num_steps + 1, 3), m.
        rotations: spoon orientation R*_k (num_steps + 1, 3, 3), columns = spoon axes.
        joints: the joint angles q*_k (num_steps + 1, 4), rad, that realise them (IK).
        dt: control period, s.
    """

    positions: np.ndarray
    rotations: np.ndarray
    joints: np.ndarray
    dt: float = DT

    @property
    def num_steps(self) -> int:
        return len(self.positions) - 1

    def phase_at(self, k: int) -> str:
        """Name of the phase that the reference is in at step ``k``."""
        t = k * self.dt
        for name, start, end in PHASES:
            if start <= t < end:
                return name
        return PHASES[-1][0]


@functools.lru_cache(maxsize=4)
def scoop_reference(dt: float = DT, num_steps: int = NUM_STEPS) -> ScoopReference:
    """The reference sampled every ``dt`` s for ``num_steps`` steps (cached, read-only).

    Raises:
        ConfigError: the samples run past the 13 s demonstration.
    """
    end = KEYFRAMES["pitch"][-1][0]
    if num_steps * dt > end + 1e-9:
        raise ConfigError(f"num_steps * dt = {num_steps * dt} s is longer than the {end} s reference")
    c = cylindrical(np.arange(num_steps + 1) * dt)
    joints = np.stack(
        [
            kinematics.inverse((r * math.cos(psi), r * math.sin(psi), z), phi)
            for psi, r, z, phi in zip(c["yaw"], c["radius"], c["height"], c["pitch"])
        ]
    )
    positions, rotations = kinematics.forward(joints)
    for a in (positions, rotations, joints):
        a.flags.writeable = False
    return ScoopReference(positions, rotations, joints, dt)
