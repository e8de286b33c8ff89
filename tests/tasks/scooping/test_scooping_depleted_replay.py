"""The depleted-pile replay script restores a recorded pile before it replays: an emptied
source container gives the expert nothing to scoop, a fresh one what a fresh pile gives."""

import numpy as np
import pytest

from support import SCRIPTS, load_module
from trmbrl.errors import ConfigError
from trmbrl.lab import results as R
from trmbrl.tasks.scooping.env import ScoopingEnv
from trmbrl.tasks.scooping.model import set_particle_centres

SCRIPT = SCRIPTS / "scooping_depleted_replay.py"


@pytest.fixture(scope="module")
def script():
    return load_module(SCRIPT)


def _fresh_qpos(seed=0):
    env = ScoopingEnv()
    env.reset(seed=seed)
    return env, env.data.qpos.copy()


def test_an_emptied_source_leaves_the_expert_nothing(script):
    env, qpos = _fresh_qpos()
    n = env.particle_positions().shape[0]
    # every particle on the table in a row, far from both containers
    centres = np.column_stack([np.linspace(-0.3, 0.3, n), np.full(n, -0.6), np.full(n, 0.006)])
    set_particle_centres(env.config, qpos, centres)
    out = script.replay_from(qpos, seed=0)
    assert out["source_before"] == 0
    assert out["transferred"] == 0


def test_a_restored_fresh_pile_gives_a_fresh_transfer(script):
    _, qpos = _fresh_qpos()
    out = script.replay_from(qpos, seed=0)
    assert out["source_before"] == 250
    assert out["transferred"] >= 20  # the fresh-pile replay moves 24-26 (reference_replay.json)


def test_a_run_without_qpos_is_refused_by_name(script, tmp_path):
    R.atomic_write_npz(tmp_path / "arrays" / "trial_000.npz", {"states": np.zeros((3, 12))})
    with pytest.raises(ConfigError, match="no qpos"):
        script.pile_after(tmp_path, 1)
    with pytest.raises(ConfigError, match="fewer than 2 trials"):
        script.pile_after(tmp_path, 2)
