"""Property tests (hypothesis) of the control spaces, Eq. 3.5-3.7 and Eq. 4.32 (issue 16).

Random shapes, scales, degenerate settings and non-finite entries must give either finite
bounds inside U or the project's own errors, never NaN and never a silently clamped index.
Finite cases are checked against Eq. 3.5-3.7 written out again in NumPy.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from trmbrl.errors import ConfigError, ShapeError, TrmbrlError
from trmbrl.planning import Box, EnergyStateAware, LinearChanging, UncertaintyAware

# Derandomized: `make test` stays reproducible; every example is still a fresh shape/scale.
PROPERTY = settings(max_examples=25, deadline=None, derandomize=True)
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=64)


@st.composite
def boxes(draw, size=None):
    u = size or draw(st.integers(1, 4))
    scale = 10.0 ** draw(st.integers(-6, 6))
    # Multiples of 1e-3: no subnormals, which XLA on CPU flushes to zero.
    lo = draw(arrays(np.float64, u, elements=st.integers(-1000, 1000))) * 1e-3 * scale
    width = draw(arrays(np.float64, u, elements=st.integers(1, 2000))) * 1e-3 * scale
    return lo, lo + width


@st.composite
def uncertainty_spaces(draw):
    lo, hi = draw(boxes())
    u = lo.shape[0]
    d = draw(st.integers(u, 7))
    vel = tuple(draw(st.permutations(range(d)))[:u])
    pos = tuple(draw(st.lists(st.integers(0, d - 1), min_size=1, max_size=d, unique=True)))
    params = dict(
        alpha_s=draw(st.sampled_from([0.0, 1.0, math.exp(6), math.exp(12)])),
        alpha_t=draw(st.sampled_from([0.0, 1.0, math.exp(6)])),
        beta_s=draw(st.floats(1e-3, 0.999)),
        gamma_t=draw(st.floats(0.0, 10.0)),
    )
    space = UncertaintyAware.create(lo, hi, position_indices=pos, velocity_indices=vel, **params)
    return space, d, lo, hi, pos, vel, params


def reference_bounds(s, lo, hi, pos, vel, alpha_s, alpha_t, beta_s, gamma_t):
    """Eq. 3.5-3.7 with clipping into U, in float64 NumPy."""
    d = s.shape[0] // 2
    norm = np.linalg.norm(s[d + np.asarray(pos)])
    k_s = (1 - beta_s) * np.exp(-alpha_s * norm) + beta_s
    k_t = (1 - np.exp(-alpha_t * norm)) * gamma_t * s[np.asarray(vel)]
    return np.clip(k_s * lo - k_t, lo, hi), np.clip(k_s * hi - k_t, lo, hi), k_s


def assert_inside(b, lo, hi, finite_k_t=True):
    blo, bhi = np.asarray(b.lo), np.asarray(b.hi)
    assert np.all(np.isfinite(blo)) and np.all(np.isfinite(bhi)), (blo, bhi)
    assert np.all(lo <= blo) and np.all(blo <= bhi) and np.all(bhi <= hi), (lo, blo, bhi, hi)
    assert np.isfinite(np.asarray(b.k_s))
    k_t = np.asarray(b.k_t)
    # γ_t μ_ṗ overflows for |μ_ṗ| near 1e308: K_t is then ±inf (the bounds stay finite).
    assert np.all(np.isfinite(k_t)) if finite_k_t else not np.any(np.isnan(k_t)), k_t


@PROPERTY
@given(uncertainty_spaces(), st.data())
def test_uncertainty_aware_matches_eq_3_5_to_3_7_on_finite_states(case, data):
    space, d, lo, hi, pos, vel, params = case
    mu = data.draw(arrays(np.float64, d, elements=st.floats(-1e3, 1e3)))
    var = data.draw(arrays(np.float64, d, elements=st.floats(0, 1e3)))
    s = np.concatenate([mu, var])
    b = space.bounds(jnp.asarray(s))
    ref_lo, ref_hi, ref_ks = reference_bounds(s, lo, hi, pos, vel, **params)
    np.testing.assert_allclose(np.asarray(b.lo), ref_lo, rtol=1e-9, atol=1e-12 * np.abs(lo).max())
    np.testing.assert_allclose(np.asarray(b.hi), ref_hi, rtol=1e-9, atol=1e-12 * np.abs(hi).max())
    np.testing.assert_allclose(float(b.k_s), ref_ks, rtol=1e-12)
    assert params["beta_s"] - 1e-12 <= float(b.k_s) <= 1 + 1e-12  # A1-A3
    assert_inside(b, lo, hi)


@PROPERTY
@given(uncertainty_spaces(), st.data())
def test_non_finite_or_huge_states_give_finite_bounds_inside_u(case, data):
    space, d, lo, hi, *_ = case
    s = data.draw(arrays(np.float64, 2 * d, elements=ANY_FLOAT))
    assert_inside(space.bounds(jnp.asarray(s)), lo, hi, finite_k_t=False)


@settings(PROPERTY, max_examples=10)  # each example compiles once under jit
@given(uncertainty_spaces(), st.integers(0, 3), st.booleans())
def test_indices_past_the_state_are_refused_not_clamped(case, short, use_jit):
    space, d, *_ = case
    need = 1 + max(max(space.position_indices), max(space.velocity_indices))
    small = need - 1 - short
    assume(small >= 1)
    s = jnp.zeros(2 * small)
    bounds = jax.jit(space.bounds) if use_jit else space.bounds
    with pytest.raises(ConfigError, match="index past the state's D"):
        bounds(s)
    with pytest.raises(ShapeError, match="even length"):
        space.bounds(jnp.zeros(2 * d + 1))


def test_the_issues_out_of_range_example_is_refused():
    space = UncertaintyAware.create(
        -1.0, 1.0, alpha_s=1.0, alpha_t=1.0, position_indices=(5,), velocity_indices=(7,)
    )
    with pytest.raises(ConfigError, match=r"_indices=\([57],\) index past the state.s D = 2"):
        space.bounds(jnp.array([0.1, 0.2, 0.3, 0.4]))


@PROPERTY
@given(boxes(), st.data())
def test_box_built_directly_is_validated_like_create(bounds_, data):
    lo, hi = bounds_
    box = Box(jnp.asarray(lo), jnp.asarray(hi))
    np.testing.assert_array_equal(np.asarray(box.bounds(None).lo), lo)
    i = data.draw(st.integers(0, lo.shape[0] - 1))
    bad = hi.copy()
    bad[i] = data.draw(st.sampled_from([lo[i], lo[i] - 1.0, np.nan, -np.inf]))
    with pytest.raises(ConfigError):
        Box(jnp.asarray(lo), jnp.asarray(bad))
    with pytest.raises(ConfigError):
        Box(jnp.asarray(lo), jnp.asarray(np.append(hi, 1e9)))
    # JAX still rebuilds the pytree inside jit and from placeholders.
    out = jax.jit(lambda b: b)(box)
    np.testing.assert_array_equal(np.asarray(out.u_max), hi)
    assert jax.tree.structure(box).unflatten([object(), object()]) is not None


@PROPERTY
@given(uncertainty_spaces(), st.floats(1, 1e9), st.floats(1, 1e9))
def test_linear_changing_widens_with_more_samples(case, n1, n2):
    _, d, lo, hi, _, vel, params = case
    space = LinearChanging.create(lo, hi, velocity_indices=vel, **params)
    s = jnp.zeros(2 * d)
    small, large = sorted([n1, n2])
    b_small, b_large = space.for_trial(small).bounds(s), space.for_trial(large).bounds(s)
    assert_inside(b_small, lo, hi)
    assert np.all(np.asarray(b_large.hi) >= np.asarray(b_small.hi) - 1e-12 * np.abs(hi))
    assert float(b_large.k_s) >= float(b_small.k_s) - 1e-15


@PROPERTY
@given(boxes(), st.data())
def test_energy_state_aware_stays_inside_u_for_any_theoretical_control(bounds_, data):
    lo, hi = bounds_
    u = lo.shape[0]
    delta = data.draw(arrays(np.float64, u, elements=st.floats(1e-6, 10))) * (hi - lo)
    u_star = data.draw(arrays(np.float64, u, elements=ANY_FLOAT))
    space = EnergyStateAware.create(lo, hi, delta=delta, theoretical=lambda s: jnp.asarray(u_star))
    b = space.bounds(jnp.zeros(4))
    assert_inside(b, lo, hi)
    # (u* + δ) - (u* - δ) = 2δ up to rounding at the scale of the operands (u*, U's bounds)
    eps = np.finfo(np.asarray(b.hi).dtype).eps
    # a non-finite u* is replaced by the middle of U (bounded by U's scale): a NaN scale
    # made the check fail for a correct space
    finite_u_star = np.where(np.isfinite(u_star), np.abs(u_star), 0.0)
    scale = np.maximum.reduce([finite_u_star, np.abs(lo), np.abs(hi), delta])
    assert np.all(np.asarray(b.hi) - np.asarray(b.lo) <= 2 * delta + 4 * eps * scale)


def test_energy_state_aware_without_a_finite_u_star_centres_on_the_middle_of_u():
    """The case Hypothesis found in a fresh clone: u* = NaN in U = [0, 1 mm], δ = 1 mm."""
    lo, hi, delta = np.array([0.0, -2.0]), np.array([1e-3, 2.0]), np.array([1e-3, 0.5])
    u_star = np.array([np.nan, np.inf])
    space = EnergyStateAware.create(lo, hi, delta=delta, theoretical=lambda s: jnp.asarray(u_star))
    b = space.bounds(jnp.zeros(4))
    np.testing.assert_allclose(np.asarray(b.lo), [0.0, -0.5])
    np.testing.assert_allclose(np.asarray(b.hi), [1e-3, 0.5])


BAD_NUMBERS = st.sampled_from([math.nan, math.inf, -math.inf, -1.0])


@PROPERTY
@given(BAD_NUMBERS, st.sampled_from(["alpha_s", "alpha_t", "gamma_t", "beta_s", "u_max"]))
def test_non_finite_or_negative_settings_are_config_errors(bad, name):
    kwargs = dict(alpha_s=1.0, alpha_t=1.0, beta_s=0.3, gamma_t=0.2)
    u_max = 1.0
    if name == "u_max":
        u_max = bad
    else:
        kwargs[name] = bad
    with pytest.raises(ConfigError):
        UncertaintyAware.create(-1.0, u_max, position_indices=(0,), velocity_indices=(1,), **kwargs)
    with pytest.raises(TrmbrlError):
        LinearChanging.create(-1.0, 1.0, velocity_indices=(1,), num_samples=bad, alpha_s=1.0, alpha_t=1.0)
