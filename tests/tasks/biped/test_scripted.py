"""The No-pMPC baseline and the PD / command helpers."""

import math

import numpy as np
import pytest

from trmbrl.tasks.biped import SpringBipedEnv
from trmbrl.tasks.biped import kinematics as kin
from trmbrl.tasks.biped.pd import PDGains, action_from_roles, leg_command, pd_velocity
from trmbrl.tasks.biped.scripted import run_episode, scripted_action


def test_pd_velocity_and_clip():
    g = PDGains(kp=10.0, kd=0.5, limit=6.0)
    assert pd_velocity(0.2, 0.1, 0.4, g) == pytest.approx(10 * 0.1 - 0.5 * 0.4)
    assert pd_velocity(5.0, 0.0, 0.0, g) == 6.0 and pd_velocity(-5.0, 0.0, 0.0, g) == -6.0


def test_leg_command_realises_task_rates():
    cmd = leg_command(0.3, -0.2)
    phi_dot, psi_dot = kin.joint_to_task_rates(cmd[0], cmd[1])
    assert (phi_dot, psi_dot) == pytest.approx((0.3, -0.2))
    assert np.all(np.abs(leg_command(5.0, 5.0)) <= 6.0)
    np.testing.assert_array_equal(action_from_roles(1, [1, 2], [3, 4]), [3, 4, 1, 2])


def test_a_velocity_command_moves_the_leg_as_asked():
    """With the foot in the air, a task-space command φ̇ = 1 rad/s bends that leg at 1 rad/s."""
    env = SpringBipedEnv()
    env.reset(seed=0)
    q = env.standing_qpos()
    q[env._qadr["root_z"]] = 1.5
    _, info = env.set_state(q, np.zeros(env.model.nv))
    phi0, other0 = info["phi"][1], info["phi"][0]
    action = np.concatenate([np.zeros(2), leg_command(1.0, 0.0)])
    for _ in range(8):  # 0.2 s, the robot is still falling freely
        _, _, _, _, info = env.step(action)
    assert info["phi"][1] - phi0 == pytest.approx(0.2, abs=0.02)
    assert info["phi"][0] == pytest.approx(other0, abs=0.02)  # the held leg stays put


def test_no_pmpc_baseline_steps_then_fails():
    env = SpringBipedEnv()
    infos = run_episode(env, max_steps=400)
    last = infos[-1]
    # it kicks, lifts off (DS -> SS) and changes support, but cannot walk: thesis Fig. 4.9
    assert last["steps"] >= 2
    assert last["termination"] in ("fall", "backward")
    assert last["distance"] < 2.0
    for inf in infos[1:]:
        assert np.all(np.abs(inf["action"]) <= 6.0)
    first_ds = infos[0]
    action, refs = scripted_action(first_ds)
    assert refs["phi_dot_sup"] < 0  # the DS kick extends the rear leg
    assert math.isfinite(refs["psi_w_ref"])
