"""The scoop-and-pour reference: feasible for the Eq. 3.8 command, smooth, and going where a
scoop must go (into the source pile, over to the target, tilted to pour)."""

import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.tasks.scooping import kinematics
from trmbrl.tasks.scooping.model import (
    FLOOR_Z,
    SOURCE_CENTER,
    TARGET_CENTER,
    WALL_HEIGHT,
    ScoopingConfig,
    in_container,
)
from trmbrl.tasks.scooping.reference import NUM_STEPS, scoop_reference


@pytest.fixture(scope="module")
def ref():
    return scoop_reference()


def test_sampled_at_65_steps_of_02_s(ref):
    assert ref.num_steps == NUM_STEPS == 65 and ref.dt == 0.2
    assert ref.positions.shape == (66, 3) and ref.rotations.shape == (66, 3, 3)


def test_every_joint_acceleration_is_within_the_command_bound(ref):
    # the env starts at rest, so the first command is v*_1 - 0
    v = np.vstack([np.zeros(4), np.diff(ref.joints, axis=0) / ref.dt])
    dv = np.abs(np.diff(v, axis=0))
    assert dv.max() <= 0.2, f"largest velocity change per step {dv.max():.3f} rad/s"


def test_positions_and_orientations_agree_with_forward_kinematics(ref):
    p, rot = kinematics.forward(ref.joints)
    np.testing.assert_allclose(p, ref.positions, atol=1e-12)
    np.testing.assert_allclose(
        rot @ np.swapaxes(rot, 1, 2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-12
    )


def test_scoops_in_the_source_and_pours_over_the_target(ref):
    cfg = ScoopingConfig()
    t = np.arange(ref.num_steps + 1) * ref.dt
    dig = (t >= 1.4) & (t <= 3.0)
    assert in_container(ref.positions[dig], SOURCE_CENTER, cfg, tolerance=-0.03).all()
    assert (ref.positions[dig, 2] < FLOOR_Z + 0.025).all()  # bowl floor inside the pile
    pitch = kinematics.spoon_pitch(ref.joints)
    pouring = pitch < np.radians(-30)  # beyond the particles' sliding angle, nose down
    assert pouring.sum() >= 5
    near_target = np.hypot(*(ref.positions[pouring, :2] - TARGET_CENTER).T)
    assert near_target.max() < 0.5 * cfg.container_diameter
    carrying = (t > 5.6) & (t < 8.6)
    assert (ref.positions[carrying, 2] > FLOOR_Z + WALL_HEIGHT + 0.03).all()  # over the walls


def test_longer_than_the_demonstration_is_rejected():
    with pytest.raises(ConfigError, match="longer"):
        scoop_reference(0.2, 70)
