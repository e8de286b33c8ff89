"""The toy and mixing tasks' objective: Eq. 3.9 tracking of a circle (thesis §3.3.2).

The reference is a circle of 0.1 m diameter traversed with a 5 s period; the immediate loss
is Eq. 3.9 (:class:`~trmbrl.planning.losses.PoseTracking`) with the end-effector position
from forward kinematics of the joint angles recovered by Eq. 3.10. The horizontal arm's
tool hangs vertically, so its orientation cannot deviate and Eq. 3.9's orientation term is
identically zero here (k_o = 0, no orientation reference).

The tracking error ‖p* - p^ee‖₂ is a task metric (:meth:`CircleTracking.step_metrics`),
computed in NumPy from the env's readings: the env itself knows no objective.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.planning.losses import PoseTracking
from trmbrl.states.arm import ArmState
from trmbrl.tasks.toy.arm import PlanarArm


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

    A :class:`~trmbrl.planning.losses.PoseTracking` whose reference is the circle and whose
    pose is the arm's forward kinematics (position only).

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
            raise ConfigError(
                f"state has {self.state.num_joints} joints but the arm has {len(self.arm.link_lengths)} links"
            )
        if not (self.dt > 0 and self.k_p >= 0):
            raise ConfigError(f"need dt > 0 and k_p >= 0, got dt={self.dt}, k_p={self.k_p}")
        loss = PoseTracking(
            pose=lambda mean: (self.end_effector(mean), None),
            reference=lambda t: (self.reference(t), None),
            state_dim=self.state.dim,
            k_p=self.k_p,
        )
        object.__setattr__(self, "loss", loss)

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
        return self.loss(s, u, t)

    def reference_np(self, t) -> np.ndarray:
        """:meth:`reference` in NumPy (for envs and real-time code)."""
        return self.circle.position_np(np.asarray(t, dtype=np.float64) * self.dt)

    def initial_joint_angles(self, elbow: float = 1.0) -> np.ndarray:
        """Joint angles (k,) that put the end effector on p*(0)."""
        return self.arm.inverse(self.reference_np(0.0), elbow)

    def step_metrics(self, info: dict) -> dict:
        """Per-step task metric from the env's readings: ``tracking_error`` ‖p*_t - p^ee_t‖₂ [m]
        (NumPy: it runs on the real-time tick)."""
        ref = self.reference_np(info["t"])
        return {"tracking_error": float(np.linalg.norm(ref - np.asarray(info["ee"]))), "reference": ref}
