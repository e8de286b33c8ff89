"""trmbrl/SpringBiped-v0: interface, configuration, terminations, terrain and drop physics."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import trmbrl  # noqa: F401  (registers the ids)
from trmbrl.errors import ConfigError, ShapeError
from trmbrl.tasks.biped import OBS_NAMES, SpringBipedEnv, make_config, termination
from trmbrl.tasks.biped import terrain as ter
from trmbrl.tasks.biped.phases import DS, SS, PhaseState


@pytest.fixture(scope="module")
def env():
    e = SpringBipedEnv()
    yield e
    e.close()


def test_gym_make_and_spaces():
    e = gym.make("trmbrl/SpringBiped-v0")
    obs, info = e.reset(seed=0)
    assert obs.shape == (len(OBS_NAMES),) == e.observation_space.shape == (20,)
    assert e.action_space.shape == (4,) and e.action_space.high[0] == 6.0
    obs, r, term, trunc, info = e.step(np.zeros(4))
    assert obs.dtype == np.float64 and np.isfinite(obs).all()
    assert info["phase_name"] in ("DS", "SS")
    e.close()


def test_observation_and_info_agree(env):
    obs, info = env.reset(seed=0)
    o = dict(zip(OBS_NAMES, obs))
    np.testing.assert_allclose(info["theta"], info["theta_act"] + info["theta_spr"])
    assert o["theta1_act_left"] == info["theta_act"][0, 0]
    assert o["theta2_spr_right"] == info["theta_spr"][1, 1]
    assert o["torso_pitch"] == info["torso_pitch"] == pytest.approx(math.radians(-5), abs=0.02)
    np.testing.assert_allclose([o["force_left"], o["force_right"]], info["foot_force"])
    # after settling both feet carry the robot's weight (11.25 kg)
    assert info["foot_force"].sum() == pytest.approx(11.25 * 9.807, rel=0.1)
    assert info["phase"] == DS and info["support"] == 0
    # the rear leg supports, the legs are θ_stride apart at L_stan
    assert info["psi_w"][0] < 0 < info["psi_w"][1]
    assert info["psi_w"][1] - info["psi_w"][0] == pytest.approx(math.radians(28), abs=0.03)


def test_reset_is_deterministic_and_noise_is_seeded():
    a, b = SpringBipedEnv(), SpringBipedEnv()
    np.testing.assert_array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])
    n = SpringBipedEnv(reset_noise=0.02)
    assert not np.array_equal(n.reset(seed=1)[0], n.reset(seed=2)[0])
    np.testing.assert_array_equal(n.reset(seed=1)[0], n.reset(seed=1)[0])


def test_config_rejects_unknown_keys_and_bad_values():
    with pytest.raises(ConfigError, match="valid keys"):
        make_config(goal_distanse=10.0)
    with pytest.raises(ConfigError, match="timestep"):
        make_config(model={"timestepp": 0.001})
    with pytest.raises(ConfigError, match="whole multiple"):
        make_config(model={"timestep": 0.0011})
    with pytest.raises(ConfigError):
        make_config(terrain={"kind": "bumpy"})
    cfg = make_config(model={"timestep": 0.001}, terrain={"kind": "uneven"})
    assert cfg.substeps == 25 and cfg.terrain.max_height == 0.010
    with pytest.raises(ShapeError):
        SpringBipedEnv().step(np.zeros(3))


def test_termination_boundaries():
    cfg = make_config()
    assert termination(0.0, 0.35, 0.0, cfg) == "fall"
    assert termination(0.0, math.nextafter(0.35, 1), 0.0, cfg) is None
    assert termination(0.0, 0.5, -0.75, cfg) == "backward"
    assert termination(0.0, 0.5, math.nextafter(-0.75, 0), cfg) is None
    assert termination(20.0, 0.5, 0.3, cfg) == "goal"
    assert termination(math.nextafter(20.0, 0), 0.5, 0.3, cfg) is None
    assert termination(5.0, 0.5, 0.3, make_config(goal_distance=5.0)) == "goal"


def _flight_state(env, x, z, vx):
    q = env.standing_qpos()
    q[env._qadr["root_x"]], q[env._qadr["root_z"]] = x, z
    v = np.zeros(env.model.nv)
    v[env._vadr["root_x"]] = vx
    return q, v


def test_backward_and_goal_terminate_exactly_in_flight(env):
    # in flight, with the motors still, nothing changes the hip's horizontal velocity
    for vx, expect in ((-0.7499, None), (-0.7501, "backward")):
        env.reset(seed=0)
        env.set_state(*_flight_state(env, 1.0, 1.2, vx))
        _, _, term, _, info = env.step(np.zeros(4))
        assert info["com_vel"][0] == pytest.approx(vx, abs=1e-9)
        assert info["termination"] == expect and term == (expect is not None)
    env.reset(seed=0)
    env.set_state(*_flight_state(env, 19.99, 1.2, 0.5))
    _, _, term, _, info = env.step(np.zeros(4))
    assert term and info["termination"] == "goal" and info["success"]


def test_fall_terminates_at_first_step_below_height(env):
    _, info = env.reset(seed=0)
    heights = [info["com_pos"][1]]
    for _ in range(400):
        # both knees fold at φ̇ = 2 rad/s (θ̇1 = -φ̇, θ̇2 = +φ̇): the hip sinks steadily
        _, _, term, trunc, info = env.step(np.array([-2.0, 2.0, -2.0, 2.0]))
        heights.append(info["com_pos"][1])
        if term:
            break
    assert info["termination"] == "fall"
    assert heights[-1] <= 0.35 < min(heights[:-1])


def test_standing_still_holds_with_motors_locked(env):
    _, info = env.reset(seed=0)
    for _ in range(80):
        _, _, term, _, info = env.step(np.zeros(4))
    assert not term and info["phase"] == DS
    assert info["com_pos"][1] == pytest.approx(0.48, abs=0.02)


def test_set_state_reports_fall_without_stepping(env):
    env.reset(seed=0)
    q, v = _flight_state(env, 0.0, 0.35, 0.0)
    _, info = env.set_state(q, v, PhaseState(SS, 1, 0))
    assert info["termination"] == "fall" and info["support"] == 1 and info["phase"] == SS


def test_uneven_terrain_is_seeded_and_matches_the_height_field():
    cfg = ter.TerrainConfig(kind="uneven", max_height=0.015)
    h1, h2 = ter.heights(cfg, 1), ter.heights(cfg, 2)
    np.testing.assert_array_equal(h1, ter.heights(cfg, 1))
    assert not np.array_equal(h1, h2)
    x = ter.sample_x(cfg)
    assert h1.min() >= 0 and h1.max() <= 0.015 and h1.max() > 0.014
    assert np.all(h1[x < cfg.flat_start] == 0)
    e = SpringBipedEnv(terrain={"kind": "uneven", "max_height": 0.015}, terrain_seed=1)
    e.reset(seed=0)
    geom = np.zeros(1, np.int32)
    for xq in np.linspace(0.5, 19.5, 40):
        dist = mujoco.mj_ray(
            e.model, e.data, np.array([xq, 0.0, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geom
        )
        assert 1.0 - dist == pytest.approx(float(e.ground_height(xq)), abs=1e-5)
    # a new terrain seed on reset regenerates the heights in place
    e.reset(seed=0, options={"terrain_seed": 2})
    np.testing.assert_array_equal(e.terrain_heights, h2)


def test_every_reset_draws_new_ground_when_asked_and_the_physics_walks_on_it():
    """Fig. 4.12: a new height field per trial, reproducible from the reset seed; the
    collision geometry follows it, and foot_clearance is measured over it."""
    e = SpringBipedEnv(terrain={"kind": "uneven", "max_height": 0.015}, new_terrain_each_reset=True)
    _, i1 = e.reset(seed=3)
    h1 = e.terrain_heights.copy()
    _, i2 = e.reset()
    assert i1["terrain_seed"] != i2["terrain_seed"] and not np.array_equal(h1, e.terrain_heights)
    np.testing.assert_array_equal(e.terrain_heights, ter.heights(e.config.terrain, i2["terrain_seed"]))
    e2 = SpringBipedEnv(terrain={"kind": "uneven", "max_height": 0.015}, new_terrain_each_reset=True)
    assert e2.reset(seed=3)[1]["terrain_seed"] == i1["terrain_seed"]
    geom = np.zeros(1, np.int32)
    for xq in np.linspace(0.5, 19.5, 20):
        dist = mujoco.mj_ray(
            e.model, e.data, np.array([xq, 0.0, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geom
        )
        assert 1.0 - dist == pytest.approx(float(e.ground_height(xq)), abs=1e-5)
    # clearance: the foot site's height above the ray-cast ground under it
    for foot, clear in zip(i2["foot_pos"], i2["foot_clearance"]):
        dist = mujoco.mj_ray(
            e.model, e.data, np.array([foot[0], 0.0, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geom
        )
        assert clear == pytest.approx(foot[1] - (1.0 - dist), abs=1e-5)
    flat = SpringBipedEnv(new_terrain_each_reset=True)  # flat ground: nothing to draw
    assert flat.reset(seed=1)[1]["terrain_seed"] == flat.reset(seed=2)[1]["terrain_seed"] == 0


@pytest.mark.parametrize("kind", ["flat", "uneven"])
def test_drop_from_5cm_is_stable_without_deep_penetration(kind):
    e = SpringBipedEnv(terrain={"kind": kind, "max_height": 0.010})
    e.reset(seed=0)
    m, d = e.model, e.data
    d.qpos[e._qadr["root_z"]] += 0.05
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    deepest = 0.0
    for _ in range(int(1.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
        if d.ncon:
            deepest = max(deepest, -d.contact.dist[: d.ncon].min())
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
    assert np.isfinite(d.qpos).all()
    assert 0.0 < deepest <= 0.002


@pytest.mark.filterwarnings("ignore:.*(Box|infinity).*:UserWarning")
def test_gymnasium_env_checker_passes():
    from gymnasium.utils.env_checker import check_env

    check_env(SpringBipedEnv(), skip_render_check=True)


def test_truncates_at_max_episode_time_and_is_deterministic():
    a, b = SpringBipedEnv(max_episode_time=0.1), SpringBipedEnv(max_episode_time=0.1)
    a.reset(seed=5)
    b.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(4):
        act = rng.uniform(-1, 1, 4)
        oa, _, ta, tra, _ = a.step(act)
        ob, _, tb, trb, _ = b.step(act)
        np.testing.assert_array_equal(oa, ob)
    assert tra and trb and not ta


def test_render_rgb_frame():
    e = SpringBipedEnv(render_mode="rgb_array", render_width=160, render_height=96)
    e.reset(seed=0)
    try:
        frame = e.render()
    except Exception as exc:  # no GL in this process: nothing to check here
        pytest.skip(f"offscreen GL unavailable: {exc}")
    finally:
        e.close()
    assert frame.shape == (96, 160, 3) and frame.dtype == np.uint8 and frame.std() > 5


def test_a_moving_start_has_the_target_energy_and_a_rest_start_does_not():
    from trmbrl.errors import ConfigError
    from trmbrl.tasks.biped.gait import target_energy

    _, rest = SpringBipedEnv().reset(seed=0)
    _, moving = SpringBipedEnv(start="moving").reset(seed=0)
    assert abs(rest["com_vel"][0]) < 0.05
    assert float(np.sum(rest["energy"])) < target_energy() - 1.0  # the first DS must supply it
    assert float(np.sum(moving["energy"])) == pytest.approx(target_energy(), abs=0.05)
    assert moving["com_vel"][0] > 0.3
    np.testing.assert_allclose(moving["com_pos"], rest["com_pos"])
    with pytest.raises(ConfigError, match="'running'"):
        SpringBipedEnv(start="running")
