"""Control spaces against the thesis' requirements A1-A4 (K_s) and B1-B4 (K_t), §3.2.2."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trmbrl.errors import ConfigError
from trmbrl.planning import Box, EnergyStateAware, LinearChanging, UncertaintyAware

# State layout of the toy arm (Eq. 3.8): μ = [sin q0, sin q1, cos q0, cos q1, dq0, dq1].
D = 6
POS, VEL = (0, 1, 2, 3), (4, 5)


def state(pos_var=0.0, vel=(0.0, 0.0)):
    mu = np.array([0.1, 0.2, 0.9, 0.8, *vel])
    var = np.zeros(D)
    var[list(POS)] = pos_var
    var[list(VEL)] = 0.5  # velocity variance must not matter (only Σ_p is read)
    return jnp.asarray(np.concatenate([mu, var]))


def ua(alpha_s=math.exp(6), alpha_t=math.exp(6), beta_s=0.3, gamma_t=0.2, clip=False):
    return UncertaintyAware.create(
        -0.2,
        0.2,
        alpha_s=alpha_s,
        alpha_t=alpha_t,
        beta_s=beta_s,
        gamma_t=gamma_t,
        position_indices=POS,
        velocity_indices=VEL,
        clip=clip,
    )


def test_factors_match_eq_3_6_and_3_7_computed_by_hand():
    s = state(pos_var=1e-3, vel=(0.5, -1.0))
    norm = math.sqrt(4 * 1e-6)  # ‖Σ_p‖₂ of four equal variances
    k_s = 0.7 * math.exp(-math.exp(6) * norm) + 0.3
    k_t = (1 - math.exp(-math.exp(6) * norm)) * 0.2 * np.array([0.5, -1.0])
    f = ua().bounds(s)
    np.testing.assert_allclose(f.k_s, k_s, rtol=1e-12)
    np.testing.assert_allclose(f.k_t, k_t, rtol=1e-12)
    lo, hi, _, _ = ua().bounds(s)
    np.testing.assert_allclose(lo, -0.2 * k_s - k_t, rtol=1e-12)
    np.testing.assert_allclose(hi, 0.2 * k_s - k_t, rtol=1e-12)


def test_a1_ks_decreases_with_uncertainty():
    ks = [float(ua().bounds(state(v)).k_s) for v in np.geomspace(1e-6, 1e-1, 12)]
    assert all(b < a for a, b in zip(ks, ks[1:]))


@pytest.mark.parametrize("beta_s", [0.05, 0.3, 0.9])
def test_a2_ks_in_zero_one(beta_s):
    for v in [0.0, 1e-4, 1.0, 1e6]:
        k = float(ua(beta_s=beta_s).bounds(state(v)).k_s)
        assert 0.0 < k <= 1.0
        assert k >= beta_s - 1e-15


def test_a2_rejects_beta_s_that_allows_an_empty_space():
    with pytest.raises(ConfigError, match="beta_s"):
        ua(beta_s=0.0)
    with pytest.raises(ConfigError, match="beta_s"):
        ua(beta_s=1.0)


def test_a3_ks_returns_to_one_at_low_uncertainty():
    assert float(ua().bounds(state(0.0)).k_s) == 1.0
    assert abs(float(ua().bounds(state(1e-12)).k_s) - 1.0) < 1e-8


def test_a4_alpha_s_adjusts_sensitivity():
    s = state(1e-4)
    ks = [float(ua(alpha_s=a).bounds(s).k_s) for a in (0.0, math.exp(3), math.exp(6), math.exp(9))]
    assert ks[0] == 1.0  # α_s = 0 is the fixed baseline
    assert all(b < a for a, b in zip(ks, ks[1:]))


def test_b1_kt_grows_with_velocity_under_high_uncertainty():
    hi_unc = 1e-2
    kts = [float(ua().bounds(state(hi_unc, (v, 0.0))).k_t[0]) for v in (0.0, 0.5, 1.0, 2.0)]
    assert kts[0] == 0.0 and all(b > a for a, b in zip(kts, kts[1:]))
    # and it opposes the velocity: the space translates towards braking
    lo, hi, _, _ = ua().bounds(state(hi_unc, (1.0, -1.0)))
    assert float(hi[0] + lo[0]) < 0 < float(hi[1] + lo[1])


def test_b2_kt_is_zero_at_low_uncertainty_even_at_high_velocity():
    f = ua().bounds(state(0.0, (3.0, -3.0)))
    np.testing.assert_array_equal(f.k_t, np.zeros(2))
    lo, hi, _, _ = ua().bounds(state(0.0, (3.0, -3.0)))
    np.testing.assert_allclose(lo, [-0.2, -0.2])
    np.testing.assert_allclose(hi, [0.2, 0.2])


def test_b3_alpha_t_adjusts_uncertainty_sensitivity_of_kt():
    s = state(1e-4, (1.0, 1.0))
    kts = [float(ua(alpha_t=a).bounds(s).k_t[0]) for a in (0.0, math.exp(3), math.exp(6))]
    assert kts[0] == 0.0 and kts[0] < kts[1] < kts[2]


def test_b4_gamma_t_adjusts_velocity_sensitivity_of_kt():
    s = state(1e-2, (1.0, 1.0))
    kts = [float(ua(gamma_t=g).bounds(s).k_t[0]) for g in (0.0, 0.1, 0.2)]
    assert kts[0] == 0.0 and kts[0] < kts[1] < kts[2]
    np.testing.assert_allclose(kts[2], 2 * kts[1])


def test_clip_keeps_the_space_inside_u_and_nonempty():
    space = ua(clip=True)
    for v in [0.0, 1e-4, 1e-2, 1.0]:
        for vel in [(-5.0, 5.0), (0.3, 0.0), (10.0, 10.0)]:
            lo, hi, _, _ = space.bounds(state(v, vel))
            assert np.all(np.asarray(lo) >= -0.2) and np.all(np.asarray(hi) <= 0.2)
            assert np.all(np.asarray(lo) <= np.asarray(hi))


def test_linear_changing_replaces_uncertainty_by_one_over_n():
    lc = LinearChanging.create(
        -0.2, 0.2, alpha_s=math.exp(6), alpha_t=math.exp(6), velocity_indices=VEL, num_samples=1000
    )
    s = state(0.5, (1.0, -1.0))  # position variance must be ignored
    measure = 1.0 / 1000
    k_s = 0.7 * math.exp(-math.exp(6) * measure) + 0.3
    np.testing.assert_allclose(lc.bounds(s).k_s, k_s, rtol=1e-12)
    np.testing.assert_allclose(lc.bounds(state(0.0, (1.0, -1.0))).k_s, k_s, rtol=1e-12)
    # more samples -> a wider space, approaching U
    widths = [
        float(lc.with_num_samples(n).bounds(s).hi[0] - lc.with_num_samples(n).bounds(s).lo[0])
        for n in (100, 1000, 10000, 10**7)
    ]
    assert all(b > a for a, b in zip(widths, widths[1:]))
    np.testing.assert_allclose(widths[-1], 0.4, rtol=1e-3)


def test_linear_changing_sample_count_is_a_leaf():
    lc = LinearChanging.create(-0.2, 0.2, alpha_s=1.0, alpha_t=1.0, velocity_indices=VEL)
    f = jax.jit(lambda sp, s: sp.bounds(s).lo)
    f(lc.with_num_samples(10), state())
    n0 = f._cache_size()
    f(lc.with_num_samples(500), state())
    assert f._cache_size() == n0


def test_energy_state_aware_is_u_star_plus_minus_delta_inside_u():
    def u_star(s):  # any task-supplied u*(s)
        return jnp.stack([s[4] * 2.0, -s[5]])

    sp = EnergyStateAware.create(-6.0, 6.0, delta=1.2, theoretical=u_star)
    lo, hi, _, _ = sp.bounds(state(0.0, (1.0, 0.5)))
    np.testing.assert_allclose(lo, [2.0 - 1.2, -0.5 - 1.2])
    np.testing.assert_allclose(hi, [2.0 + 1.2, -0.5 + 1.2])
    lo, hi, _, _ = sp.bounds(state(0.0, (5.0, 0.5)))  # u* = 10 is outside U: u* clipped first
    np.testing.assert_allclose([lo[0], hi[0]], [6.0 - 1.2, 6.0])


def test_box_is_state_independent():
    b = Box.create([-1.0, -2.0], [1.0, 2.0])
    lo, hi, _, _ = b.bounds(state(1.0, (3.0, 3.0)))
    np.testing.assert_array_equal(lo, [-1.0, -2.0])
    np.testing.assert_array_equal(hi, [1.0, 2.0])


def test_bad_configs_name_the_value():
    with pytest.raises(ConfigError, match="u_min < u_max"):
        Box.create(0.2, -0.2)
    with pytest.raises(ConfigError, match="alpha_s"):
        ua(alpha_s=-1.0)
    with pytest.raises(ConfigError, match="velocity_indices"):
        UncertaintyAware.create(
            [-0.2] * 2, [0.2] * 2, alpha_s=1, alpha_t=1, position_indices=POS, velocity_indices=(4,)
        )
    with pytest.raises(ConfigError, match="delta"):
        EnergyStateAware.create(-1, 1, delta=0.0, theoretical=lambda s: s[:1])
