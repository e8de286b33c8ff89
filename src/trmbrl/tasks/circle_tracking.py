"""End-effector circle tracking on a horizontal arm (thesis §3.3.2, Eq. 3.9-3.10).

The reference is a circle of 0.1 m diameter traversed with a 5 s period; the immediate loss
is Eq. 3.9's position term k_p ‖p*_t - p^ee_t‖₂, with p^ee from forward kinematics of the
joint angles recovered from the predicted mean by Eq. 3.10. The horizontal arm's tool hangs
vertically, so its orientation cannot deviate and Eq. 3.9's orientation term is identically
zero here; it is therefore omitted (k_o has no effect on this task).

The same pieces serve the toy task (``trmbrl/ToyArm-v0``) and the mixing task (the same arm
plus a bowl beneath the circle).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.states.arm import ArmState

# Smooths ‖e‖₂ at e = 0 so its gradient exists; 0.1 mm is far below the 2 cm target.
_EPS_M = 1e-4


@dataclasses.dataclass(frozen=True)
class PlanarArm:
    """Forward kinematics of a planar serial arm rotating about vertical axes.

    Attributes:
        link_lengths: (0.35, 0.30) m by default: 0.65 m in total (thesis §3.3.3).
        base: xy of the first joint, m.
    """

    link_lengths: tuple[float, ...] = (0.35, 0.30)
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


@dataclasses.dataclass(frozen=True)
class Circle:
    """Reference p*(time) on a circle, counter-clockwise.

    Attributes:
        center: xy in m.
        diameter: 0.1 m (thesis §3.3.2).
        period: 5 s.
        phase: angle on the circle at time 0, rad.
    """

    center: tuple[float, float] = (0.40, 0.20)
    diameter: float = 0.1
    period: float = 5.0
    phase: float = 0.0

    def __post_init__(self):
        if not (self.diameter > 0 and self.period > 0):
            raise ConfigError(f"diameter and period must be > 0, got {self.diameter}, {self.period}")

    def position(self, time):
        """Reference xy (..., 2) in m at ``time`` (...,) in s (JAX; jit/grad-able)."""
        return self._position(jnp, time)

    def position_np(self, time) -> np.ndarray:
        """:meth:`position` in NumPy, for env code that must not queue work on XLA's stream."""
        return self._position(np, time)

    def _position(self, xp, time):
        a = self.phase + 2.0 * xp.pi * xp.asarray(time) / self.period
        r = 0.5 * self.diameter
        return xp.stack([self.center[0] + r * xp.cos(a), self.center[1] + r * xp.sin(a)], axis=-1)


@dataclasses.dataclass(frozen=True)
class CircleTracking:
    """Eq. 3.9 stage loss ℓ(s, u, t) = k_p ‖p*(t·dt) - FK(Θ̂(μ))‖₂ for the pMPC.

    Attributes:
        arm: forward kinematics.
        circle: the reference.
        state: the Eq. 3.8 state layout of the model.
        dt: control period in s; the loss at time index t compares with p*(t·dt).
        k_p: position weight (1.0 in the thesis).
    """

    arm: PlanarArm = PlanarArm()
    circle: Circle = Circle()
    state: ArmState = ArmState(2)
    dt: float = 0.1
    k_p: float = 1.0

    def __post_init__(self):
        if self.state.num_joints != len(self.arm.link_lengths):
            raise ConfigError(f"state has {self.state.num_joints} joints but the arm has "
                              f"{len(self.arm.link_lengths)} links")
        if not (self.dt > 0 and self.k_p >= 0):
            raise ConfigError(f"need dt > 0 and k_p >= 0, got dt={self.dt}, k_p={self.k_p}")

    def end_effector(self, mean):
        """End-effector xy (..., 2) in m from a state mean (..., D) via Eq. 3.10 and FK."""
        return self.arm.forward(self.state.joint_angles(mean))

    def reference(self, t):
        """p* (..., 2) in m at time index t (...,)."""
        return self.circle.position(jnp.asarray(t) * self.dt)

    def tracking_error(self, mean, t):
        """‖p*(t·dt) - p^ee‖₂ in m, for a state mean (..., D) at time index t (...,)."""
        e = self.reference(t) - self.end_effector(mean)
        return jnp.linalg.norm(e, axis=-1)

    def __call__(self, s: jax.Array, u: jax.Array, t: jax.Array) -> jax.Array:
        del u  # Eq. 3.9 has no control regularisation (§3.3.2)
        e = self.reference(t) - self.end_effector(s[: self.state.dim])
        return self.k_p * jnp.sqrt(e @ e + _EPS_M**2)

    def reference_np(self, t) -> np.ndarray:
        """:meth:`reference` in NumPy (for envs and real-time code)."""
        return self.circle.position_np(np.asarray(t, dtype=np.float64) * self.dt)

    def initial_joint_angles(self, elbow: float = 1.0) -> np.ndarray:
        """Joint angles (k,) that put the end effector on p*(0)."""
        return self.arm.inverse(self.reference_np(0.0), elbow)
