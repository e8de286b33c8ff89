"""MountainCarContinuous-v0: the action repeat counts every env step, a short smoke run of
the task on the unmodified env, and the rendering-only scene puts the car on the env's hill."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, learn
from trmbrl.tasks.gymnasium.mountain_car import scene
from trmbrl.tasks.gymnasium.mountain_car.task import make_mountain_car
from trmbrl.tasks.gymnasium.repeat import ActionRepeat


def test_action_repeat_equals_stepping_the_env_by_hand():
    plain, wrapped = (
        gym.make("MountainCarContinuous-v0"),
        ActionRepeat(gym.make("MountainCarContinuous-v0"), 5),
    )
    o1, _ = plain.reset(seed=4)
    o2, info = wrapped.reset(seed=4)
    np.testing.assert_array_equal(o1, o2)
    assert info["interactions"] == 0
    total = 0.0
    for _ in range(5):
        o1, r, *_ = plain.step(np.array([0.7]))
        total += r
    o2, r2, term, trunc, info = wrapped.step(np.array([0.7]))
    np.testing.assert_array_equal(o1, o2)
    assert r2 == pytest.approx(total) and info["interactions"] == 5
    with pytest.raises(ConfigError, match="repeat"):
        ActionRepeat(plain, 0)


def test_action_repeat_stops_at_the_episode_end():
    env = ActionRepeat(gym.make("MountainCarContinuous-v0", max_episode_steps=7), 5)
    env.reset(seed=0)
    *_, info = env.step(np.array([0.0]))
    *_, trunc, info = env.step(np.array([0.0]))
    assert trunc and info["interactions"] == 2  # steps 6 and 7 of 7


def test_mountain_car_smoke_run():
    loop = LoopConfig(
        trials=2, max_steps=4, exploration_steps=3, online_every=2, num_frequencies=4, fit_restarts=1
    )
    task = make_mountain_car(horizon=3, iterations=2, population=8, loop=loop)
    res = learn(task, loop)
    assert [t.steps for t in res.trials] == [3, 4]
    assert np.all(res.trials[1].extras["interactions"] == 5)
    assert np.all(np.abs(res.trials[1].controls) <= 1.0)


def test_experiment_counts_interactions_with_the_repeat(tmp_path):
    from trmbrl.lab.recorder import Recorder
    from trmbrl.tasks.gymnasium.mountain_car.experiments import MountainCarConfig, run

    loop = LoopConfig(
        trials=2, max_steps=4, exploration_steps=3, online_every=2, num_frequencies=4, fit_restarts=1
    )
    cfg = MountainCarConfig(loop=loop, horizon=3, iterations=2, population=8)
    rec = Recorder(tmp_path)
    out = run(cfg, 0, rec)
    trials = rec.trials
    assert [t["interactions_before"] for t in trials] == [0, 15]  # 3 random steps × 5
    assert [t["interactions"] for t in trials] == [15, 35]
    assert not out["solved"] and not out["within_target"] and out["interactions"] == 35
    assert trials[1]["max_position"] < 0.45 and np.isnan(trials[1]["goal_at"])
    arrays = np.load(tmp_path / "arrays" / "trial_001.npz")
    visited = np.r_[arrays["states"][:, 0], arrays["next_states"][-1, 0]]  # 4 steps, 5 frames
    np.testing.assert_allclose(arrays["qpos"], scene.car_qpos(visited))
    assert arrays["qpos"].shape == (5, scene.mujoco_model().nq) and float(arrays["dt"]) == 5 / 30


def test_scene_hill_is_the_envs_and_the_car_stands_on_it():
    env = gym.make("MountainCarContinuous-v0").unwrapped
    xs = np.linspace(-1.2, 0.6, 13)
    np.testing.assert_allclose(scene.height(xs), env._height(xs), rtol=1e-12)
    h = 1e-6  # the slope is the height's derivative
    np.testing.assert_allclose(
        scene.slope(xs), (scene.height(xs + h) - scene.height(xs - h)) / (2 * h), atol=1e-6
    )
    model = scene.mujoco_model()
    data = mujoco.MjData(model)
    wheels = [model.geom(name).id for name in ("wheel_rear", "wheel_front")]
    for p in (-1.0, -0.5236, 0.0, 0.45):  # left slope, the valley's bottom, right slope, goal
        data.qpos[:] = scene.car_qpos([p])[0]
        mujoco.mj_forward(model, data)
        origin = data.xpos[model.body("car").id]  # the car's contact point, on the curve
        np.testing.assert_allclose(origin[[0, 2]], [p, scene.height(p)], atol=1e-12)
        for g in wheels:  # each wheel touches the hill along its normal, to within the sag
            x, _, z = data.geom_xpos[g]  # of the curve under a rigid car (|y''| ≤ 4.05 /m)
            normal = np.array([-scene.slope(x), 1.0]) / np.hypot(scene.slope(x), 1.0)
            foot = np.array([x, z]) - scene.WHEEL_RADIUS * normal
            assert foot[1] == pytest.approx(scene.height(foot[0]), abs=8e-3)
        body = data.geom_xpos[model.geom("body").id]
        assert body[2] > scene.height(body[0])  # the car is above the ground, not in it


def test_experiment_rejects_a_bad_config():
    from trmbrl.tasks.gymnasium.mountain_car.experiments import MountainCarConfig

    with pytest.raises(ConfigError, match="population"):
        MountainCarConfig(population=1)
