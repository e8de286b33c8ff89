"""Exact moment matching (Eq. 2.10-2.14, A.1-A.7) against Monte Carlo and the literal
NumPy transcription of Appendix A.1 in trmbrl.models.reference."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from support import TESTS, load_module
from trmbrl.models import propagate, rollout
from trmbrl.models.reference import propagate_reference

helpers = load_module(TESTS / "models" / "helpers.py")

NUM_MC = 100_000


def _mc_moments(model, mean, var, u, rng):
    """Monte Carlo of x' for x ~ N(mean, diag var): law of total variance per sample."""
    d = mean.shape[0]
    x = mean + np.sqrt(var) * rng.standard_normal((NUM_MC, d))
    xt = np.concatenate([x, np.broadcast_to(u, (NUM_MC, u.shape[0]))], axis=1)
    m, v = jax.jit(lambda mdl, z: mdl.predict(z))(model, xt)
    m, v = np.asarray(m), np.asarray(v)  # predict already adds x for delta targets
    mc_mean = m.mean(0)
    z = v + (m - mc_mean) ** 2  # E[z] = total variance
    return mc_mean, m.std(0) / np.sqrt(NUM_MC), z.mean(0), z.std(0) / np.sqrt(NUM_MC)


@pytest.mark.parametrize(
    "d,shared,delta",
    [
        (2, False, False),
        (9, False, False),
        (16, False, False),
        (5, True, False),
        (16, True, False),
        (3, False, True),
        (9, True, True),
    ],
)
def test_moment_matching_matches_monte_carlo(d, shared, delta):
    u_dim = 2
    model = helpers.random_model(d, u_dim, shared=shared, delta=delta, seed=d)
    rng = np.random.default_rng(100 + d)
    mean = rng.normal(size=d)
    var = rng.uniform(0.05, 0.6, size=d) ** 2
    u = rng.normal(size=u_dim)
    mm_mean, mm_var = model.propagate(jnp.asarray(mean), jnp.asarray(var), jnp.asarray(u))
    mc_mean, se_mean, mc_var, se_var = _mc_moments(model, mean, var, u, rng)
    z_mean = np.abs(np.asarray(mm_mean) - mc_mean) / (se_mean + 1e-12)
    z_var = np.abs(np.asarray(mm_var) - mc_var) / (se_var + 1e-12)
    assert z_mean.max() < 5.0, (z_mean, mm_mean, mc_mean)
    assert z_var.max() < 5.0, (z_var, mm_var, mc_var)


def test_zero_variance_belief_equals_prediction():
    model = helpers.random_model(4, 1, seed=3)
    x = np.linspace(-1, 1, 5)
    m, v = model.propagate(jnp.asarray(x[:4]), jnp.zeros(4), jnp.asarray(x[4:]))
    pm, pv = model.predict(x)
    np.testing.assert_allclose(m, pm, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(v, pv, rtol=1e-8, atol=1e-14)


@pytest.mark.parametrize("shared", [False, True])
def test_matches_literal_appendix_transcription(shared):
    model = helpers.random_model(6, 2, shared=shared, seed=11)
    rng = np.random.default_rng(5)
    mean, var, u = rng.normal(size=6), rng.uniform(0.01, 0.5, size=6), rng.normal(size=2)
    m, v = model.propagate(jnp.asarray(mean), jnp.asarray(var), jnp.asarray(u))
    rm, rv = propagate_reference(model, mean, var, u)
    np.testing.assert_allclose(m, rm, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(v, rv, rtol=1e-7, atol=1e-12)


def test_jit_and_vmap_agree_with_eager():
    model = helpers.random_model(3, 1, seed=2)
    rng = np.random.default_rng(0)
    means = jnp.asarray(rng.normal(size=(7, 3)))
    var = jnp.full((3,), 0.04)
    u = jnp.asarray([0.3])
    batched = jax.jit(jax.vmap(propagate, in_axes=(None, 0, None, None)))(model.predictive, means, var, u)
    for k in range(7):
        m, v = model.propagate(means[k], var, u)
        np.testing.assert_allclose(batched[0][k], m, rtol=1e-12)
        np.testing.assert_allclose(batched[1][k], v, rtol=1e-10)


@pytest.mark.parametrize("shared,delta", [(False, False), (True, True)])
def test_rollout_gradient_matches_central_differences(shared, delta):
    model = helpers.random_model(3, 2, shared=shared, delta=delta, seed=7)
    rng = np.random.default_rng(1)
    mean0 = jnp.asarray(rng.normal(size=3))
    var0 = jnp.asarray(rng.uniform(0.01, 0.1, size=3))
    controls = jnp.asarray(rng.normal(size=(3, 2)) * 0.5)
    weights = jnp.asarray(rng.normal(size=(3, 3)))

    def loss(m0, v0, us):
        means, variances = rollout(model, m0, v0, us)
        return jnp.sum(weights * means**2) + jnp.sum(variances)

    loss = jax.jit(loss)
    grads = jax.grad(loss, argnums=(0, 1, 2))(mean0, var0, controls)
    eps = 1e-6
    for arg, g in zip(range(3), grads):
        base = [mean0, var0, controls]
        flat = np.asarray(base[arg]).ravel()
        fd = np.empty_like(flat)
        for j in range(flat.size):
            hi, lo = flat.copy(), flat.copy()
            hi[j] += eps
            lo[j] -= eps
            args_hi, args_lo = list(base), list(base)
            args_hi[arg] = jnp.asarray(hi.reshape(base[arg].shape))
            args_lo[arg] = jnp.asarray(lo.reshape(base[arg].shape))
            fd[j] = (loss(*args_hi) - loss(*args_lo)) / (2 * eps)
        np.testing.assert_allclose(np.asarray(g).ravel(), fd, rtol=1e-5, atol=1e-7)


def test_gradient_is_finite_at_zero_variance():
    model = helpers.random_model(2, 1, seed=4)
    f = lambda v: jnp.sum(model.propagate(jnp.ones(2), v, jnp.zeros(1))[1])  # noqa: E731
    g = jax.grad(f)(jnp.zeros(2))
    assert np.all(np.isfinite(np.asarray(g)))


@pytest.mark.parametrize("shared", [False, True])
def test_very_wide_belief_stays_exact(shared):
    """Beliefs far wider than the lengthscales push C past expm1's overflow switch."""
    model = helpers.random_model(3, 1, shared=shared, seed=21)
    rng = np.random.default_rng(2)
    mean, var, u = rng.normal(size=3), np.full(3, 400.0), np.array([0.2])
    lengthscale_raw = np.asarray(model.lengthscales).min() * np.asarray(model.x_std).min()
    assert np.sqrt(var[0]) > 10 * lengthscale_raw
    mm_mean, mm_var = model.propagate(jnp.asarray(mean), jnp.asarray(var), jnp.asarray(u))
    assert np.all(np.isfinite(mm_mean)) and np.all(np.isfinite(mm_var))
    mc_mean, se_mean, mc_var, se_var = _mc_moments(model, mean, var, u, rng)
    assert np.max(np.abs(np.asarray(mm_mean) - mc_mean) / (se_mean + 1e-12)) < 5.0
    assert np.max(np.abs(np.asarray(mm_var) - mc_var) / (se_var + 1e-12)) < 5.0
    grad = jax.grad(lambda v: jnp.sum(model.propagate(jnp.asarray(mean), v, jnp.asarray(u))[1]))(
        jnp.asarray(var)
    )
    assert np.all(np.isfinite(np.asarray(grad)))
