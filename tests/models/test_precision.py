"""Small predictive variances survive float32 (issue 11): Eq. (2.7) and moment matching
against independent float64 NumPy computations, on concentrated and on spread arm data."""

import jax
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.models import LGMFF, rollout

arm = load_module(TESTS / "models" / "arm_problem.py")
periodic_path, uniform_data = arm.periodic_path, arm.uniform_data
predictive_var64, rollout64 = arm.predictive_var64, arm.rollout64

REL, ABS, SMALL = 0.01, 1e-8, 1e-6  # the targets: 1 % where ≥ 1e-6, else 1e-8


def _concentrated_model():
    """M = 65 on 1,200 samples of one periodic path, at hyperparameters like a fit's
    (σ_n at its 1e-3 floor; s_f from 0.75 to 11 as the fit found them)."""
    X, Y = periodic_path(1200, noise=1e-4)
    return LGMFF.with_hyperparameters(
        X,
        Y,
        lengthscales=1.0,
        noise=1e-3,
        signal=np.array([0.75, 1.8, 0.8, 11.3, 1.0, 2.0]),
        num_frequencies=32,
        key=jax.random.key(1),
    )


def _float32(fn, *args):
    """Run ``fn`` the way users do, without jax_enable_x64 (the suite enables it)."""
    with jax.enable_x64(False):
        out = jax.tree.map(np.asarray, fn(*args))
    assert all(o.dtype == np.float32 for o in jax.tree.leaves(out))
    return out


def _check(v32, v64, what):
    v32, v64 = np.asarray(v32, np.float64), np.asarray(v64, np.float64)
    big = v64 >= SMALL
    rel = np.abs(v32 - v64)[big] / v64[big]
    abs_small = np.abs(v32 - v64)[~big]
    assert rel.size == 0 or rel.max() <= REL, f"{what}: max relative error {rel.max():.3g}"
    assert abs_small.size == 0 or abs_small.max() <= ABS, (
        f"{what}: max absolute error {abs_small.max():.3g} below {SMALL}"
    )
    return rel, abs_small


def test_predict_float32_keeps_tiny_variances_on_concentrated_data():
    model = _concentrated_model()
    Xt, _ = periodic_path(600, phase=0.37)
    _, v32 = _float32(model.predict, Xt)
    v64 = predictive_var64(model, Xt)
    assert v64.max() < SMALL  # the regime of the issue: every variance far below ‖A⁻¹‖
    _check(v32, v64, "predict")
    pos32, pos64 = np.asarray(v32)[:, :4].max(axis=1), v64[:, :4].max(axis=1)  # ‖Σ_p‖₂
    assert np.all(pos32 > 0), "a float32 variance was lost to cancellation and clamped to 0"
    np.testing.assert_allclose(pos32, pos64, rtol=REL)


def test_predict_float32_on_uniformly_spread_data():
    X, Y = uniform_data(1200, noise=1e-3)
    model = LGMFF.with_hyperparameters(
        X, Y, lengthscales=1.0, noise=1e-2, signal=1.0, num_frequencies=32, key=jax.random.key(1)
    )
    Xt, _ = uniform_data(400, seed=5)
    _, v32 = _float32(model.predict, Xt)
    rel, _ = _check(v32, predictive_var64(model, Xt), "predict")
    assert rel.size > 0.9 * np.asarray(v32).size  # most variances here are ≥ 1e-6


def test_moment_matched_rollout_variances_float32():
    model = _concentrated_model()
    Xt, _ = periodic_path(600, phase=0.37)
    for j in range(0, 597, 37):
        x0, controls = Xt[j, :6], Xt[j : j + 3, 6:]
        _, v32 = _float32(rollout, model, x0, np.zeros(6), controls)
        _, v64 = rollout64(model, x0, np.zeros(6), controls)
        _check(v32, v64, f"H = 3 rollout from path sample {j}")


@pytest.mark.parametrize("what", ["predict", "rollout"])
def test_float64_mode_is_exact_too(what):
    model = _concentrated_model()
    Xt, _ = periodic_path(60, phase=0.37)
    with jax.enable_x64(True):
        if what == "predict":
            got, want = model.predict(Xt)[1], predictive_var64(model, Xt)
        else:
            got = rollout(model, Xt[3, :6], np.zeros(6), Xt[3:6, 6:])[1]
            want = rollout64(model, Xt[3, :6], np.zeros(6), Xt[3:6, 6:])[1]
        assert np.asarray(got).dtype == np.float64
    np.testing.assert_allclose(np.asarray(got), want, rtol=1e-6)
