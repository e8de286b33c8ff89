"""Scooping arm kinematics against MuJoCo's own forward kinematics of scene.xml, the
closed-form IK against FK, and the JAX path against the NumPy one."""

import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.tasks.scooping import kinematics
from trmbrl.tasks.scooping.model import ScoopingConfig, build_model


@pytest.fixture(scope="module")
def model():
    return build_model(ScoopingConfig(num_particles=0))


def test_forward_matches_mujoco_site_and_spoon_frame(model):
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    tool, spoon = model.site("tool").id, model.body("spoon").id
    for _ in range(20):
        q = rng.uniform(-2.0, 2.0, 4)
        data.qpos[:4] = q
        mujoco.mj_kinematics(model, data)
        p, rot = kinematics.forward(q)
        np.testing.assert_allclose(p, data.site_xpos[tool], atol=1e-12)
        np.testing.assert_allclose(rot, data.xmat[spoon].reshape(3, 3), atol=1e-12)


def test_inverse_reaches_the_pose_and_keeps_the_elbow_up():
    rng = np.random.default_rng(1)
    for _ in range(50):
        psi, r = rng.uniform(-np.pi, np.pi), rng.uniform(0.2, 0.36)
        p = np.array([r * np.cos(psi), r * np.sin(psi), rng.uniform(0.02, 0.16)])
        phi = rng.uniform(-1.0, 0.3)
        q = kinematics.inverse(p, phi)
        pp, _ = kinematics.forward(q)
        np.testing.assert_allclose(pp, p, atol=1e-10)
        assert kinematics.spoon_pitch(q) == pytest.approx(phi)
        assert q[2] < 0  # elbow up: the forearm bends down from the raised upper arm


def test_inverse_names_an_unreachable_point():
    with pytest.raises(ConfigError, match="out of reach"):
        kinematics.inverse((1.0, 0.0, 0.1), 0.0)
    with pytest.raises(ConfigError, match="yaw axis"):
        kinematics.inverse((0.0, 0.0, 0.1), 0.0)


def test_jax_and_numpy_agree():
    q = np.random.default_rng(2).uniform(-1, 1, (7, 4))
    p_np, r_np = kinematics.forward(q)
    p_j, r_j = kinematics.forward(jnp.asarray(q), jnp)
    np.testing.assert_allclose(np.asarray(p_j), p_np, atol=1e-12)
    np.testing.assert_allclose(np.asarray(r_j), r_np, atol=1e-12)
