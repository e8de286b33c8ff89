"""The ``make run`` Pendulum demo at a tiny budget: it reports the run's real outcome and
writes its plot, video and frame strip; the frame strip helper picks and joins frames."""

import json

import imageio.v3 as iio
import numpy as np
import pytest

from trmbrl.demos import pendulum as demo
from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.learning import LoopConfig
from trmbrl.tasks.gymnasium import frames
from trmbrl.tasks.gymnasium.pendulum.experiments import PendulumConfig


@pytest.mark.slow  # ~40 s of CPU: JIT compiles of the fit and planner, and a video
def test_demo_reports_the_measured_outcome_and_writes_its_files(tmp_path, capsys):
    loop = LoopConfig(trials=2, max_steps=8, exploration_steps=5, online_every=4, num_frequencies=4)
    cfg = PendulumConfig(loop=loop, horizon=3, iterations=2)
    numbers = demo.run(tmp_path, seed=7, config=cfg, quiet=True)
    # 8 steps cannot hold |θ| < 0.2 rad for 50: the demo must say so, not claim a success
    assert numbers["solved"] is False and numbers["interactions_to_success"] is None
    assert numbers["interactions_total"] == 13 and numbers["episodes"] == 2
    assert numbers["outcome"] == "not solved within 13 interactions"
    assert "not solved within 13 interactions" in capsys.readouterr().out
    assert json.loads((tmp_path / "key_numbers.json").read_text())["outcome"] == numbers["outcome"]
    trials = R.load_trials(tmp_path / "run")
    assert numbers["final_abs_theta_rad"] == pytest.approx(trials["final_abs_theta"][-1])
    assert 0.0 <= numbers["theta0_first_model_based_episode_rad"] <= np.pi
    assert iio.imread(tmp_path / "pendulum_demo.png").shape[1] > 600
    video = iio.imread(tmp_path / "pendulum.mp4")
    assert video.shape == (8, 360, 480, 3)  # the last episode, one frame per state
    assert iio.imread(tmp_path / "pendulum_frames.png").shape[:2] == (360, 6 * 480 + 5 * 8)


def test_per_step_interactions_count_from_the_first_reset():
    trials = {"trial": np.array([0, 1]), "interactions_before": np.array([0, 30])}
    steps = {"trial": np.array([0, 0, 1, 1]), "step": np.array([0, 1, 0, 1])}
    np.testing.assert_array_equal(demo._interactions(trials, steps), [1, 2, 31, 32])


def test_frame_strip_picks_first_and_last_and_keeps_gaps_black():
    np.testing.assert_array_equal(frames.pick(11, 3), [0, 5, 10])
    np.testing.assert_array_equal(frames.pick(2, 6), [0, 1])
    with pytest.raises(ConfigError):
        frames.pick(0, 3)
    f = np.stack([np.full((2, 3, 3), v, dtype=np.uint8) for v in (10, 20)])
    s = frames.strip(f, gap=1)
    assert s.shape == (2, 7, 3)
    assert (s[:, :3] == 10).all() and (s[:, 3] == 0).all() and (s[:, 4:] == 20).all()
