"""The biped oracle (true simulator as the model) and its model-error analysis."""

from __future__ import annotations

import math
from dataclasses import replace

import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.models.lgmff import LGMFF
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped import oracle as orc
from trmbrl.tasks.biped import oracle_errors as oe
from trmbrl.tasks.biped.control import LITERAL, Holds, named_holds, phase_action
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.phases import DS, SS

P = gt.GaitParams()


@pytest.fixture(scope="module")
def env():
    return SpringBipedEnv()


def test_true_model_reproduces_env_step(env):
    """A loaded copy stepped with the same action lands on the env's own next state."""
    _, info = env.reset(seed=0)
    model = orc.TrueModel(env.config)
    action = phase_action([-2.0], info, DS, LITERAL)
    model.load(env, env.phase)
    predicted = model.advance(action)
    _, _, _, _, actual = env.step(action)
    np.testing.assert_array_equal(model.data.qpos, env.data.qpos)
    np.testing.assert_allclose(predicted["energy"], actual["energy"], rtol=0, atol=1e-12)


def test_planning_leaves_the_env_untouched(env):
    _, info = env.reset(seed=0)
    qpos, qvel = env.data.qpos.copy(), env.data.qvel.copy()
    oracle = orc.Oracle(env, orc.OracleConfig(cem_rounds=1, cem_samples=4, cem_elites=2))
    oracle.plan(env, info)
    np.testing.assert_array_equal(env.data.qpos, qpos)
    np.testing.assert_array_equal(env.data.qvel, qvel)


def test_plan_lies_in_the_energy_aware_space_and_matches_its_loss(env):
    _, info = env.reset(seed=0)
    cfg = orc.OracleConfig(cem_rounds=1, cem_samples=6, cem_elites=2)
    oracle = orc.Oracle(env, cfg)
    u, loss = oracle.plan(env, info)
    u_star = orc.theoretical(info, DS, P)
    lo, hi = np.clip(u_star - 1.2, -6, 6), np.clip(u_star + 1.2, -6, 6)
    assert np.all(u >= lo - 1e-12) and np.all(u <= hi + 1e-12)
    # replaying the returned first control from a copy gives the first predicted step
    model = orc.TrueModel(env.config)
    model.load(env, env.phase)
    first = model.advance(phase_action(u, info, DS, cfg.holds))
    _, _, preds = oracle.rollout(env, info, oracle._warm[DS])
    np.testing.assert_allclose(first["energy"], preds[0]["energy"], atol=1e-12)
    assert loss == pytest.approx(sum(orc.stage_loss(p, DS, P) for p in preds))


def test_stage_losses_follow_eqs_4_30_and_4_31():
    e_star = gt.target_energy(P)
    info = {"energy": np.array([e_star - 1.5, 0.5, 0.0, 0.0])}  # 1ᵀE = E* - 1
    assert orc.stage_loss(info, DS, P) == pytest.approx(-math.exp(-1.0))
    psi_w_sup = 0.05
    _, phi_ref, psi_ref = gt.swing_reference(psi_w_sup, P)
    ss = {"psi_w_sup": psi_w_sup, "phi_swg": float(phi_ref) - 0.2, "psi_w_swg": float(psi_ref) + 0.4}
    assert orc.stage_loss(ss, SS, P) == pytest.approx(-0.5 * math.exp(-0.2) - 0.5 * math.exp(-0.4))


def test_act_drives_only_the_pmpc_joints(env):
    """DS: u is φ̇_sup; SS: u is [φ̇_swg, ψ̇_swg]; the other legs' commands do not change."""
    _, info = env.reset(seed=0)
    cfg = LITERAL
    a0, a1 = phase_action([0.0], info, DS, cfg), phase_action([1.0], info, DS, cfg)
    sup, swg = info["support"], info["swing"]
    d = a1 - a0  # θ̇1 = -ψ̇ - φ̇, θ̇2 = -ψ̇ + φ̇: a unit φ̇ moves them by (-1, +1)
    np.testing.assert_allclose(d[2 * sup : 2 * sup + 2], [-1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(d[2 * swg : 2 * swg + 2], 0.0, atol=1e-12)
    ss_info = {**info, "phase": SS}
    b0, b1 = phase_action([0.0, 0.0], ss_info, SS, cfg), phase_action([0.0, 0.5], ss_info, SS, cfg)
    np.testing.assert_allclose((b1 - b0)[2 * swg : 2 * swg + 2], [-0.5, -0.5], atol=1e-12)
    np.testing.assert_allclose((b1 - b0)[2 * sup : 2 * sup + 2], 0.0, atol=1e-12)


def test_kick_floor_stops_the_kick_at_the_floor(env):
    _, info = env.reset(seed=0)
    floor = info["phi_sup"] - 0.01
    a = phase_action([-3.0], info, DS, replace(LITERAL, kick_floor=floor))
    free = phase_action([-3.0], info, DS, LITERAL)
    sup = info["support"]
    # φ̇_sup is clipped to α (floor - φ_sup) = -0.4 rad/s instead of -3
    phi_dot = 0.5 * (a[2 * sup + 1] - a[2 * sup])
    assert phi_dot == pytest.approx(P.alpha * (floor - info["phi_sup"]))
    assert 0.5 * (free[2 * sup + 1] - free[2 * sup]) == pytest.approx(-3.0)


def test_episode_targets_are_in_time_t_roles(env):
    log, _ = orc.run_episode(env, policy=orc.theoretical_policy, seed=0, max_steps=60)
    swaps = [t for t in log if t.next_info["support"] != t.support]
    assert not swaps  # every target is expressed in its own step's roles
    assert any(a.support != b.support for a, b in zip(log, log[1:]))  # roles did swap


def test_config_rejects_bad_values():
    with pytest.raises(ConfigError, match="grid"):
        orc.OracleConfig(grid=4)
    with pytest.raises(ConfigError, match="space"):
        orc.OracleConfig(space="wide")
    with pytest.raises(ConfigError, match="oracle or a policy"):
        orc.run_episode(SpringBipedEnv())


def test_oracle_defaults_to_the_learning_runs_holds_and_every_variant_builds():
    assert orc.OracleConfig().holds == Holds() == named_holds("fixed")
    for name, settings in orc.VARIANTS.items():
        assert isinstance(orc.OracleConfig(**settings).holds, Holds), name
    assert orc.VARIANTS["thesis-literal"]["holds"] == LITERAL
    assert orc.VARIANTS["fixed"]["holds"] == named_holds("stride")


# ---------------------------------------------------------------- model errors
def test_total_energy_of_the_standard_state_equals_the_energy_vector(env):
    """1ᵀE from [P_z, Ṗ_R, Ṗ_T, Θ_S] (16-dim) equals the sum of E (9-dim), Eq. 4.4-4.6."""
    log, _ = orc.run_episode(env, policy=orc.theoretical_policy, seed=0, max_steps=20)
    for t in log[::5]:
        z16 = oe.STATES["standard-16"](None, t.info)
        z9 = oe.STATES["energy-9"](None, t.info)
        assert oe.total_energy(z16, "standard-16") == pytest.approx(oe.total_energy(z9, "energy-9"), abs=1e-9)


def test_chains_stay_in_one_episode_and_one_support():
    d = oe.PhaseData(
        z=np.zeros((8, 1)),
        u=np.zeros((8, 1)),
        z_next=np.zeros((8, 1)),
        episode=np.array([0, 0, 0, 0, 1, 1, 1, 1]),
        step=np.array([0, 1, 2, 3, 5, 6, 8, 9]),
        support=np.array([0, 0, 0, 1, 1, 1, 1, 1]),
    )
    np.testing.assert_array_equal(oe.chains(d, 3), [0])


def test_predict_chains_equals_three_propagations():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, 3))
    Y = X[:, :2] + 0.1 * np.sin(X[:, 2:3])
    model = LGMFF.with_hyperparameters(X, Y, lengthscales=1.0, noise=0.1, signal=1.0, num_frequencies=8)
    d = oe.PhaseData(
        z=X[:5, :2],
        u=X[:5, 2:],
        z_next=Y[:5],
        episode=np.zeros(5, int),
        step=np.arange(5),
        support=np.zeros(5, int),
    )
    got = oe.predict_chains(model, d, np.array([0, 1]), 3)
    for row, i in enumerate([0, 1]):
        m, v = jnp.asarray(d.z[i]), jnp.zeros(2)
        for k in range(3):
            m, v = model.propagate(m, v, jnp.asarray(d.u[i + k]))
        np.testing.assert_allclose(got[row], np.asarray(m), rtol=1e-5, atol=1e-6)
