"""Eq. 3.8 state of the arm and the Eq. 3.10 joint-angle recovery."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ShapeError
from trmbrl.states.arm import ArmState
from trmbrl.states.base import StateReformulation, index_of


def test_layout_and_values():
    st = ArmState(2)
    assert isinstance(st, StateReformulation)
    assert st.names == ("sin_q0", "sin_q1", "cos_q0", "cos_q1", "dq0", "dq1")
    assert st.position_indices == (0, 1, 2, 3) and st.velocity_indices == (4, 5)
    assert index_of(st, "dq1") == (5,)
    x = st(np.array([0.3, -2.0, 0.5, -0.1]))
    np.testing.assert_allclose(x, [np.sin(0.3), np.sin(-2.0), np.cos(0.3), np.cos(-2.0), 0.5, -0.1])


def test_joint_angles_recover_theta_across_the_wrap():
    st = ArmState(3)
    q = np.array([3.1, -3.1, 0.7])
    x = st(np.concatenate([q, np.zeros(3)]))
    np.testing.assert_allclose(st.joint_angles(jnp.asarray(x)), q, atol=1e-12)
    # non-unit means (a predicted mean shrinks under uncertainty) keep their angle
    np.testing.assert_allclose(
        st.joint_angles(jnp.asarray(np.concatenate([0.5 * x[:6], x[6:]]))), q, atol=1e-12
    )


def test_joint_angles_are_differentiable_and_batched():
    st = ArmState(2)
    xs = jnp.asarray(np.stack([st(np.array([0.1 * i, -0.2 * i, 0, 0])) for i in range(4)]))
    assert st.joint_angles(xs).shape == (4, 2)
    g = jax.grad(lambda x: st.joint_angles(x)[0])(xs[1])
    assert np.all(np.isfinite(g))


def test_bad_observation_shape():
    with pytest.raises(ShapeError, match=r"\(4,\)"):
        ArmState(2)(np.zeros(3))
