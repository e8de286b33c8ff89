"""LGM-FF (Eq. 2.5-2.9): fit quality, exact-GP limit, updates, persistence, bad input."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.errors import (
    InsufficientDataError,
    InvalidBeliefError,
    ModelFileError,
    NonFiniteError,
    ShapeError,
    TrmbrlError,
)
from trmbrl.models import LGMFF, FitOptions

helpers = load_module(TESTS / "models" / "helpers.py")

FAST = FitOptions(restarts=2, max_steps=60)


def _toy_data(n, seed=0, noise=0.02):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 3))  # 2 states + 1 control
    Y = np.stack([np.sin(2 * X[:, 0]) + 0.5 * X[:, 2], 0.8 * X[:, 1] + 0.3 * X[:, 0] ** 2], 1)
    return X, Y + noise * rng.normal(size=Y.shape)


@pytest.mark.parametrize("shared", [False, True])
def test_fit_predicts_held_out_data_and_beats_default_evidence(shared):
    X, Y = _toy_data(300)
    model = LGMFF.fit(X, Y, num_frequencies=24, key=jax.random.key(0), shared_features=shared, options=FAST)
    Xt, Yt = _toy_data(200, seed=1, noise=0.0)
    mean, var = model.predict(Xt)
    rmse = np.sqrt(np.mean((np.asarray(mean) - Yt) ** 2, axis=0))
    assert np.all(rmse < 0.08), rmse
    assert np.all(np.asarray(var) >= 0)
    # the evidence optimum is no worse than the default initialisation
    default = LGMFF.with_hyperparameters(
        X,
        Y,
        lengthscales=1.0,
        noise=0.1,
        signal=1.0,
        num_frequencies=24,
        key=jax.random.key(0),
        shared_features=shared,
    )
    rmse_default = np.sqrt(np.mean((np.asarray(default.predict(Xt)[0]) - Yt) ** 2, axis=0))
    assert np.mean(rmse) < np.mean(rmse_default)


def test_delta_targets_predict_next_state():
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, size=(200, 3))
    Y = X[:, :2] + 0.1 * np.stack([np.sin(3 * X[:, 0]), X[:, 2]], 1)
    model = LGMFF.fit(X, Y, num_frequencies=16, delta_targets=True, options=FAST)
    mean, _ = model.predict(X[:20])
    np.testing.assert_allclose(mean, Y[:20], atol=0.01)


def _exact_gp(model, X, Y, Xs):
    """Exact GP with the model's hyperparameters: kernel s_f²(1 + k_SE) on normalised data."""
    xn = (X - model.x_mean) / model.x_std
    xs = (Xs - model.x_mean) / model.x_std
    yn = (Y - model.y_mean) / model.y_std
    ls = np.asarray(model.lengthscales[0])
    sf2, sn2 = float(model.signal[0]) ** 2, float(model.noise[0]) ** 2

    def k(a, b):
        d = (a[:, None, :] - b[None, :, :]) / ls
        return sf2 * (1.0 + np.exp(-0.5 * np.sum(d * d, -1)))

    K = k(xn, xn) + sn2 * np.eye(len(xn))
    Ks = k(xs, xn)
    mean = Ks @ np.linalg.solve(K, yn[:, 0])
    var = sf2 * 2.0 - np.einsum("ij,ji->i", Ks, np.linalg.solve(K, Ks.T))
    return model.y_mean[0] + model.y_std[0] * mean, model.y_std[0] ** 2 * var


def test_prediction_approaches_exact_gp_as_features_grow():
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(40, 2))
    Y = np.sin(2 * X[:, :1]) * np.cos(X[:, 1:])
    Xs = rng.uniform(-2, 2, size=(50, 2))
    errors, var_errors = {}, {}
    for n in (8, 64, 512):
        errs, verrs = [], []
        for seed in range(4):
            model = LGMFF.with_hyperparameters(
                X,
                Y,
                lengthscales=[0.8, 1.2],
                noise=0.1,
                signal=1.0,
                num_frequencies=n,
                key=jax.random.key(seed),
            )
            gp_mean, gp_var = _exact_gp(model, X, Y, Xs)
            mean, var = model.predict(Xs)
            errs.append(np.sqrt(np.mean((np.asarray(mean)[:, 0] - gp_mean) ** 2)))
            verrs.append(np.sqrt(np.mean((np.asarray(var)[:, 0] - gp_var) ** 2)))
        errors[n], var_errors[n] = float(np.mean(errs)), float(np.mean(verrs))
    assert errors[512] < errors[64] < errors[8], errors
    assert errors[512] < 0.25 * errors[8], errors
    # Monte Carlo features converge like n^{-1/2}: 8 -> 512 should gain about 8x
    assert errors[512] < 0.1 * np.std(Y), errors
    assert var_errors[512] < var_errors[8], var_errors


@pytest.mark.parametrize("shared,delta", [(False, False), (True, True)])
def test_update_equals_refit_at_fixed_hyperparameters(shared, delta):
    model = helpers.random_model(3, 1, shared=shared, delta=delta, seed=1, num_samples=30)
    rng = np.random.default_rng(9)
    X2 = rng.normal(size=(25, 4))
    Y2 = np.tanh(X2[:, :3]) + 0.1 * X2[:, 3:]
    updated = model.update(X2, Y2)
    # rebuild the original data from the same generator as helpers.random_model
    r = np.random.default_rng(1)
    Xa = r.normal(size=(30, 4)) * r.uniform(0.5, 2.0, size=4)
    A = r.normal(size=(4, 3)) / np.sqrt(4)
    Ya = np.sin(Xa @ A) + 0.3 * Xa[:, :3] + 0.05 * r.normal(size=(30, 3))
    refit = model.refit_posterior(np.vstack([Xa, X2]), np.vstack([Ya, Y2]))
    for name in ("weights", "weight_cov", "s_blocks"):
        np.testing.assert_allclose(
            getattr(updated.predictive, name), getattr(refit.predictive, name), rtol=1e-8, atol=1e-10
        )
    assert float(updated.count) == 55.0
    xq = rng.normal(size=(5, 4))
    np.testing.assert_allclose(updated.predict(xq)[0], refit.predict(xq)[0], rtol=1e-9)


def test_save_load_round_trips_bit_for_bit(tmp_path):
    X, Y = _toy_data(80)
    model = LGMFF.fit(
        X, Y, num_frequencies=8, delta_targets=True, options=FitOptions(restarts=1, max_steps=10)
    )
    path = tmp_path / "model.npz"
    model.save(path)
    loaded = LGMFF.load(path)
    assert (loaded.state_dim, loaded.control_dim, loaded.shared, loaded.delta) == (2, 1, False, True)
    for a, b in zip(jax.tree.leaves(model), jax.tree.leaves(loaded)):
        assert np.asarray(a).dtype == np.asarray(b).dtype
        assert np.array_equal(np.asarray(a), np.asarray(b))
    m0, v0 = model.propagate(jnp.zeros(2), jnp.full(2, 0.1), jnp.zeros(1))
    m1, v1 = loaded.propagate(jnp.zeros(2), jnp.full(2, 0.1), jnp.zeros(1))
    assert np.array_equal(m0, m1) and np.array_equal(v0, v1)


def test_load_rejects_corrupt_and_non_finite_files(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(ModelFileError, match="not a readable"):
        LGMFF.load(bad)
    with pytest.raises(ModelFileError, match="does not exist"):
        LGMFF.load(tmp_path / "missing.npz")
    model = helpers.random_model(2, 1, seed=0)
    good = tmp_path / "m.npz"
    model.save(good)
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["predictive.weights"] = arrays["predictive.weights"].copy()
    arrays["predictive.weights"][0, 0] = np.nan
    np.savez(tmp_path / "nan.npz", **arrays)
    with pytest.raises(ModelFileError, match="predictive.weights"):
        LGMFF.load(tmp_path / "nan.npz")
    del arrays["gram"]
    np.savez(tmp_path / "missing_field.npz", **arrays)
    with pytest.raises(ModelFileError, match="gram"):
        LGMFF.load(tmp_path / "missing_field.npz")


def test_bad_input_raises_named_errors():
    X, Y = _toy_data(20)
    Xn = X.copy()
    Xn[3, 1] = np.nan
    with pytest.raises(NonFiniteError, match=r"X\[3, 1\] is nan"):
        LGMFF.fit(Xn, Y)
    Yi = Y.copy()
    Yi[0, 0] = np.inf
    with pytest.raises(NonFiniteError, match=r"Y\[0, 0\] is inf"):
        LGMFF.fit(X, Yi)
    with pytest.raises(ShapeError, match="same number of rows"):
        LGMFF.fit(X, Y[:-1])
    with pytest.raises(ShapeError, match="ndim"):
        LGMFF.fit(X[:, 0], Y)
    with pytest.raises(InsufficientDataError, match="N = 1"):
        LGMFF.fit(X[:1], Y[:1])
    model = helpers.random_model(2, 1, seed=0)
    with pytest.raises(InvalidBeliefError, match=r"var\[1\] = -0.1"):
        model.propagate(jnp.zeros(2), jnp.asarray([0.1, -0.1]), jnp.zeros(1))
    with pytest.raises(InvalidBeliefError, match="var"):
        model.propagate(jnp.zeros(2), jnp.asarray([np.nan, 0.1]), jnp.zeros(1))
    with pytest.raises(ShapeError, match=r"u must have shape \(1,\)"):
        model.propagate(jnp.zeros(2), jnp.zeros(2), jnp.zeros(2))
    with pytest.raises(ShapeError, match="x must have shape"):
        model.predict(np.zeros(5))
    with pytest.raises(ShapeError, match="expected X"):
        model.update(np.zeros((3, 4)), np.zeros((3, 2)))
    assert issubclass(NonFiniteError, TrmbrlError)


@pytest.mark.parametrize("case", ["duplicates", "constant_output", "fewer_samples_than_features"])
def test_ill_conditioned_data_fits_without_nan(case):
    rng = np.random.default_rng(0)
    if case == "duplicates":
        X = np.repeat(rng.normal(size=(3, 3)), 40, axis=0)
        Y = np.repeat(rng.normal(size=(3, 2)), 40, axis=0)
    elif case == "constant_output":
        X = rng.normal(size=(50, 3))
        Y = np.stack([np.full(50, 2.5), np.sin(X[:, 0])], 1)
    else:
        X = rng.normal(size=(5, 3))
        Y = rng.normal(size=(5, 2))
    model = LGMFF.fit(X, Y, num_frequencies=32, options=FitOptions(restarts=2, max_steps=40))
    assert all(np.all(np.isfinite(np.asarray(leaf))) for leaf in jax.tree.leaves(model))
    mean, var = model.propagate(jnp.asarray(X[0, :2]), jnp.full(2, 0.05), jnp.asarray(X[0, 2:]))
    assert np.all(np.isfinite(mean)) and np.all(np.isfinite(var)) and np.all(var >= 0)
    if case == "constant_output":
        np.testing.assert_allclose(model.predict(X[:5])[0][:, 0], 2.5, atol=1e-6)


def test_fit_in_float32_default_process_stays_float64():
    """Users run without jax_enable_x64; fitting must still be float64 end to end."""
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent("""
        import jax, numpy as np
        from trmbrl.models import LGMFF, FitOptions
        assert not jax.config.jax_enable_x64
        rng = np.random.default_rng(0)
        X = rng.normal(size=(300, 5)); Y = np.sin(X[:, :3])
        m = LGMFF.fit(X, Y, num_frequencies=8, options=FitOptions(restarts=2, max_steps=20))
        assert m.gram.dtype == np.float64 and m.predictive.weights.dtype == np.float64
        mean, var = m.propagate(X[0, :3], np.full(3, 0.01), X[0, 3:])
        assert mean.dtype == np.float32 and np.all(np.isfinite(var))
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-2000:]


def test_warm_start_from_previous_model():
    X, Y = _toy_data(200)
    first = LGMFF.fit(X, Y, num_frequencies=16, options=FAST)
    X2, Y2 = _toy_data(260, seed=5)
    warm = LGMFF.fit(
        X2, Y2, num_frequencies=16, options=FitOptions(restarts=1, candidates=1, max_steps=5), init=first
    )
    cold = LGMFF.fit(X2, Y2, num_frequencies=16, options=FitOptions(restarts=1, candidates=1, max_steps=5))
    Xt, Yt = _toy_data(200, seed=6, noise=0.0)
    err = lambda m: np.sqrt(np.mean((np.asarray(m.predict(Xt)[0]) - Yt) ** 2))  # noqa: E731
    assert err(warm) < err(cold)  # five steps from a good start beat five from the default
    with pytest.raises(ShapeError, match="init model"):
        LGMFF.fit(X2, Y2, num_frequencies=16, shared_features=True, init=first)


def test_load_rebuilds_weight_root_of_older_files(tmp_path):
    """Files written before Predictive.weight_root existed load with it rebuilt."""
    model = helpers.random_model(2, 1, seed=3)
    model.save(tmp_path / "new.npz")
    with np.load(tmp_path / "new.npz") as data:
        old = {k: data[k] for k in data.files if k not in ("predictive.weight_root",)}
    header = json.loads(str(old["header"]))
    del header["digest"]  # older files had neither weight_root nor a digest
    old["header"] = np.array(json.dumps(header))
    np.savez(tmp_path / "old.npz", **old)
    loaded = LGMFF.load(tmp_path / "old.npz")
    for name in ("weight_root",):
        np.testing.assert_allclose(
            getattr(loaded.predictive, name), getattr(model.predictive, name), rtol=1e-12, atol=1e-14
        )
