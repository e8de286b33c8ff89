"""The biped's two-phase task: expected losses, theoretical velocities, spaces, rules."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.learning import learn
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped import objective as ob
from trmbrl.tasks.biped import oracle as orc
from trmbrl.tasks.biped.control import LITERAL, phase_action
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.phases import DS, SS
from trmbrl.tasks.biped.states import EnergyState, StandardState, TDE2ElasticState
from trmbrl.tasks.biped.task import BIPED_LOOP, Refitter, StallRule, make_biped, make_space, target_info

P = gt.GaitParams()


@pytest.fixture(scope="module")
def infos():
    env = SpringBipedEnv()
    log, _ = orc.run_episode(env, policy=orc.theoretical_policy, seed=0, max_steps=40)
    return [t.info for t in log]


def _belief(x, var=None):
    x = np.asarray(x, np.float64)
    return jnp.asarray(np.concatenate([x, np.zeros_like(x) if var is None else var]))


@pytest.mark.parametrize("m,v", [(0.3, 0.5), (-2.0, 0.01), (4.0, 3.0), (0.0, 1e-14)])
def test_expected_abs_exp_matches_monte_carlo(m, v):
    y = np.random.default_rng(0).normal(m, np.sqrt(v), 1_000_000)
    assert float(ob.expected_neg_abs_exp(m, v)) == pytest.approx(np.exp(-np.abs(y)).mean(), rel=3e-3)


def test_standard_energy_moments_match_monte_carlo(infos):
    x = StandardState()(None, infos[10])
    var = np.zeros(16)
    var[9:16] = [1e-5, 0.01, 0.02, 1e-4, 2e-4, 1e-4, 3e-4]
    view = ob.EnergyView("standard")
    with jax.enable_x64(True):
        _, _, mean, variance = view.moments(_belief(x, var))
    rng = np.random.default_rng(1)
    z = x + rng.standard_normal((400_000, 16)) * np.sqrt(var)
    from trmbrl.tasks.biped.oracle_errors import total_energy

    total = total_energy(z, "standard-16")
    assert float(mean) == pytest.approx(total.mean(), abs=2e-3)
    assert float(variance) == pytest.approx(total.var(), rel=2e-2)


def test_losses_at_zero_variance_equal_eqs_4_30_and_4_31(infos):
    states = (("energy", EnergyState()), ("standard", StandardState()), ("tde2-elastic", TDE2ElasticState()))
    for info in infos[::7]:
        for name, st in states:
            s = _belief(st(None, info))
            ds = float(ob.DSLoss(ob.EnergyView(name))(s, None, 0.0))
            assert ds == pytest.approx(orc.stage_loss(info, DS, P), abs=2e-5)
            ss = float(ob.SSLoss(dim=ob.STATE_DIMS[name])(s, None, 0.0))
            assert ss == pytest.approx(orc.stage_loss(info, SS, P), abs=2e-5)


def test_ss_loss_expectation_matches_monte_carlo(infos):
    x = EnergyState()(None, infos[20])
    var = np.zeros(9)
    var[[0, 1, 3, 4]] = [4e-4, 4e-4, 1e-4, 1e-4]
    with jax.enable_x64(True):
        got = float(ob.SSLoss(dim=9)(_belief(x, var), None, 0.0))
    z = x + np.random.default_rng(2).standard_normal((200_000, 9)) * np.sqrt(var)
    from trmbrl.tasks.biped.oracle_errors import loss_of

    assert got == pytest.approx(loss_of(z, "energy-9", SS).mean(), abs=2e-3)


def test_theoretical_velocities_match_the_gait_formulas(infos):
    for info in infos[::5]:
        for name, st in (("energy", EnergyState()), ("standard", StandardState())):
            s = _belief(st(None, info))
            ds = float(ob.DSTheoretical(ob.EnergyView(name))(s)[0])
            ref, _ = gt.ds_kick_velocity(info["energy"], info["phi_sup"], P)
            assert ds == pytest.approx(float(ref), rel=1e-4, abs=1e-4)
            ss = np.asarray(ob.SSTheoretical()(s))
            np.testing.assert_allclose(ss, orc.theoretical(info, SS, P), rtol=1e-4, atol=1e-4)


def test_spaces_are_u_star_plus_minus_delta_or_the_box(infos):
    info = infos[0]
    s = _belief(EnergyState()(None, info))
    b = make_space(DS, "energy", "energy").bounds(s)
    u_star = np.clip(orc.theoretical(info, DS, P), -6, 6)
    np.testing.assert_allclose(np.asarray(b.lo), np.clip(u_star - 1.2, -6, 6), atol=1e-5)
    np.testing.assert_allclose(np.asarray(b.hi), np.clip(u_star + 1.2, -6, 6), atol=1e-5)
    box = make_space(SS, "energy", "box").bounds(s)
    np.testing.assert_allclose(np.asarray(box.lo), [-6, -6])
    with pytest.raises(ConfigError, match="space"):
        make_space(SS, "energy", "wide")
    with pytest.raises(ConfigError, match="state"):
        make_space(SS, "nine", "energy")


def test_stall_rule_counts_time_since_the_last_phase_change():
    rule = StallRule(1.0)
    seq = [(0.025 * k, DS if k < 5 else SS) for k in range(1, 60)]
    ends = [rule(None, {"time": t, "phase": p}) for t, p in seq]
    first = ends.index(True)
    assert seq[first][0] - seq[4][0] == pytest.approx(1.0, abs=0.03)  # 1 s after the switch
    assert not rule(None, {"time": 0.025, "phase": DS})  # a new trial resets it


def test_targets_at_a_role_swap_use_time_t_roles():
    env = SpringBipedEnv()
    _, info = env.reset(seed=0)
    swapped = 0
    for _ in range(60):
        prev = info
        u = orc.theoretical(info, info["phase"], P)
        _, _, term, _, info = env.step(phase_action(u, info, info["phase"], LITERAL))
        tgt = target_info(info, prev)
        assert tgt["support"] == prev["support"]
        swapped += info["support"] != prev["support"]
        if term:
            break
    assert swapped >= 1


def test_exploration_trial_fills_one_dataset_per_phase():
    loop = dataclasses.replace(BIPED_LOOP, trials=1, max_steps=60)
    task = make_biped(state="tde2", loop=loop)
    res = learn(task, loop)
    assert set(res.datasets) == {"DS", "SS"}
    assert res.datasets["DS"].inputs.shape[1] == 13 + 1
    assert res.datasets["SS"].inputs.shape[1] == 13 + 2
    lo, hi = res.trials[0].lo, res.trials[0].hi  # explored inside u* ± δ (its own space)
    assert np.all(np.nan_to_num(hi - lo, nan=2.4) <= 2.4 + 1e-6)


def test_logged_qpos_replays_the_trial_for_videos():
    """Each step's qpos is logged, and setting it reproduces that step's reading (hip x)."""
    loop = dataclasses.replace(BIPED_LOOP, trials=1, max_steps=30)
    log = learn(make_biped(state="energy", loop=loop), loop).trials[0]
    qpos = np.asarray(log.extras["qpos"])
    env = SpringBipedEnv()
    assert qpos.shape == (log.steps, env.model.nq)
    x, pitch = env.model.joint("root_x").qposadr[0], env.model.joint("root_pitch").qposadr[0]
    # the same step as the other logged readings (no off-by-one), and the body moved
    np.testing.assert_allclose(qpos[:, x], log.extras["distance"], atol=1e-12)
    np.testing.assert_allclose(qpos[:, pitch], log.extras["torso_pitch"], atol=1e-12)
    assert np.ptp(qpos, axis=0).max() > 1e-3


@pytest.mark.slow  # two evidence fits: ~30 s idle, minutes on a loaded machine
def test_refitter_updates_equal_a_posterior_refit():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(120, 3))
    Y = np.sin(X[:, :2]) + 0.05 * rng.normal(size=(120, 2))
    loop = dataclasses.replace(BIPED_LOOP, num_frequencies=8, fit_restarts=1)
    fit = Refitter(loop, growth=1.0)
    first = fit(X[:80], Y[:80], jax.random.key(0))
    updated = fit(X, Y, jax.random.key(1))  # grew by 50 % < 100 %: an update
    assert fit.full_fits == 1
    reference = first.refit_posterior(X, Y)
    np.testing.assert_allclose(
        np.asarray(updated.predict(X[:5])[0]), np.asarray(reference.predict(X[:5])[0]), rtol=1e-5, atol=1e-6
    )
    fit(np.concatenate([X, X]), np.concatenate([Y, Y]), jax.random.key(2))
    assert fit.full_fits == 2  # doubled since the last full fit: a full refit


def test_pooled_success_bins_trials_by_sample_time_before_them():
    from trmbrl.tasks.biped.claims import pooled

    trials = [
        {"sample_time_start": t, "success": s, "distance": d}
        for t, s, d in [(0, False, 1), (50, False, 2), (130, True, 20), (150, True, 20), (300, False, 5)]
    ]
    r = pooled(trials)
    by = {(b["from_s"], b["to_s"]): (b["k"], b["n"]) for b in r["bins"]}
    assert by[(0.0, 30.0)] == (0, 1) and by[(30.0, 60.0)] == (0, 1)
    assert by[(120.0, 240.0)] == (2, 2) and by[(240.0, 480.0)] == (0, 1)
    assert (r["after_120s"]["k"], r["after_120s"]["n"]) == (2, 3)
    assert not r["after_120s"]["claim_holds"]
