"""trmbrl/Scooping-v0: Gymnasium contract, determinism, action semantics (Eq. 3.8 command),
gravity compensation, the wrist F/T tare, particle persistence and counting."""

import re

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from trmbrl.errors import ConfigError, NonFiniteError, ShapeError, TrmbrlError
from trmbrl.tasks.scooping import ENV_ID, register
from trmbrl.tasks.scooping.env import ScoopingEnv
from trmbrl.tasks.scooping.model import TARGET_CENTER, set_particle_centres


def test_check_env_passes_and_the_id_is_registered():
    register()
    register()  # idempotent
    env = gym.make(ENV_ID, num_particles=20)
    check_env(env.unwrapped)
    env.close()


def test_reset_and_step_are_deterministic_under_a_seed():
    def run():
        env = ScoopingEnv(num_particles=40, init_noise=0.02)
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(7)
        trace = [obs]
        for _ in range(8):
            obs, *_ = env.step(rng.uniform(-0.2, 0.2, 4))
            trace.append(obs)
        return np.stack(trace), env.particle_positions()

    (a, pa), (b, pb) = run(), run()
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(pa, pb)
    env = ScoopingEnv(num_particles=0, init_noise=0.02)
    assert not np.array_equal(env.reset(seed=1)[0], env.reset(seed=2)[0])


@pytest.mark.parametrize(
    "action, error",
    [
        ([np.nan, 0, 0, 0], NonFiniteError),
        ([0.1, 0.0, 0.0], ShapeError),
        ("fast", TrmbrlError),
        (["a", "b", "c", "d"], TrmbrlError),
        ({"yaw": 0.1}, TrmbrlError),
        ([None, None, None, None], NonFiniteError),
        (np.zeros((2, 2)), ShapeError),
    ],
)
def test_bad_actions_raise_the_projects_errors(action, error):
    env = ScoopingEnv(num_particles=0)
    env.reset(seed=0)
    with pytest.raises(error, match="action") as exc:
        env.step(action)
    assert isinstance(exc.value, TrmbrlError)


def test_action_changes_the_velocity_by_u_over_one_step():
    env = ScoopingEnv(num_particles=0)
    obs, _ = env.reset(seed=0)
    obs1, *_ = env.step([0.1, 0.0, -0.05, 0.0])
    # the servo lags its ramping set-point by a few ms: within 5 % of the command
    np.testing.assert_allclose(obs1[4:], [0.1, 0.0, -0.05, 0.0], atol=5e-3)
    # the set-point ramps, so the joint moves by Δt (q̇_0 + q̇_1) / 2
    np.testing.assert_allclose(obs1[:4] - obs[:4], 0.2 * np.array([0.05, 0, -0.025, 0]), atol=1e-3)
    obs2, *_ = env.step(np.zeros(4))  # relative to the measured velocity: it keeps going
    np.testing.assert_allclose(obs2[4:], obs1[4:], atol=5e-3)
    obs3, *_ = env.step([0.5, 0, 0, 0])  # clipped to the 0.2 rad/s bound
    assert obs3[4] - obs2[4] == pytest.approx(0.2, abs=6e-3)


def test_gravity_compensation_holds_the_arm_still():
    def drift(gravcomp: bool) -> float:
        env = ScoopingEnv(num_particles=0)
        if not gravcomp:
            env.model.body_gravcomp[:] = 0.0
        obs0, _ = env.reset(seed=0)
        for _ in range(10):
            obs, *_ = env.step(np.zeros(4))
        return float(np.abs(obs[:4] - obs0[:4]).max())

    held, sagging = drift(True), drift(False)
    assert held < 1e-4
    assert sagging > 100 * held + 1e-3  # the velocity servo alone lets gravity pull it down


def test_wrist_sensor_is_tared_and_reads_an_applied_load():
    env = ScoopingEnv(num_particles=0)
    env.reset(seed=0)
    f, _ = env._wrist_ft()
    assert np.linalg.norm(f) < 1e-9  # at rest: the spoon's weight is tared away
    load = np.array([0.5, -0.3, 0.8])
    env.data.xfrc_applied[env._spoon, :3] = load
    for _ in range(3):
        env.step(np.zeros(4))
    f, _ = env._wrist_ft()
    rot = env.data.site_xmat[env._ft_site].reshape(3, 3)
    # quasi-static: the forearm holds the spoon against the load, F_wrist = -load
    np.testing.assert_allclose(rot @ f, -load, atol=0.03)


def test_particles_persist_across_resets_unless_reset_is_asked_for():
    env = ScoopingEnv(num_particles=30)
    env.reset(seed=0)
    p = env.particle_positions()
    p[0] = [0.5, 0.0, 0.006]  # on the table, outside both containers
    set_particle_centres(env.config, env.data.qpos, p)
    mujoco.mj_forward(env.model, env.data)
    _, info = env.reset(seed=1)
    assert info["particles_outside"] == 1 and info["particles_source"] == 29
    _, info = env.reset(seed=1, options={"reset_particles": True})
    assert info["particles_outside"] == 0 and info["particles_source"] == 30
    with pytest.raises(ConfigError, match="reset option"):
        env.reset(options={"reset_everything": True})
    per_trial = ScoopingEnv(num_particles=30, particle_reset="trial")
    per_trial.reset(seed=0)
    set_particle_centres(per_trial.config, per_trial.data.qpos, p)
    assert per_trial.reset(seed=0)[1]["particles_outside"] == 0


def test_a_particle_dropped_into_the_target_is_counted_and_rewarded():
    env = ScoopingEnv(num_particles=5)
    env.reset(seed=0)
    p = env.particle_positions()
    p[0] = [TARGET_CENTER[0], TARGET_CENTER[1], 0.10]  # above the rim: not yet inside
    set_particle_centres(env.config, env.data.qpos, p)
    env.data.qvel[4:] = 0.0
    mujoco.mj_forward(env.model, env.data)
    env._in_target = env.particle_counts()["particles_target"]
    assert env._in_target == 0
    _, reward, _, _, info = env.step(np.zeros(4))
    assert reward == 1.0 and info["particles_target"] == 1
    counts = [
        info[k] for k in ("particles_source", "particles_target", "particles_spoon", "particles_outside")
    ]
    assert sum(counts) == 5


def test_options_are_validated():
    with pytest.raises(ConfigError, match="unknown Scooping option"):
        ScoopingEnv(num_partcles=3)
    with pytest.raises(ConfigError, match="particle_reset"):
        ScoopingEnv(num_particles=0, particle_reset="sometimes")
    with pytest.raises(ConfigError, match="multiple"):
        ScoopingEnv(num_particles=0, dt=0.205)


def test_a_particle_on_the_table_does_not_roll_away():
    env = ScoopingEnv(num_particles=3)
    env.reset(seed=0)
    p = env.particle_positions()
    p[0] = [0.45, 0.0, 0.0065]  # resting on the table, outside both containers
    set_particle_centres(env.config, env.data.qpos, p)
    env.data.qvel[4:10] = [0.5, 0, 0, 0, 0, 0]  # flung sideways at 0.5 m/s
    mujoco.mj_forward(env.model, env.data)
    for _ in range(10):
        env.step(np.zeros(4))
    # rolling friction stops it within centimetres; without it, it rolls 0.7 m in these 2 s
    assert abs(env.particle_positions()[0, 0] - 0.45) < 0.06
    assert np.linalg.norm(env.data.qvel[4:7]) < 1e-3


def test_a_restored_physics_state_continues_the_pile_exactly():
    """What a resumed run relies on: a fresh env given a stepped env's physics state makes
    the same next trial (the pile persists across resets) as the env it came from."""

    def trial(env, seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        trace = [obs]
        for _ in range(6):
            obs, *_ = env.step(rng.uniform(-0.2, 0.2, 4))
            trace.append(obs)
        return np.stack(trace), env.particle_positions()

    source = ScoopingEnv(num_particles=40, init_noise=0.02)
    trial(source, 1)  # the pile is no longer the settled one
    fresh = ScoopingEnv(num_particles=40, init_noise=0.02)
    fresh.restore_physics_state(source.physics_state())
    (a, pa), (b, pb) = trial(source, 2), trial(fresh, 2)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(pa, pb)
    # the check can fail: without the state, the fresh env starts from the settled pile
    _, settled = trial(ScoopingEnv(num_particles=40, init_noise=0.02), 2)
    assert not np.array_equal(settled, pa)


def test_a_physics_state_of_another_scene_is_refused_by_size():
    env = ScoopingEnv(num_particles=10)
    other = ScoopingEnv(num_particles=20).physics_state()
    expected = f"{env.physics_state().size} finite entries, got shape {other.shape}"
    with pytest.raises(ConfigError, match=re.escape(expected)):
        env.restore_physics_state(other)
