"""The objective of Reacher: the expected squared fingertip-target distance (§5.2 step 4).

Forward kinematics of the planar two-link arm from x = [s₁, s₂, c₁, c₂, q̇] (s = sin q,
c = cos q): with A = l₁ + l₂c₂ and B = l₂s₂, the fingertip relative to the base is
p = (c₁A - s₁B, s₁A + c₁B), since cos(q₁+q₂) = c₁c₂ - s₁s₂ and sin(q₁+q₂) = s₁c₂ + c₁s₂.
l₁ (shoulder to elbow), l₂ (elbow to fingertip) and the base are read from the env's
MuJoCo model (:meth:`ArmGeometry.from_model`).

Under the planner's belief x ~ N(μ, diag Σ) (Eq. 3.2) p is multilinear in independent
Gaussians, so E‖p - τ‖² (τ = target - base) has the exact closed form

    E‖p - τ‖² = (E[c₁²] + E[s₁²]) (E[A²] + E[B²]) - 2τ_x (μ_c₁E[A] - μ_s₁E[B])
                - 2τ_y (μ_s₁E[A] + μ_c₁E[B]) + ‖τ‖²,

E[A] = l₁ + l₂μ_c₂, E[B] = l₂μ_s₂, E[A²] = l₁² + 2l₁l₂μ_c₂ + l₂²E[c₂²], E[B²] = l₂²E[s₂²],
E[y²] = μ_y² + Σ_y (the joint-1 cross terms cancel). Variance raises the cost, so uncertain
predictions cost more. ℓ = E‖p - τ‖² + w_u‖u‖² with a small w_u. The target is an array leaf
of the loss: ``loss.at(target)`` gives the episode's loss without recompiling the planner.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError, ShapeError


@dataclasses.dataclass(frozen=True)
class ArmGeometry:
    """Base position (x, y) and link lengths l₁, l₂ [m] of the Reacher arm."""

    base: np.ndarray
    l1: float
    l2: float
    target_offset: np.ndarray
    """World position of the target minus the target joints' qpos (0 in Reacher-v5)."""

    @classmethod
    def from_model(cls, model) -> ArmGeometry:
        """Read the geometry from Reacher's ``mujoco.MjModel`` (bodies body0, body1, fingertip)."""
        body1, tip = model.body("body1").pos, model.body("fingertip").pos
        if abs(body1[1]) > 1e-12 or abs(tip[1]) > 1e-12:
            raise ConfigError(f"expected links along the body x axes, got {body1}, {tip}")
        target = model.body("target")
        qpos0 = model.qpos0[model.jnt_qposadr[target.jntadr[0]] :][:2]
        return cls(
            base=np.asarray(model.body("body0").pos[:2], float),
            l1=float(body1[0]),
            l2=float(tip[0]),
            target_offset=np.asarray(target.pos[:2] - qpos0, float),
        )

    def fingertip(self, x) -> np.ndarray:
        """Fingertip (x, y) [m] of states x (..., 6) (the mean only; NumPy)."""
        x = np.asarray(x, dtype=np.float64)
        s1, s2, c1, c2 = (x[..., i] for i in range(4))
        a, b = self.l1 + self.l2 * c2, self.l2 * s2
        return self.base + np.stack([c1 * a - s1 * b, s1 * a + c1 * b], axis=-1)


@dataclasses.dataclass(frozen=True)
class FingertipDistance:
    """ℓ(s, u, t) = E‖fingertip - target‖² + w_u‖u‖² under x ~ N(μ, diag Σ) (module doc).

    Attributes:
        target: the target (x, y) in the world frame [m], (2,) (a traced leaf).
        base: the arm's base (x, y) [m], (2,).
        lengths: (l₁, l₂) [m], (2,).
        control_weight: w_u [m² per unit torque²].
    """

    target: jax.Array
    base: jax.Array
    lengths: jax.Array
    control_weight: float

    @classmethod
    def create(cls, geometry: ArmGeometry, control_weight: float, target=(0.0, 0.0)) -> FingertipDistance:
        if not control_weight >= 0:
            raise ConfigError(f"control_weight must be >= 0, got {control_weight}")
        f = jnp.result_type(float)
        lengths = jnp.asarray([geometry.l1, geometry.l2], dtype=f)
        return cls(jnp.zeros(2, f), jnp.asarray(geometry.base, f), lengths, float(control_weight)).at(target)

    def at(self, target) -> FingertipDistance:
        """The same loss for another target (x, y) [m] (same shapes: no recompilation)."""
        t = np.asarray(target, dtype=np.float64)
        if t.shape != (2,):
            raise ShapeError(f"the target must be (x, y), got shape {t.shape}")
        return dataclasses.replace(self, target=jnp.asarray(t, dtype=self.base.dtype))

    def __call__(self, s: jax.Array, u: jax.Array, t: jax.Array) -> jax.Array:
        del t
        mu, var = s[:6], s[6:12]
        m2 = mu**2 + var  # E[y²] per entry
        l1, l2 = self.lengths[0], self.lengths[1]
        ms1, ms2, mc1, mc2 = mu[0], mu[1], mu[2], mu[3]
        ea, eb = l1 + l2 * mc2, l2 * ms2
        ea2 = l1**2 + 2 * l1 * l2 * mc2 + l2**2 * m2[3]
        eb2 = l2**2 * m2[1]
        tx, ty = self.target[0] - self.base[0], self.target[1] - self.base[1]
        dist2 = (
            (m2[2] + m2[0]) * (ea2 + eb2)
            - 2 * tx * (mc1 * ea - ms1 * eb)
            - 2 * ty * (ms1 * ea + mc1 * eb)
            + tx**2
            + ty**2
        )
        return dist2 + self.control_weight * (u @ u)


FingertipDistance = jax.tree_util.register_dataclass(
    FingertipDistance, data_fields=["target", "base", "lengths"], meta_fields=["control_weight"]
)
