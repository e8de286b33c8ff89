"""Property tests (hypothesis) of the LGM-FF and its moment matching (issue 16).

Random shapes, scales over 16 decades, degenerate data (constant columns, repeated rows,
constant targets) and non-finite entries must give either a model whose every array and
prediction is finite with variances ≥ 0, or the project's own error, never NaN. Where the
answer is known independently it is checked: a zero-variance belief propagates to the
deterministic prediction (Eq. 2.14 reduces to Eq. 2.6-2.7), and prediction is unchanged by
rescaling the inputs (the model normalises them).
"""

from __future__ import annotations

import jax
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from trmbrl.errors import TrmbrlError
from trmbrl.models import LGMFF, FitOptions

PROPERTY = settings(max_examples=12, deadline=None, derandomize=True)
CHEAP = FitOptions(restarts=1, candidates=2, max_steps=10, escape=False)


@st.composite
def datasets(draw, allow_bad=True):
    n = draw(st.integers(2, 40))
    d = draw(st.integers(1, 2))
    din = d + draw(st.integers(0, 1))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    X = rng.normal(size=(n, din)) * 10.0 ** draw(st.integers(-8, 8))
    Y = np.sin(X[:, :d]) * 10.0 ** draw(st.integers(-8, 8))
    kind = draw(st.sampled_from(["plain", "constant column", "repeated rows", "constant y", "bad entry"]))
    if kind == "constant column":
        X[:, draw(st.integers(0, din - 1))] = draw(st.sampled_from([0.0, 3.5, -1e6]))
    elif kind == "repeated rows":
        X[:] = X[0]
        Y[:] = Y[0]
    elif kind == "constant y":
        Y[:] = 0.25
    elif kind == "bad entry" and allow_bad:
        target = X if draw(st.booleans()) else Y
        target[draw(st.integers(0, n - 1)), 0] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    return X, Y


def _assert_finite_model(model: LGMFF, X: np.ndarray):
    for name in ("weights", "weight_cov", "weight_root", "s_blocks", "W", "b", "noise_var"):
        assert np.all(np.isfinite(np.asarray(getattr(model.predictive, name)))), name
    mean, var = model.predict(X)
    assert np.all(np.isfinite(np.asarray(mean))) and np.all(np.asarray(var) >= 0)


@PROPERTY
@given(datasets())
def test_fit_gives_a_finite_model_or_our_error(data):
    X, Y = data
    try:
        model = LGMFF.fit(X, Y, num_frequencies=2, options=CHEAP)
    except TrmbrlError:
        assert not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))), "finite data must fit"
        return
    _assert_finite_model(model, X)
    updated = model.update(X[:1], Y[:1])  # the exact-update path sees the same data
    _assert_finite_model(updated, X)


@PROPERTY
@given(datasets(allow_bad=False), st.integers(-6, 6))
def test_prediction_does_not_depend_on_input_units(data, exponent):
    X, Y = data
    scale = np.ones(X.shape[1])
    scale[Y.shape[1] :] = 10.0**exponent  # rescale the control columns only: Y is unchanged
    a = LGMFF.fit(X, Y, num_frequencies=2, options=CHEAP)
    b = LGMFF.with_hyperparameters(
        X * scale,
        Y,
        lengthscales=np.asarray(a.lengthscales),
        noise=np.asarray(a.noise),
        signal=np.asarray(a.signal),
        num_frequencies=2,
    )
    with jax.enable_x64(True):
        ma, va = a.predict(np.asarray(X, np.float64))
        mb, vb = b.predict(np.asarray(X * scale, np.float64))
    tol = 1e-4 * (1.0 + np.abs(np.asarray(ma)).max())
    np.testing.assert_allclose(np.asarray(mb), np.asarray(ma), atol=tol)
    np.testing.assert_allclose(np.asarray(vb), np.asarray(va), atol=1e-4 * (1.0 + np.asarray(va).max()))


_MODEL = LGMFF.fit(
    np.random.default_rng(1).normal(size=(60, 3)),
    np.sin(np.random.default_rng(1).normal(size=(60, 3))[:, :2]),
    num_frequencies=3,
    options=CHEAP,
)


@PROPERTY
@given(
    st.lists(st.floats(-1e6, 1e6, allow_subnormal=False), min_size=2, max_size=2),
    st.lists(st.sampled_from([0.0, 1e-12, 1e-3, 1.0, 1e3, 1e12, 1e30]), min_size=2, max_size=2),
    st.floats(-1e3, 1e3, allow_subnormal=False),
)
def test_moment_matching_is_finite_for_any_valid_belief(mean, var, u):
    m, v = _MODEL.propagate(np.asarray(mean), np.asarray(var), np.asarray([u]))
    assert np.all(np.isfinite(np.asarray(m))) and np.all(np.isfinite(np.asarray(v)))
    assert np.all(np.asarray(v) >= 0)


@PROPERTY
@given(
    st.lists(st.floats(-5, 5, allow_subnormal=False), min_size=2, max_size=2),
    st.floats(-3, 3, allow_subnormal=False),
)
def test_a_certain_belief_propagates_to_the_prediction(mean, u):
    x = np.asarray([*mean, u])
    pm, pv = _MODEL.predict(x)
    m, v = _MODEL.propagate(np.asarray(mean), np.zeros(2), np.asarray([u]))
    np.testing.assert_allclose(np.asarray(m), np.asarray(pm), atol=1e-4)
    np.testing.assert_allclose(np.asarray(v), np.asarray(pv), atol=1e-4)


@PROPERTY
@given(
    st.sampled_from(["mean", "var", "u"]),
    st.sampled_from([np.nan, np.inf, -np.inf, -1.0]),
)
def test_an_invalid_belief_is_our_error(which, bad):
    args = {"mean": np.zeros(2), "var": np.zeros(2), "u": np.zeros(1)}
    if bad == -1.0 and which != "var":
        return  # a negative mean or control is valid
    args[which] = args[which].copy()
    args[which][0] = bad
    try:
        _MODEL.propagate(args["mean"], args["var"], args["u"])
    except TrmbrlError:
        return
    raise AssertionError(f"{which}[0] = {bad} was accepted")
