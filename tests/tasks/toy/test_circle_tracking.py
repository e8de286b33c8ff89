"""Forward kinematics, the reference circle and the Eq. 3.9 loss, against hand computation."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.states.arm import ArmState
from trmbrl.tasks.toy.arm import PlanarArm
from trmbrl.tasks.toy.objective import Circle, CircleTracking


def test_forward_kinematics_by_hand():
    arm = PlanarArm()
    np.testing.assert_allclose(arm.forward(jnp.array([0.0, 0.0])), [0.65, 0.0], atol=1e-15)
    np.testing.assert_allclose(arm.forward(jnp.array([np.pi / 2, -np.pi / 2])), [0.30, 0.35], atol=1e-15)
    q = np.array([0.4, 1.1])
    expect = [0.35 * np.cos(0.4) + 0.30 * np.cos(1.5), 0.35 * np.sin(0.4) + 0.30 * np.sin(1.5)]
    np.testing.assert_allclose(arm.forward(jnp.asarray(q)), expect, rtol=1e-14)


def test_inverse_kinematics_round_trip_and_reach():
    arm = PlanarArm()
    for p in ([0.4, 0.2], [0.1, -0.5], [-0.3, 0.3]):
        for elbow in (1.0, -1.0):
            np.testing.assert_allclose(arm.forward(jnp.asarray(arm.inverse(p, elbow))), p, atol=1e-12)
    with pytest.raises(ConfigError, match="out of reach"):
        arm.inverse([0.7, 0.0])


def test_circle_has_the_thesis_diameter_and_period():
    c = Circle()
    ts = jnp.linspace(0.0, 5.0, 51)
    p = c.position(ts)
    np.testing.assert_allclose(np.linalg.norm(p - np.array(c.center)[None, :], axis=1), 0.05)
    np.testing.assert_allclose(p[0], p[-1], atol=1e-12)  # one lap in 5 s
    np.testing.assert_allclose(c.position(1.25), [c.center[0], c.center[1] + 0.05], atol=1e-12)
    np.testing.assert_allclose(c.position_np(np.asarray(ts)), p, atol=1e-14)


def test_loss_is_the_end_effector_distance():
    task = CircleTracking()
    st = ArmState(2)
    q = task.initial_joint_angles()
    x = jnp.asarray(st(np.concatenate([q, [0.0, 0.0]])))
    s = jnp.concatenate([x, jnp.zeros(6)])
    assert float(task(s, jnp.zeros(2), 0.0)) < 2e-4  # on the reference (≈ the 0.1 mm smoothing)
    q2 = q + np.array([0.05, 0.0])
    x2 = jnp.asarray(st(np.concatenate([q2, [0.0, 0.0]])))
    err = np.linalg.norm(np.asarray(PlanarArm().forward(jnp.asarray(q2))) - np.asarray(task.reference(0)))
    np.testing.assert_allclose(
        task(jnp.concatenate([x2, jnp.zeros(6)]), jnp.zeros(2), 0.0), np.sqrt(err**2 + 1e-8), rtol=1e-12
    )
    np.testing.assert_allclose(task.tracking_error(x2, 0.0), err, rtol=1e-12)
    g = jax.grad(lambda s: task(s, jnp.zeros(2), 3.0))(s)
    assert np.all(np.isfinite(g)) and np.any(g != 0)


def test_state_and_arm_must_agree():
    with pytest.raises(ConfigError, match="joints"):
        CircleTracking(state=ArmState(3))
