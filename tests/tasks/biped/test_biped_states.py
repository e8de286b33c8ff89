"""The three biped states (Eq. 4.39-4.41): dimension, entry order and values."""

import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.states.base import StateReformulation, index_of
from trmbrl.tasks.biped import SpringBipedEnv
from trmbrl.tasks.biped.scripted import scripted_action
from trmbrl.tasks.biped.states import EnergyState, StandardState, TDE2State

THETA = ["phi_swg", "psi_swg", "phi_sup", "psi_sup"]
THETA_DOT = ["phi_dot_swg", "psi_dot_swg", "phi_dot_sup", "psi_dot_sup"]
ENERGY = ["E_g", "E_R", "E_T_signed", "E_S"]
SPRINGS = ["theta_spr1_swg", "theta_spr2_swg", "theta_spr1_sup", "theta_spr2_sup"]


@pytest.fixture(scope="module")
def samples():
    """(obs, info) pairs from a No-pMPC run, which visits DS and SS with both supports."""
    env = SpringBipedEnv()
    obs, info = env.reset(seed=0)
    out = [(obs, info)]
    for _ in range(60):
        obs, _, term, _, info = env.step(scripted_action(info)[0])
        out.append((obs, info))
        if term:
            break
    assert {(i["phase"], i["support"]) for _, i in out} == {(0, 0), (0, 1), (1, 0), (1, 1)}
    return out


def test_dimensions_and_documented_order():
    assert list(StandardState.names) == [*THETA, "theta_T", *THETA_DOT, "P_z", "Pdot_R", "Pdot_T", *SPRINGS]
    assert list(TDE2State.names) == [*THETA, "theta_T", *THETA_DOT, *ENERGY]
    assert list(EnergyState.names) == [*THETA, "theta_T", *ENERGY]
    assert (len(StandardState.names), len(TDE2State.names), len(EnergyState.names)) == (16, 13, 9)
    for s in (StandardState(), TDE2State(), EnergyState()):
        assert isinstance(s, StateReformulation)


def test_values_follow_the_names(samples):
    for obs, info in samples:
        sup, swg = info["support"], info["swing"]
        # expected entries built independently from the per-leg arrays
        spr = info["theta_spr"]
        expect = {
            "phi_swg": info["phi"][swg],
            "psi_swg": info["psi"][swg],
            "phi_sup": info["phi"][sup],
            "psi_sup": info["psi"][sup],
            "phi_dot_swg": info["phi_dot"][swg],
            "psi_dot_swg": info["psi_dot"][swg],
            "phi_dot_sup": info["phi_dot"][sup],
            "psi_dot_sup": info["psi_dot"][sup],
            "theta_T": obs[12],
            "P_z": info["com_pos"][1] - info["foot_pos"][sup, 1],
            "theta_spr1_swg": spr[swg, 0],
            "theta_spr2_swg": spr[swg, 1],
            "theta_spr1_sup": spr[sup, 0],
            "theta_spr2_sup": spr[sup, 1],
            "E_S": 0.5 * 150.0 * np.sum(spr**2),
            "E_g": 11.25 * 9.807 * (info["com_pos"][1] - info["foot_pos"][sup, 1]),
        }
        for state in (StandardState(), TDE2State(), EnergyState()):
            x = state(obs, info)
            assert x.shape == (len(state.names),) and x.dtype == np.float64
            for name, val in expect.items():
                if name in state.names:
                    assert x[state.names.index(name)] == pytest.approx(val, rel=1e-12, abs=1e-12), name


def test_radial_tangential_and_kinetic_entries(samples):
    for obs, info in samples:
        sup = info["support"]
        r = info["com_pos"] - info["foot_pos"][sup]
        v = info["com_vel"]
        e_r = r / np.linalg.norm(r)
        pr = v @ e_r
        pt = v @ np.array([e_r[1], -e_r[0]])
        x = StandardState()(obs, info)
        i_r, i_t = index_of(StandardState(), "Pdot_R", "Pdot_T")
        assert x[i_r] == pytest.approx(pr, abs=1e-12) and x[i_t] == pytest.approx(pt, abs=1e-12)
        z = EnergyState()(obs, info)
        i_er, i_et = index_of(EnergyState(), "E_R", "E_T_signed")
        assert z[i_er] == pytest.approx(0.5 * 11.25 * pr**2, abs=1e-12)
        assert z[i_et] == pytest.approx(np.sign(pt) * 0.5 * 11.25 * pt**2, abs=1e-12)
        # the env's own energy vector is the same definition
        np.testing.assert_allclose(z[5:], info["energy"], atol=1e-12)


def test_states_swap_roles_with_the_support_leg(samples):
    obs, info = samples[0]
    flipped = {
        **info,
        "support": info["swing"],
        "swing": info["support"],
        "phi_swg": info["phi_sup"],
        "phi_sup": info["phi_swg"],
        "psi_swg": info["psi_sup"],
        "psi_sup": info["psi_swg"],
    }
    a, b = EnergyState()(obs, info), EnergyState()(obs, flipped)
    np.testing.assert_array_equal(a[[0, 1, 2, 3]], b[[2, 3, 0, 1]])


def test_missing_info_is_a_clear_error(samples):
    obs, info = samples[0]
    with pytest.raises(ConfigError, match="info"):
        EnergyState()(obs, None)
    with pytest.raises(ConfigError, match="energy"):
        EnergyState()(obs, {k: v for k, v in info.items() if k != "energy"})
    with pytest.raises(ConfigError, match="pr_dot"):
        StandardState()(obs, {k: v for k, v in info.items() if k != "pr_dot"})
