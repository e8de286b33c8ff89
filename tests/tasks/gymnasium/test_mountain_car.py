"""MountainCarContinuous-v0: the action repeat counts every env step, and a short smoke
run of the task on the unmodified env."""

import gymnasium as gym
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.learning import LoopConfig, learn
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


def test_experiment_rejects_a_bad_config():
    from trmbrl.tasks.gymnasium.mountain_car.experiments import MountainCarConfig

    with pytest.raises(ConfigError, match="population"):
        MountainCarConfig(population=1)
