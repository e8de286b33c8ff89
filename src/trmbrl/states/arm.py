"""Periodic joint state of a k-DoF arm (thesis Eq. 3.8) and its joint-angle recovery (Eq. 3.10).

The model state is x = [sin Θ, cos Θ, Θ̇] (shape (3k,)): positions p = [sin Θ; cos Θ] make the
periodic joints continuous for the model, and velocities ṗ = Θ̇ are in rad/s. Joint angles are
recovered from the (possibly non-unit) predicted means by

    Θ̂ = Re[-i ln(μ_cos + i μ_sin)] = atan2(μ_sin, μ_cos).

The thesis prints Eq. 3.10 without the logarithm, which would give Θ̂ = μ_sin; the logarithm
(the complex argument) is what recovers the angle, and it is what we implement.
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError, ShapeError


@dataclasses.dataclass(frozen=True)
class ArmState:
    """Eq. 3.8 for a k-DoF arm whose observation is [Θ (k,), Θ̇ (k,)] in rad and rad/s.

    Attributes:
        num_joints: k.
        names: entry names, ``sin_q{i}``, ``cos_q{i}``, ``dq{i}``, in state order.
    """

    num_joints: int = 2
    names: tuple[str, ...] = dataclasses.field(init=False)

    def __post_init__(self):
        if not (isinstance(self.num_joints, int) and self.num_joints >= 1):
            raise ConfigError(f"num_joints must be an int >= 1, got {self.num_joints!r}")
        k = range(self.num_joints)
        names = tuple(f"sin_q{i}" for i in k) + tuple(f"cos_q{i}" for i in k) + tuple(f"dq{i}" for i in k)
        object.__setattr__(self, "names", names)

    @property
    def dim(self) -> int:
        """D = 3k."""
        return 3 * self.num_joints

    @property
    def position_indices(self) -> tuple[int, ...]:
        """Indices of p = [sin Θ, cos Θ] (their variances form Σ_p of Eq. 3.6-3.7)."""
        return tuple(range(2 * self.num_joints))

    @property
    def velocity_indices(self) -> tuple[int, ...]:
        """Indices of ṗ = Θ̇, one per joint (and per acceleration-control entry)."""
        return tuple(range(2 * self.num_joints, 3 * self.num_joints))

    def __call__(self, observation, info: dict | None = None) -> np.ndarray:
        """Observation [Θ, Θ̇] (2k,) -> x = [sin Θ, cos Θ, Θ̇] (3k,), float64."""
        del info
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape != (2 * self.num_joints,):
            raise ShapeError(
                f"observation must have shape ({2 * self.num_joints},) = [q, dq], got {obs.shape}"
            )
        q, dq = obs[: self.num_joints], obs[self.num_joints :]
        return np.concatenate([np.sin(q), np.cos(q), dq])

    def joint_angles(self, mean):
        """Eq. 3.10: Θ̂ = atan2(μ_sin, μ_cos) from a state mean (..., 3k) -> (..., k), rad."""
        k = self.num_joints
        return jnp.arctan2(mean[..., :k], mean[..., k : 2 * k])

    def joint_velocities(self, mean):
        """Θ̇ from a state mean (..., 3k) -> (..., k), rad/s."""
        return mean[..., 2 * self.num_joints : 3 * self.num_joints]
