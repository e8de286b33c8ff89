"""The true-model replay of the reference tracks it and scoops: particles end up in the
target container and (almost) none on the table."""

import numpy as np
import pytest

from trmbrl.tasks.scooping.env import ScoopingEnv
from trmbrl.tasks.scooping.metrics import trial_metrics
from trmbrl.tasks.scooping.replay import ReplayController, reference_velocities, run_replay


def test_replay_tracks_in_free_space():
    env = ScoopingEnv(num_particles=0)
    out = run_replay(env, seed=0)
    err = [np.linalg.norm(i["spoon_pos"] - env.reference.positions[i["t"]]) for i in out["infos"]]
    assert max(err) < 0.005
    assert np.abs(out["actions"]).max() <= 0.2


def test_reference_velocities_are_central_differences():
    env = ScoopingEnv(num_particles=0)
    v = reference_velocities(env.reference)
    q = env.reference.joints
    np.testing.assert_allclose(v[10], (q[11] - q[9]) / 0.4)
    assert not v[0].any() and not v[-1].any()


def test_replay_transfers_particles():
    env = ScoopingEnv()
    out = run_replay(env, seed=0)
    m = trial_metrics(out["infos"], env.reference.positions, reference_transfer=1.0)
    assert m["transferred"] >= 10
    assert m["scattered"] <= 3
    assert m["distance_p95"] < 0.01


@pytest.mark.slow
def test_replay_transfers_over_seeds_and_over_persistent_trials():
    for seed in (1, 2, 3):
        env = ScoopingEnv(settle_seed=seed, init_noise=0.01)
        m = trial_metrics(run_replay(env, seed=seed)["infos"], env.reference.positions, 1.0)
        assert m["transferred"] >= 10 and m["scattered"] <= 3, (seed, m)
    env = ScoopingEnv(init_noise=0.01)
    controller = ReplayController(env.reference)
    moved = [
        trial_metrics(run_replay(env, controller, seed=t)["infos"], env.reference.positions, 1.0)[
            "transferred"
        ]
        for t in range(3)
    ]
    assert min(moved) >= 5, moved
    assert env.particle_counts()["particles_target"] == sum(moved)
