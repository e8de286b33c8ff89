"""The toy MuJoCo arm: registration, acceleration-command semantics, geometry, trial length."""

import gymnasium as gym
import numpy as np
import pytest

import trmbrl  # noqa: F401  (registers the ids)
from trmbrl.errors import ConfigError, TrmbrlError
from trmbrl.tasks.toy.arm import PlanarArm
from trmbrl.tasks.toy.env import ToyArmEnv


def test_registered_and_starts_on_the_reference():
    env = gym.make("trmbrl/ToyArm-v0")
    obs, info = env.reset(seed=0)
    # the default start puts the end effector on the default circle's start
    assert obs.shape == (4,) and np.linalg.norm(info["ee"] - [0.45, 0.20]) < 1e-9
    np.testing.assert_allclose(obs[2:], 0.0)


def test_acceleration_commands_integrate_the_velocity_and_the_arm_follows():
    env = ToyArmEnv()
    env.reset(seed=0)
    for _ in range(3):
        obs, *_, info = env.step(np.array([0.2, -0.1]))
    np.testing.assert_allclose(info["v_cmd"], [0.6, -0.3])
    np.testing.assert_allclose(obs[2:], [0.6, -0.3], rtol=0.03)  # the actuator tracks v_cmd
    obs, *_, info = env.step(np.array([5.0, 0.0]))  # clipped to the ±0.2 rad/s limit
    np.testing.assert_allclose(info["v_cmd"], [0.8, -0.3])


def test_mujoco_end_effector_matches_our_forward_kinematics():
    env = ToyArmEnv()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        obs, *_, info = env.step(rng.uniform(-0.2, 0.2, 2))
    np.testing.assert_allclose(info["ee"], PlanarArm().forward(obs[:2]), atol=1e-9)


def test_trial_truncates_after_100_steps():
    env = ToyArmEnv()
    env.reset(seed=0)
    for t in range(100):
        _, _, terminated, truncated, info = env.step(np.zeros(2))
        assert not terminated and truncated == (t == 99)
    assert info["t"] == 100


def test_bad_arguments():
    env = ToyArmEnv()
    env.reset(seed=0)
    with pytest.raises(TrmbrlError, match="action"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ConfigError, match="render_mode"):
        ToyArmEnv(render_mode="human")
