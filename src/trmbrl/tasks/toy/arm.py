"""The horizontal 2-DoF arm of the toy and mixing tasks: link lengths and kinematics.

Links of 0.35 m and 0.30 m (0.65 m in total, thesis §3.3.3) rotate about vertical axes;
both MJCF assets (``toy_arm.xml``, ``mixing.xml``) are built with :data:`LINK_LENGTHS`,
and every forward/inverse kinematics of the arm is :class:`PlanarArm`'s.
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError

#: Link lengths of the arm [m] (thesis §3.3.3); the MJCF assets use the same numbers.
LINK_LENGTHS = (0.35, 0.30)


@dataclasses.dataclass(frozen=True)
class PlanarArm:
    """Forward kinematics of a planar serial arm rotating about vertical axes.

    Attributes:
        link_lengths: (0.35, 0.30) m by default: 0.65 m in total (thesis §3.3.3).
        base: xy of the first joint, m.
    """

    link_lengths: tuple[float, ...] = LINK_LENGTHS
    base: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        if len(self.link_lengths) < 1 or any(not l > 0 for l in self.link_lengths):
            raise ConfigError(f"link_lengths must be positive, got {self.link_lengths!r}")

    def forward(self, q):
        """End-effector xy (..., 2) in m from joint angles q (..., k) in rad."""
        phi = jnp.cumsum(q, axis=-1)
        lengths = jnp.asarray(self.link_lengths)
        x = self.base[0] + jnp.cos(phi) @ lengths
        y = self.base[1] + jnp.sin(phi) @ lengths
        return jnp.stack([x, y], axis=-1)

    def point(self, q) -> tuple[float, float]:
        """End-effector xy in m for one joint configuration q (k,) (plain floats, no JAX)."""
        phi, x, y = 0.0, 0.0, 0.0
        for i, (angle, length) in enumerate(zip(q, self.link_lengths)):
            phi = float(angle) if i == 0 else phi + float(angle)
            x, y = (
                (length * math.cos(phi), length * math.sin(phi))
                if i == 0
                else (x + length * math.cos(phi), y + length * math.sin(phi))
            )
        return (self.base[0] + x, self.base[1] + y)

    def inverse(self, p, elbow: float = 1.0) -> np.ndarray:
        """Joint angles (2,) reaching xy ``p`` with a 2-link arm; ``elbow`` = ±1 picks the branch."""
        if len(self.link_lengths) != 2:
            raise ConfigError("closed-form inverse kinematics needs exactly two links")
        l1, l2 = self.link_lengths
        x, y = float(p[0]) - self.base[0], float(p[1]) - self.base[1]
        c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        if not -1.0 <= c2 <= 1.0:
            raise ConfigError(f"point {tuple(p)} is out of reach of links {self.link_lengths}")
        q2 = elbow * np.arccos(c2)
        q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
        return np.array([q1, q2])
