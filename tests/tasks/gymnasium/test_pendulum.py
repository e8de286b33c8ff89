"""Pendulum-v1 task: state, objective and metrics against independent computations, and a
short end-to-end smoke run of the experiment on the unmodified Gymnasium env."""

import gymnasium as gym
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from trmbrl.errors import ShapeError
from trmbrl.lab.recorder import Recorder
from trmbrl.learning import LoopConfig
from trmbrl.tasks.gymnasium import interactions
from trmbrl.tasks.gymnasium.pendulum import metrics
from trmbrl.tasks.gymnasium.pendulum.experiments import PendulumConfig, mujoco_model, run
from trmbrl.tasks.gymnasium.pendulum.objective import upright_loss
from trmbrl.tasks.gymnasium.pendulum.state import PendulumState


def test_state_reads_the_env_angle():
    env = gym.make("Pendulum-v1")
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(np.array([1.5]))
    theta, theta_dot = env.unwrapped.state
    x = PendulumState()(obs)
    np.testing.assert_allclose(x, [np.sin(theta), np.cos(theta), theta_dot], rtol=1e-6)
    wrapped = (theta + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(PendulumState.angle(x), wrapped, atol=1e-6)
    with pytest.raises(ShapeError, match="shape"):
        PendulumState()(np.zeros(4))


def test_objective_is_the_expected_tip_distance_by_monte_carlo():
    loss = upright_loss(velocity_weight=0.1, torque_weight=0.001)
    mean, var = np.array([0.3, 0.8, -1.2]), np.array([0.02, 0.01, 0.5])
    u = np.array([1.5])
    rng = np.random.default_rng(0)
    x = mean + np.sqrt(var) * rng.standard_normal((400_000, 3))
    mc = np.mean(x[:, 0] ** 2 + (x[:, 1] - 1) ** 2 + 0.1 * x[:, 2] ** 2) + 0.001 * 1.5**2
    value = float(loss(jnp.asarray(np.concatenate([mean, var])), jnp.asarray(u), 0.0))
    np.testing.assert_allclose(value, mc, rtol=3e-3)
    upright = float(loss(jnp.asarray([0.0, 1.0, 0.0, 0, 0, 0]), jnp.zeros(1), 0.0))
    assert upright == 0.0


def test_success_needs_the_last_50_steps_upright_and_counts_when_it_settled():
    theta = np.concatenate([np.full(60, 3.0), np.full(10, 0.1), [0.3], np.full(129, 0.05)])
    assert metrics.upright(theta)
    assert metrics.settle_step(theta) == 72  # out of the band at interaction 71, in from 72
    assert not metrics.upright(theta[:40])  # shorter than the window
    late = theta.copy()
    late[-50] = 0.25
    assert not metrics.upright(late)
    assert np.isnan(metrics.settle_step(np.r_[theta, 0.5]))
    assert metrics.settle_step(np.full(60, 0.01)) == 1


def test_interactions_are_counted_from_scratch():
    np.testing.assert_array_equal(interactions.before_each([30, 200, 200]), [0, 30, 230])
    np.testing.assert_array_equal(interactions.before_each([10, 40], repeat=5), [0, 50])
    assert interactions.first_success([False, False, True], [0, 30, 230], [np.nan, np.nan, 61]) == (2, 291.0)
    k, at = interactions.first_success([False], [0], [np.nan])
    assert k is None and np.isnan(at)


def _rod_centre(model, data):
    return data.geom_xpos[model.geom("rod").id]  # the middle of the 1 m rod


def test_rendering_model_is_upright_at_theta_zero():
    model = mujoco_model(PendulumConfig())
    data = mujoco.MjData(model)
    for theta, z in ((0.0, 0.5), (np.pi, -0.5), (np.pi / 2, 0.0)):
        data.qpos[0] = theta
        mujoco.mj_forward(model, data)
        assert _rod_centre(model, data)[2] == pytest.approx(z, abs=1e-9)


def test_experiment_smoke_run_records_interactions_and_video_arrays(tmp_path):
    loop = LoopConfig(
        trials=2, max_steps=8, exploration_steps=5, online_every=4, num_frequencies=4, fit_restarts=1
    )
    cfg = PendulumConfig(loop=loop, horizon=3, iterations=2, stop_on_success=False)
    rec = Recorder(tmp_path)
    out = run(cfg, 0, rec)
    trials = rec.trials
    assert [t["interactions"] for t in trials] == [5, 13]
    assert [t["interactions_before"] for t in trials] == [0, 5]
    assert trials[0]["exploration"] and not trials[1]["exploration"]
    assert not out["solved"] and out["interactions"] == 13  # 8 steps cannot show 50 upright
    arrays = np.load(tmp_path / "arrays" / "trial_001.npz")
    assert arrays["qpos"].shape == (8, mujoco_model(cfg).nq)
    np.testing.assert_allclose(arrays["qpos"][:, 0], PendulumState.angle(arrays["states"]))
    assert np.all(np.abs(arrays["controls"]) <= 2.0)
