"""Reacher-v5 task: forward kinematics against MuJoCo, the expected-distance loss against
Monte Carlo, state, metrics, the refit schedule, and a short smoke run of the experiment."""

import gymnasium as gym
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from trmbrl.errors import ShapeError
from trmbrl.lab.recorder import Recorder
from trmbrl.learning import LoopConfig
from trmbrl.tasks.gymnasium.reacher import metrics, refit
from trmbrl.tasks.gymnasium.reacher.experiments import ReacherConfig, mujoco_model, run
from trmbrl.tasks.gymnasium.reacher.objective import ArmGeometry, FingertipDistance
from trmbrl.tasks.gymnasium.reacher.state import ReacherState
from trmbrl.tasks.gymnasium.reacher.task import geometry, make_reacher


@pytest.fixture(scope="module")
def env():
    e = gym.make("Reacher-v5")
    yield e
    e.close()


def test_state_reads_the_arm_and_the_target(env):
    obs, _ = env.reset(seed=4)
    for _ in range(6):
        obs, *_ = env.step(np.array([0.7, -0.4]))
    q, qd = env.unwrapped.data.qpos[:2], env.unwrapped.data.qvel[:2]
    x = ReacherState()(obs)
    np.testing.assert_allclose(x, np.r_[np.sin(q), np.cos(q), qd], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(ReacherState.angles(x), (q + np.pi) % (2 * np.pi) - np.pi, atol=1e-9)
    np.testing.assert_allclose(ReacherState.target(obs), env.unwrapped.get_body_com("target")[:2])
    with pytest.raises(ShapeError, match="shape"):
        ReacherState()(np.zeros(11))


def test_forward_kinematics_matches_mujoco_fingertip(env):
    model, data = env.unwrapped.model, env.unwrapped.data
    geom = ArmGeometry.from_model(model)
    rng = np.random.default_rng(0)
    for _ in range(20):
        data.qpos[:] = np.r_[rng.uniform(-np.pi, np.pi), rng.uniform(-3, 3), rng.uniform(-0.2, 0.2, 2)]
        mujoco.mj_forward(model, data)
        q = data.qpos[:2]
        x = np.r_[np.sin(q), np.cos(q), 0.0, 0.0]
        np.testing.assert_allclose(geom.fingertip(x), data.xpos[model.body("fingertip").id][:2], atol=1e-12)
        target = data.qpos[2:4] + geom.target_offset
        np.testing.assert_allclose(target, data.xpos[model.body("target").id][:2], atol=1e-12)


def test_expected_distance_matches_monte_carlo():
    geom = geometry()
    loss = FingertipDistance.create(geom, control_weight=0.01).at([0.05, -0.12])
    q = np.array([0.4, -1.1])
    mean = np.r_[np.sin(q), np.cos(q), 2.0, -1.0]
    var = np.array([0.02, 0.05, 0.01, 0.03, 0.5, 0.5])
    rng = np.random.default_rng(1)
    x = mean + np.sqrt(var) * rng.standard_normal((1_000_000, 6))
    d2 = np.sum((geom.fingertip(x) - [0.05, -0.12]) ** 2, axis=1)
    u = np.array([0.5, -0.3])
    value = float(loss(jnp.asarray(np.r_[mean, var]), jnp.asarray(u), 0.0))
    np.testing.assert_allclose(value, d2.mean() + 0.01 * (u @ u), rtol=2e-3)
    # zero variance: the squared distance of the mean pose, which variance only raises
    exact = np.sum((geom.fingertip(mean) - [0.05, -0.12]) ** 2)
    at_mean = float(loss(jnp.asarray(np.r_[mean, np.zeros(6)]), jnp.zeros(2), 0.0))
    np.testing.assert_allclose(at_mean, exact, rtol=1e-5)
    assert value - 0.01 * (u @ u) > at_mean
    with pytest.raises(ShapeError, match="target"):
        loss.at([1.0, 2.0, 3.0])


def test_the_phase_loss_reads_each_observation_target():
    task = make_reacher(horizon=2, iterations=1)
    phase = task.phases["main"]
    obs = np.zeros(10)
    obs[4:6] = [0.13, -0.07]
    np.testing.assert_allclose(phase.loss_for(obs, {}).target, [0.13, -0.07], rtol=1e-6)


def test_success_is_the_last_distance_and_the_rate_counts_late_model_episodes():
    assert metrics.reached([0.2, 0.05, 0.009])
    assert not metrics.reached([0.001, 0.011])
    assert not metrics.reached([])
    success = [False, True, False, True, True]
    before = [0, 50, 950, 1000, 1050]
    rate, n = metrics.rate_after(success, before, [True, False, False, False, False])
    assert (rate, n) == (1.0, 2)
    rate, n = metrics.rate_after(success, before, [True] * 5)
    assert np.isnan(rate) and n == 0


class _Model:
    def __init__(self, n, added=0):
        self.n, self.added = n, added

    def update(self, X, Y):
        return _Model(self.n, self.added + len(X))


def test_doubling_fit_searches_when_the_data_doubled_and_updates_between(monkeypatch):
    searches = []

    def fake_default_fit(config):
        def search(X, Y, key):
            searches.append(len(X))
            return _Model(len(X))

        return search

    monkeypatch.setattr(refit, "default_fit", fake_default_fit)
    fit = refit.doubling_fit(LoopConfig())
    models = [fit(np.zeros((n, 3)), np.zeros((n, 2)), None) for n in (50, 100, 150, 199, 200, 350)]
    assert searches == [50, 100, 200]
    assert [(m.n, m.added) for m in models] == [(50, 0), (100, 0), (100, 50), (100, 99), (200, 0), (200, 150)]


def test_experiment_smoke_run_records_interactions_distances_and_video_arrays(tmp_path):
    loop = LoopConfig(
        trials=2, max_steps=6, exploration_steps=5, online_every=3, num_frequencies=4, fit_restarts=1
    )
    cfg = ReacherConfig(loop=loop, horizon=3, iterations=2)
    rec = Recorder(tmp_path)
    out = run(cfg, 0, rec)
    trials = rec.trials
    assert [t["interactions"] for t in trials] == [5, 11]
    assert [t["interactions_before"] for t in trials] == [0, 5]
    assert trials[0]["exploration"] and not trials[1]["exploration"]
    assert out["episodes_after_1000"] == 0 and np.isnan(out["success_rate_after_1000"])
    arrays = np.load(tmp_path / "arrays" / "trial_001.npz")
    model = mujoco_model(cfg)
    assert arrays["qpos"].shape == (6, model.nq)
    np.testing.assert_allclose(arrays["qpos"][:, 2:], arrays["info.target"])
    assert np.all(np.abs(arrays["controls"]) <= 1.0)
    # the recorded distance is the env's: the fingertip (FK of the next state) to the target
    geom = ArmGeometry.from_model(model)
    tip = geom.fingertip(arrays["next_states"])
    np.testing.assert_allclose(
        np.linalg.norm(tip - arrays["info.target"], axis=1), arrays["info.distance"], atol=1e-6
    )
    assert trials[1]["final_distance"] == pytest.approx(float(arrays["info.distance"][-1]))
