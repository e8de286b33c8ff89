"""A.2 conversions against the simulator's own geometry (and their inverses)."""

import mujoco
import numpy as np
import pytest

from trmbrl.tasks.biped import SpringBipedEnv
from trmbrl.tasks.biped import kinematics as kin
from trmbrl.tasks.biped.model import LEGS


@pytest.fixture(scope="module", params=["tendon", "equality"])
def env(request):
    return SpringBipedEnv(model={"linkage": request.param})


def _random_qpos(env, rng):
    q = env.standing_qpos()
    a = env._qadr
    q[a["root_x"]], q[a["root_z"]], q[a["root_pitch"]] = rng.normal(), 0.7, rng.uniform(-0.6, 0.6)
    thetas = []
    for side in LEGS:
        phi, psi = rng.uniform(0.1, 0.9), rng.uniform(-0.8, 0.8)
        t1, t2 = kin.task_to_joints(phi, psi)
        s1, s2 = rng.uniform(-0.3, 0.3, 2)
        env._set_leg(q, side, t1, t2, s1, s2)
        thetas.append((t1, t2))
    return q, thetas


def test_a2_matches_simulator_foot_positions(env):
    """Foot = hip + L(φ)(sin ψ^w, -cos ψ^w) from θ1, θ2, θ_T alone, to 1e-6 m."""
    rng = np.random.default_rng(0)
    m, d = env.model, env.data
    worst, closure = 0.0, 0.0
    for _ in range(200):
        q, thetas = _random_qpos(env, rng)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        hip = d.site("hip").xpos[[0, 2]]
        pitch = q[env._qadr["root_pitch"]]
        for side, (t1, t2) in zip(LEGS, thetas):
            phi, psi = kin.joints_to_task(t1, t2)
            pred = hip + kin.foot_offset(phi, kin.world_orientation(psi, pitch))
            worst = max(worst, np.abs(d.site(f"foot_{side}").xpos[[0, 2]] - pred).max())
            if env.config.model.linkage == "equality":
                gap = d.site(f"rod_tip_{side}").xpos - d.site(f"crank_tip_{side}").xpos
                closure = max(closure, np.abs(gap).max())
    assert worst < 1e-6
    assert closure < 1e-6  # the parallelogram closes at these joint values


def test_a2_tracks_simulator_while_moving(env):
    """During dynamics: exact for the tendon linkage; the soft constraint drifts (mm, up to
    ~2 cm under violent random commands at the default timestep)."""
    rng = np.random.default_rng(1)
    _, info = env.reset(seed=0)
    errs = []
    for _ in range(60):
        _, _, term, _, info = env.step(rng.uniform(-3, 3, 4))
        pred = info["com_pos"] + kin.foot_offset(info["phi"], info["psi_w"])
        errs.append(np.abs(info["foot_pos"] - pred).max())
        if term:
            break
    if env.config.model.linkage == "tendon":
        assert max(errs) < 1e-6
    else:
        assert np.median(errs) < 5e-3 and max(errs) < 2.5e-2


def test_inverses_round_trip():
    rng = np.random.default_rng(2)
    phi, psi = rng.uniform(0.05, 1.2, 50), rng.uniform(-1, 1, 50)
    t1, t2 = kin.task_to_joints(phi, psi)
    np.testing.assert_allclose(kin.joints_to_task(t1, t2), (phi, psi), atol=1e-12)
    np.testing.assert_allclose(kin.phi_from_length(kin.leg_length(phi)), phi, atol=1e-9)
    # knee joint of the parallelogram is exactly 2φ
    np.testing.assert_allclose(kin.knee_angle(t1, t2), 2 * phi, atol=1e-12)
    pd, sd = rng.normal(size=50), rng.normal(size=50)
    np.testing.assert_allclose(
        kin.joint_to_task_rates(*kin.task_to_joint_rates(pd, sd)), (pd, sd), atol=1e-12
    )


def test_rates_match_finite_differences():
    rng = np.random.default_rng(3)
    t1, t2 = rng.uniform(0.8, 1.4, 20), rng.uniform(-0.4, 0.4, 20)
    r1, r2 = rng.normal(size=20), rng.normal(size=20)
    h = 1e-6
    phi_p, psi_p = kin.joints_to_task(t1 + h * r1, t2 + h * r2)
    phi_m, psi_m = kin.joints_to_task(t1 - h * r1, t2 - h * r2)
    phi_dot, psi_dot = kin.joint_to_task_rates(r1, r2)
    np.testing.assert_allclose((phi_p - phi_m) / (2 * h), phi_dot, atol=1e-7)
    np.testing.assert_allclose((psi_p - psi_m) / (2 * h), psi_dot, atol=1e-7)
    phi, _ = kin.joints_to_task(t1, t2)
    dl = (kin.leg_length(phi_p) - kin.leg_length(phi_m)) / (2 * h)
    np.testing.assert_allclose(kin.extension_rate(phi, phi_dot), dl, atol=1e-7)
    # Eq. A.12 as printed is the shortening speed: the negative of dL/dt
    np.testing.assert_allclose(kin.leg_length_rate(phi, phi_dot), -dl, atol=1e-7)
    np.testing.assert_allclose(kin.phi_rate_from_extension(phi, dl), phi_dot, atol=1e-6)


def test_kinematics_jit_with_jax():
    import jax
    import jax.numpy as jnp

    f = jax.jit(lambda a, b: kin.foot_offset(*kin.joints_to_task(a, b)))
    t1, t2 = np.array([1.3, 1.0]), np.array([-0.1, 0.2])
    np.testing.assert_allclose(
        np.asarray(f(jnp.asarray(t1), jnp.asarray(t2))),
        kin.foot_offset(*kin.joints_to_task(t1, t2)),
        atol=1e-12,
    )
