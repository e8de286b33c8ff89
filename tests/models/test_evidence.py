"""The Woodbury-form evidence (§2.1.3) against the dense N×N Gaussian log-density, and its
hand-written gradients against central finite differences."""

import jax
import jax.numpy as jnp
import numpy as np
import scipy.stats

from trmbrl.models.evidence import (
    HyperBounds,
    constrain,
    feature_statistics,
    features_normalised,
    neg_log_evidence,
    per_output_objective,
    unconstrain,
)


def _data(n=30, din=3, nf=8, seed=0):
    rng = np.random.default_rng(seed)
    xn = rng.normal(size=(n, din))
    y = np.sin(xn[:, 0]) + 0.1 * rng.normal(size=n)
    omega = rng.normal(size=(nf, din))
    return xn, y, omega


def test_woodbury_evidence_equals_dense_gaussian_log_density():
    xn, y, omega = _data()
    ls, noise, signal = np.array([0.7, 1.3, 2.0]), 0.2, 1.5
    phi = np.asarray(features_normalised(jnp.asarray(xn), jnp.asarray(omega), jnp.asarray(ls)))
    K = signal**2 * phi @ phi.T + noise**2 * np.eye(len(y))
    dense = -scipy.stats.multivariate_normal(np.zeros(len(y)), K).logpdf(y)
    woodbury = neg_log_evidence(
        jnp.asarray(phi.T @ phi),
        jnp.asarray(phi.T @ y),
        jnp.asarray(y @ y),
        jnp.asarray(float(len(y))),
        jnp.asarray(noise),
        jnp.asarray(signal),
    )
    np.testing.assert_allclose(float(woodbury), dense, rtol=1e-10)


def test_evidence_gradient_matches_central_differences():
    xn, y, omega = _data(seed=1)
    bounds = HyperBounds()
    mask = np.ones(len(y))
    mask[-4:] = 0.0  # padded rows must not contribute
    raw = unconstrain(
        {"lengthscales": jnp.asarray([0.7, 1.3, 2.0]), "noise": jnp.asarray(0.2), "signal": jnp.asarray(1.5)},
        bounds,
    )
    args = (jnp.asarray(xn), jnp.asarray(y), jnp.asarray(mask), jnp.asarray(omega), bounds)
    f = jax.jit(lambda r: per_output_objective(r, *args))
    grad = jax.grad(f)(raw)
    eps = 1e-6
    for name in ("lengthscales", "noise", "signal"):
        base = np.atleast_1d(np.asarray(raw[name], dtype=np.float64))
        for j in range(base.size):
            hi, lo = base.copy(), base.copy()
            hi[j] += eps
            lo[j] -= eps
            r_hi = dict(raw, **{name: jnp.asarray(hi.reshape(np.shape(raw[name])))})
            r_lo = dict(raw, **{name: jnp.asarray(lo.reshape(np.shape(raw[name])))})
            fd = (float(f(r_hi)) - float(f(r_lo))) / (2 * eps)
            g = np.atleast_1d(np.asarray(grad[name]))[j]
            np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-8)
    # the mask makes the padded rows irrelevant
    full = per_output_objective(
        raw, jnp.asarray(xn[:-4]), jnp.asarray(y[:-4]), jnp.ones(len(y) - 4), jnp.asarray(omega), bounds
    )
    np.testing.assert_allclose(float(f(raw)), float(full), rtol=1e-12)


def test_feature_statistics_vjp_matches_autodiff():
    xn, y, omega = _data(seed=2)
    Y = jnp.asarray(np.stack([y, y**2], 1))
    mask = jnp.asarray((np.arange(len(y)) % 5 != 0).astype(float))
    rng = np.random.default_rng(0)
    Wg, Wb = jnp.asarray(rng.normal(size=(17, 17))), jnp.asarray(rng.normal(size=(17, 2)))
    ls = jnp.asarray([0.5, 1.0, 3.0])

    def custom(lv):
        G, B = feature_statistics(lv, jnp.asarray(xn), Y, mask, jnp.asarray(omega))
        return jnp.sum(Wg * G) + jnp.sum(Wb * B)

    def plain(lv):
        phi = features_normalised(jnp.asarray(xn), jnp.asarray(omega), lv) * mask[:, None]
        return jnp.sum(Wg * (phi.T @ phi)) + jnp.sum(Wb * (phi.T @ Y))

    np.testing.assert_allclose(jax.grad(custom)(ls), jax.grad(plain)(ls), rtol=1e-10)


def test_constrain_round_trip_stays_inside_bounds():
    bounds = HyperBounds()
    vals = {
        "lengthscales": jnp.asarray([0.05, 1.0, 500.0]),
        "noise": jnp.asarray(0.01),
        "signal": jnp.asarray(3.0),
    }
    back = constrain(unconstrain(vals, bounds), bounds)
    for k in vals:
        np.testing.assert_allclose(back[k], vals[k], rtol=1e-5)
    extreme = constrain(
        {"lengthscales": jnp.asarray([-1e3, 1e3]), "noise": jnp.asarray(-50.0), "signal": jnp.asarray(50.0)},
        bounds,
    )
    assert bounds.lengthscale[0] <= float(extreme["lengthscales"][0])
    assert float(extreme["lengthscales"][1]) <= bounds.lengthscale[1] * (1 + 1e-12)
    assert float(extreme["noise"]) >= bounds.noise[0] * (1 - 1e-12)
