"""The two-phase biped Task end to end: scripted phase controllers, random per-phase
exploration, per-phase models (Eq. 4.13) and targets that keep the roles of time t."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.learning import ControlStep, LoopConfig, learn
from trmbrl.tasks.biped import gait
from trmbrl.tasks.biped.control import LITERAL
from trmbrl.tasks.biped.objective import DSLoss, SSLoss
from trmbrl.tasks.biped.roles import role_readings
from trmbrl.tasks.biped.scripted import scripted_action, scripted_control
from trmbrl.tasks.biped.states import EnergyState
from trmbrl.tasks.biped.task import make_biped

_lg = load_module(TESTS / "planning" / "linear_gaussian.py")

# the literal holds are the scripted No-pMPC controller's own PD holds
TASK = make_biped(iterations=3, holds=LITERAL)


def test_scripted_no_pmpc_controllers_drive_a_trial_through_both_phases():
    env = TASK.environment
    ctl = ControlStep(
        TASK, {}, {k: p.space for k, p in TASK.phases.items()}, jax.random.key(0), np.random.default_rng(0)
    )
    ob = ctl.observe(*env.reset(seed=0))
    seen = set()
    for _ in range(400):
        u, _ = scripted_control(ob.info)
        assert u.shape == (TASK.phases[ob.phase].control_dim,)  # the phase's own space
        action = ctl.act(ob, u)
        np.testing.assert_array_equal(action, scripted_action(ob.info)[0])
        seen.add(ob.phase)
        obs, _, terminated, truncated, info = env.step(action)
        ob = ctl.observe(obs, info)
        if terminated or truncated:
            break
    assert seen == {"DS", "SS"}
    assert ob.info["steps"] >= 1  # it took a step before failing, as the thesis reports


def test_random_per_phase_controls_fill_per_phase_datasets_in_the_roles_of_t():
    res = learn(TASK, LoopConfig(trials=1, max_steps=200, seed=0))
    log = res.trials[0]
    ds, ss = log.phases == 0, log.phases == 1
    assert ds.any() and ss.any() and log.exploration
    assert log.controls.shape == (log.steps, 2) and log.actions.shape == (log.steps, 4)
    assert np.all(np.isnan(log.controls[ds, 1])) and np.all(np.isfinite(log.controls[ss]))
    assert np.all(np.abs(log.controls[ds, 0]) <= 6) and np.all(np.abs(log.controls[ss]) <= 6)
    assert np.abs(log.controls[ss]).max() > 3  # spread over the whole 2-dim box
    data = res.datasets
    assert (data["DS"].control_dim, data["SS"].control_dim) == (1, 2)
    assert (len(data["DS"]), len(data["SS"])) == (ds.sum(), ss.sum())
    np.testing.assert_array_equal(data["DS"].inputs[:, 9], log.controls[ds, 0])
    # at the DS -> SS switch the roles swap; the sample's target keeps those of time t
    switch = int(np.flatnonzero(ds[:-1] & ss[1:])[0])
    target = data["DS"].targets[int(ds[:switch].sum())]
    observed = log.states[switch + 1]
    np.testing.assert_allclose(target[[0, 1, 2, 3]], observed[[2, 3, 0, 1]], atol=1e-12)
    assert np.all(np.isfinite(target))


def test_target_roles_match_an_independent_relabelling():
    env = TASK.environment
    _, info = env.reset(seed=1)
    roles = role_readings(info, info["support"], 11.25, 9.807, 150.0)
    for k in ("phi_swg", "psi_sup", "com_height", "pr_dot"):
        assert roles[k] == pytest.approx(info[k], abs=1e-12)
    np.testing.assert_allclose(roles["energy"], info["energy"], atol=1e-12)
    other = role_readings(info, info["swing"], 11.25, 9.807, 150.0)
    assert other["phi_swg"] == info["phi_sup"] and other["support"] == info["swing"]
    x, y = EnergyState()(None, info), EnergyState()(None, {**info, **other})
    np.testing.assert_array_equal(x[[0, 1, 2, 3]], y[[2, 3, 0, 1]])


def lstsq_fit(X, Y, key):
    d = Y.shape[1]
    Z = np.hstack([X, np.ones((len(X), 1))])
    W, *_ = np.linalg.lstsq(Z, Y, rcond=None)
    res = Y - Z @ W
    return _lg.LinearGaussian.create(W[:d].T, W[d:-1].T, W[-1], res.var(axis=0) + 1e-6)


def test_each_phase_plans_with_its_own_model_and_restarts_at_a_switch():
    seen = []
    res = learn(
        TASK,
        LoopConfig(trials=3, max_steps=60, seed=0),
        fit=lstsq_fit,
        on_trial_end=lambda i, log, models: seen.append(dict(models)),
    )
    assert seen[0] == {} and set(seen[1]) == {"DS", "SS"}
    assert seen[1]["DS"].b.shape[1] == 1 and seen[1]["SS"].b.shape[1] == 2  # Eq. 4.13
    log = res.trials[1]
    assert not log.exploration and np.all(np.isfinite(log.plan_cost))
    for label, idx in (("DS", 0), ("SS", 1)):
        rows = log.phases == idx
        width = TASK.phases[label].control_dim
        u, lo, hi = log.controls[rows, :width], log.lo[rows, :width], log.hi[rows, :width]
        assert np.all((u >= lo - 1e-9) & (u <= hi + 1e-9))


def test_phase_losses_follow_eq_4_30_and_4_31():
    st = EnergyState()
    x = np.zeros(9)
    x[5:] = [30.0, 5.0, 2.0, 1.0]
    s = jnp.concatenate([jnp.asarray(x), jnp.zeros(9)])
    e_star = gait.target_energy()
    assert float(DSLoss()(s, jnp.zeros(1), 0.0)) == pytest.approx(-np.exp(-abs(e_star - 38.0)))
    x[:5] = [0.3, 0.1, 0.25, -0.2, -0.05]  # phi_swg, psi_swg, phi_sup, psi_sup, theta_T
    _, phi_ref, psi_ref = gait.swing_reference(-0.25)
    expect = -0.5 * np.exp(-abs(phi_ref - 0.3)) - 0.5 * np.exp(-abs(psi_ref - 0.05))
    s = jnp.concatenate([jnp.asarray(x), jnp.zeros(9)])
    assert float(SSLoss()(s, jnp.zeros(2), 0.0)) == pytest.approx(expect, rel=1e-9)
    assert st.names[5:] == ("E_g", "E_R", "E_T_signed", "E_S")
    g = jax.grad(lambda s: SSLoss()(s, jnp.zeros(2), 0.0))(s)
    assert np.all(np.isfinite(g)) and np.any(g != 0)
