"""Every registered env keeps the same contract: Gymnasium's checker passes, reset and step
are deterministic under a seed, bad actions raise the project's own errors, and
``import trmbrl`` alone makes ``gym.make("trmbrl/...")`` work without loading MuJoCo or JAX."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trmbrl
from trmbrl.envs import ENV_IDS
from trmbrl.errors import TrmbrlError

# small but complete settings, so the contract runs in seconds (the env defaults are larger)
OPTIONS = {"trmbrl/Mixing-v0": {"num_particles": 20}, "trmbrl/Scooping-v0": {"num_particles": 20}}


@pytest.fixture(scope="module", params=sorted(ENV_IDS))
def env_id(request):
    return request.param


def _make(env_id):
    return gym.make(env_id, **OPTIONS.get(env_id, {})).unwrapped


def test_every_env_is_covered():
    assert set(ENV_IDS) == {
        "trmbrl/ToyArm-v0",
        "trmbrl/Mixing-v0",
        "trmbrl/SpringBiped-v0",
        "trmbrl/Scooping-v0",
    }
    assert set(OPTIONS) <= set(ENV_IDS)


def test_gymnasium_checker_passes(env_id):
    check_env(_make(env_id), skip_render_check=True)


def _rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return out


def test_reset_and_step_are_deterministic_under_a_seed(env_id):
    env = _make(env_id)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(env.action_space.low, env.action_space.high) * 0.5 for _ in range(8)]
    a, b = _rollout(env, 3, actions), _rollout(_make(env_id), 3, actions)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("bad", ["nan", "shape", "text"])
def test_bad_actions_raise_the_projects_errors(env_id, bad):
    env = _make(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    action = {"nan": np.full(n, np.nan), "shape": np.zeros(n + 1), "text": ["fast"] * n}[bad]
    with pytest.raises(TrmbrlError, match="action"):
        env.step(action)


def test_import_trmbrl_registers_the_ids_without_heavy_imports():
    code = (
        "import sys, gymnasium as gym, trmbrl; gym.register_envs(trmbrl); "
        "heavy = [m for m in ('jax', 'mujoco') if m in sys.modules]; "
        "assert not heavy, heavy; env = gym.make('trmbrl/ToyArm-v0'); "
        "print(env.reset(seed=0)[0].shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(4,)"
    assert trmbrl.__version__
