"""Eq. 3.9 pose tracking and the sampled (demonstrated) reference, against hand computation."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.planning.losses import PoseTracking, SampledReference


def _pose(mean):
    return mean[:3], mean[3:5]  # position (3,), orientation (2,) read from the state


def test_pose_tracking_is_eq_3_9_with_both_terms():
    ref = SampledReference.create(
        [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]], [[0.0, 0.0], [0.4, -0.2]], dt=1.0, control_dt=0.5
    )
    loss = PoseTracking(_pose, ref, state_dim=5, k_p=2.0, k_o=0.5)
    mean = np.array([0.1, 0.9, 1.2, 0.3, 0.1])
    s = jnp.concatenate([jnp.asarray(mean), jnp.ones(5)])  # variances are not read
    p_ref, o_ref = np.array([0.5, 1.0, 1.5]), np.array([0.2, -0.1])  # t = 1 -> 0.5 s, halfway
    expect = 2.0 * np.sqrt(np.sum((p_ref - mean[:3]) ** 2) + 1e-8) + 0.5 * np.sqrt(
        np.sum((o_ref - mean[3:]) ** 2) + 1e-8
    )
    assert float(loss(s, jnp.zeros(1), 1.0)) == pytest.approx(expect, rel=1e-12)
    no_orientation = PoseTracking(_pose, ref, state_dim=5, k_p=2.0, k_o=0.0)
    assert float(no_orientation(s, jnp.zeros(1), 1.0)) == pytest.approx(
        2.0 * np.sqrt(np.sum((p_ref - mean[:3]) ** 2) + 1e-8), rel=1e-12
    )
    g = jax.grad(lambda s: loss(s, jnp.zeros(1), 1.0))(s)
    assert np.all(np.isfinite(g)) and np.all(g[5:] == 0) and np.any(g[:5] != 0)


def test_sampled_reference_interpolates_and_holds_the_end():
    t_demo = np.arange(6) * 0.2
    pos = np.column_stack([np.sin(t_demo), np.cos(t_demo)])
    ref = SampledReference.create(pos, dt=0.2, control_dt=0.05)
    for t in (0, 1, 3, 7, 20, 25, 100):  # time indices of the 50 ms controller
        time = min(t * 0.05, t_demo[-1])
        expect = [np.interp(time, t_demo, pos[:, 0]), np.interp(time, t_demo, pos[:, 1])]
        p, o = ref(t)
        np.testing.assert_allclose(p, expect, atol=1e-12)
        assert o is None
    with pytest.raises(ConfigError, match="orientations"):
        SampledReference.create(pos, np.zeros((3, 4)), dt=0.2, control_dt=0.05)
    with pytest.raises(ConfigError, match="k_p"):
        PoseTracking(_pose, ref, state_dim=5, k_p=-1.0)
