"""trmbrl/Mixing-v0: geometry, action semantics, particle containment, force sensing,
determinism and the Gymnasium checker. Few particles keep the default run short; the
900-particle stability check is marked slow."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trmbrl  # noqa: F401  (registers the ids)
from trmbrl.errors import ConfigError, TrmbrlError
from trmbrl.tasks.mixing.env import MixingConfig, MixingEnv
from trmbrl.tasks.mixing.scene import BOTTOM_Z, particle_velocities
from trmbrl.tasks.toy.arm import PlanarArm

TOL_M = 0.005  # allowed penetration of a particle into the bowl's wall or bottom


def _containment(env):
    """(worst wall penetration, worst bottom penetration) in m, over all particles."""
    p = env.particle_positions()
    rad = 0.5 * env.config.particle_diameter
    r = np.hypot(p[:, 0] - env.config.bowl_center[0], p[:, 1] - env.config.bowl_center[1])
    return (r + rad - 0.5 * env.config.bowl_diameter).max(), (BOTTOM_Z - p[:, 2] + rad).max()


def _aggressive(t):
    """Bang-bang acceleration commands: the commanded velocity ramps to ±3 rad/s and back."""
    return np.array([0.2 * np.sign(np.sin(2 * np.pi * t / 30)), 0.2 * np.sign(np.cos(2 * np.pi * t / 22))])


def _contact_force_on_stick(env):
    """Net contact force on the stick (3,) in N, summed from MuJoCo's contact list."""
    m, d = env.model, env.data
    stick = m.geom("stick").id
    total = np.zeros(3)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if stick not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f = c.frame.reshape(3, 3).T @ f6[:3]  # contact frame -> world; force on geom2
        total += f if c.geom2 == stick else -f
    return total


def test_geometry_and_mass_match_the_thesis_setup():
    env = MixingEnv(num_particles=40)
    env.reset(seed=0)
    m = env.model
    masses = [m.body_mass[m.body(f"particle{i}").id] for i in range(40)]
    np.testing.assert_allclose(sum(masses), 9.0)
    np.testing.assert_allclose(m.geom_size[m.geom("particle0").id][0], 0.015)
    tip, ee = env.data.site_xpos[env._tip], env.data.site_xpos[env._ee]
    np.testing.assert_allclose(ee[2] - tip[2], 0.5)  # 0.5 m stick
    assert tip[2] - BOTTOM_Z == pytest.approx(0.05)  # never reaches the bottom
    np.testing.assert_allclose(m.geom_size[m.geom("stick").id][0], 0.01)  # 0.02 m diameter
    # the bowl's inner wall faces are 0.12 m from the centre (0.24 m diameter)
    wall = m.geom("bowl_wall0").id
    centre = np.array([*env.config.bowl_center])
    inner = np.linalg.norm(m.geom_pos[wall][:2] - centre) - m.geom_size[wall][0]
    assert inner == pytest.approx(0.12)


def test_registered_starts_on_the_reference_with_settled_particles():
    env = gym.make("trmbrl/Mixing-v0", num_particles=60).unwrapped
    obs, info = env.reset(seed=0)
    assert obs.shape == (4,)
    np.testing.assert_allclose(info["ee"], np.add(env.config.bowl_center, [0.05, 0.0]), atol=1e-9)
    assert info["particles_in_bowl"]
    speeds = np.abs(env.data.qvel[2:].reshape(-1, 6)[:, :3])
    assert speeds.max() < 0.05  # settled: the particles are at rest
    wall, bottom = _containment(env)
    assert wall < TOL_M and bottom < TOL_M


def test_acceleration_commands_change_the_measured_velocity_and_the_arm_follows():
    env = MixingEnv(num_particles=30)  # a single layer below the stick tip
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        before = obs[2:]
        obs, *_, info = env.step(np.array([0.1, -0.1]))
        np.testing.assert_allclose(info["v_cmd"], before + [0.1, -0.1])  # v_cmd = Θ̇ + u
    np.testing.assert_allclose(obs[2:], [0.3, -0.3], rtol=0.05)  # the actuator tracks v_cmd
    before = obs[2:]
    _, *_, info = env.step(np.array([5.0, 0.0]))  # clipped to the ±0.2 rad/s limit
    np.testing.assert_allclose(info["v_cmd"], before + [0.2, 0.0])
    np.testing.assert_allclose(info["ee"], PlanarArm().forward(env._obs()[:2]), atol=1e-9)


def test_commanded_base_integrates_like_the_toy_arm():
    env = MixingEnv(num_particles=30, command_base="commanded")
    env.reset(seed=0)
    for _ in range(3):
        obs, *_, info = env.step(np.array([0.1, -0.1]))
    np.testing.assert_allclose(info["v_cmd"], [0.3, -0.3])
    np.testing.assert_allclose(obs[2:], [0.3, -0.3], rtol=0.05)


def test_a_blocked_arm_does_not_wind_up_its_command():
    env = MixingEnv(num_particles=30)
    obs, _ = env.reset(seed=0)
    for _ in range(40):  # full acceleration into the bowl's wall
        obs, *_, info = env.step(np.array([0.2, 0.2]))
    assert np.all(np.abs(info["v_cmd"] - obs[2:]) <= 0.21)  # stays one step ahead of Θ̇
    assert info["stick_force"] > 1.0  # pressed against the wall


def test_particles_stay_in_the_bowl_during_aggressive_stirring():
    env = MixingEnv(num_particles=150)  # several layers, above the stick tip
    env.reset(seed=0)
    worst_wall = worst_bottom = -np.inf
    touched = 0
    for t in range(60):
        _, _, _, _, info = env.step(_aggressive(t))
        wall, bottom = _containment(env)
        worst_wall, worst_bottom = max(worst_wall, wall), max(worst_bottom, bottom)
        assert np.all(np.isfinite(env.data.qpos)) and np.all(np.isfinite(env.data.qvel))
        touched += info["stick_force_max"] > 0
    assert worst_wall < TOL_M, f"a particle entered the wall by {worst_wall * 1e3:.1f} mm"
    assert worst_bottom < TOL_M, f"a particle entered the bottom by {worst_bottom * 1e3:.1f} mm"
    assert np.abs(particle_velocities(env.config, env.data.qvel)).max() < 5.0  # no explosion
    assert touched > 30  # the stick really stirred the pile


def test_force_is_zero_out_of_the_particles_and_positive_through_them():
    low = MixingEnv(num_particles=30)  # one layer, its top 2 cm below the stick tip
    low.reset(seed=0)
    there_and_back = [1] * 3 + [-1] * 6 + [1] * 3 + [0] * 4  # stays well inside the bowl
    for a in there_and_back:
        _, _, _, _, info = low.step(np.array([0.1, -0.1]) * a)
        assert info["stick_force_max"] == 0.0 and info["stick_force"] == 0.0
    deep = MixingEnv(num_particles=150)
    deep.reset(seed=0)
    forces, speeds = [], []
    for a in there_and_back:
        _, _, _, _, info = deep.step(np.array([0.1, -0.1]) * a)
        forces.append(info["stick_force"])
        speeds.append(info["stick_tip_speed"])
        np.testing.assert_allclose(
            info["stick_force"], np.linalg.norm(_contact_force_on_stick(deep)), rtol=1e-6, atol=1e-9
        )
        assert info["stick_force_max"] >= info["stick_force"]
    assert np.median(forces) > 0.05
    assert max(speeds) > 0.05 and info["stick_tip_speed_max"] >= info["stick_tip_speed"]
    np.testing.assert_allclose(info["stick_tip"][:2], info["ee"], atol=1e-9)  # hangs vertically


def test_determinism_under_a_seed():
    def rollout(seed):
        env = MixingEnv(num_particles=80, init_noise=0.01)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        rng = np.random.default_rng(1)
        for _ in range(10):
            obs, _, _, _, info = env.step(rng.uniform(-0.2, 0.2, 2))
            out.append(np.r_[obs, info["stick_force_max"]])
        return np.concatenate(out), env.particle_positions()

    a, pa = rollout(3)
    b, pb = rollout(3)
    c, _ = rollout(4)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(pa, pb)
    assert not np.array_equal(a[:4], c[:4])  # init_noise draws from the seed


def test_reset_restores_the_cached_settled_state():
    env = MixingEnv(num_particles=80)
    env.reset(seed=0)
    p0 = env.particle_positions()
    for t in range(10):
        env.step(_aggressive(t))
    assert not np.allclose(env.particle_positions(), p0)
    env.reset(seed=0)
    np.testing.assert_array_equal(env.particle_positions(), p0)


def test_gymnasium_env_checker_passes():
    env = gym.make("trmbrl/Mixing-v0", num_particles=30)
    check_env(env.unwrapped, skip_render_check=True)


def test_truncates_after_max_steps_and_rejects_bad_input():
    env = MixingEnv(num_particles=20, max_steps=5)
    env.reset(seed=0)
    for t in range(5):
        _, _, terminated, truncated, _ = env.step(np.zeros(2))
        assert not terminated and truncated == (t == 4)
    with pytest.raises(TrmbrlError, match="action"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ConfigError, match="unknown Mixing option"):
        MixingEnv(num_partcles=10)
    with pytest.raises(ConfigError, match="num_particles"):
        MixingEnv(num_particles=-1)
    with pytest.raises(ConfigError, match="multiple of timestep"):
        MixingEnv(num_particles=10, dt=0.015)
    with pytest.raises(ConfigError, match="render_mode"):
        MixingEnv(num_particles=10, render_mode="human")
    with pytest.raises(ConfigError, match="command_base"):
        MixingEnv(num_particles=10, command_base="integrated")
    with pytest.raises(ConfigError, match="particle_dofs"):
        MixingConfig(particle_dofs=4)


@pytest.mark.parametrize("dofs", [3, 6])
def test_both_particle_joint_kinds_settle_in_the_bowl_and_agree_on_centres(dofs):
    config = MixingConfig(num_particles=60, particle_dofs=dofs)
    env = MixingEnv(config=config)
    env.reset(seed=0)
    assert env.model.nv == 2 + dofs * 60
    centres = env.particle_positions()
    # centres read from qpos must be where MuJoCo puts the geoms
    geoms = np.array([env.data.geom_xpos[env.model.geom(f"particle{i}").id] for i in range(60)])
    np.testing.assert_allclose(centres, geoms, atol=1e-9)
    wall, bottom = _containment(env)
    assert wall < 0.003 and bottom < 0.003
    assert centres[:, 2].max() < 0.05 + 0.03 * 4  # settled: a few layers, not the stack


@pytest.mark.slow
def test_900_particles_stay_in_the_bowl_during_aggressive_stirring():
    env = MixingEnv()
    env.reset(seed=0)
    worst_wall = worst_bottom = -np.inf
    for t in range(60):
        env.step(_aggressive(t))
        wall, bottom = _containment(env)
        worst_wall, worst_bottom = max(worst_wall, wall), max(worst_bottom, bottom)
    assert np.all(np.isfinite(env.data.qpos))
    assert worst_wall < 0.01 and worst_bottom < 0.01
    assert np.abs(particle_velocities(env.config, env.data.qvel)).max() < 5.0
