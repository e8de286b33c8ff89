"""Restructured per-output moment steps for the A/B probe (issue 11); same maths as
trmbrl.models.moments, different grouping of the XLA ops (A, B, C flags)."""

import jax
import jax.numpy as jnp

from trmbrl.models.moments import _damped_expm1, _finish_moments, _mean_features, propagate


def make(PA, PB, PC):
    def one_output(W, b, B, mean_in, var_in):
        n = W.shape[0]
        if PA:
            rhs = jnp.concatenate([W.T * var_in[:, None], mean_in[:, None]], axis=1)
            P = W @ rhs
            C, a = P[:, :n], P[:, n] + b
            f = jnp.exp(-0.5 * jnp.diagonal(C))
            ct, st = jnp.cos(a), jnp.sin(a)
            inv = 1.0 / jnp.sqrt(jnp.asarray(n, a.dtype))
            q = jnp.concatenate([jnp.ones((1,), a.dtype), inv * f * ct, inv * f * st])
        else:
            q, C, ct, st = _mean_features(W, b, mean_in, var_in)
        em, ep = _damped_expm1(C)
        z = jnp.stack([ct, st], axis=1)
        if PC:
            Mst = jnp.stack([em * B[0], ep * B[1], (ep - em) * B[2], (ep + em) * B[2]])
            R = jnp.einsum("mkl,lj->mkj", Mst, z)
            even = jnp.sum(z * R[0]) + ct @ R[1][:, 0] - st @ R[1][:, 1]
            odd = st @ R[2][:, 0] + ct @ R[3][:, 1]
        else:
            m1, m2 = em * B[0], ep * B[1]
            m3, m4 = (ep - em) * B[2], (ep + em) * B[2]
            r1, r2 = m1 @ z, m2 @ z
            even = ct @ r1[:, 0] + st @ r1[:, 1] + ct @ r2[:, 0] - st @ r2[:, 1]
            odd = st @ (m3 @ ct) + ct @ (m4 @ st)
        return q, even / n + odd / (2 * n)

    def prop(pred, mean, var, u, include_noise=False):
        if pred.shared:
            return propagate(pred, mean, var, u, include_noise)
        mean_in = jnp.concatenate([mean, u])
        var_in = jnp.concatenate([var, jnp.zeros_like(u)])
        qs, inner = jax.vmap(one_output, in_axes=(0, 0, 0, None, None))(
            pred.W, pred.b, pred.s_blocks, mean_in, var_in
        )
        if PB:
            Aw = jnp.concatenate([pred.weight_root, pred.weights[:, None, :]], axis=1)
            r = jnp.einsum("gij,gj->gi", Aw, qs)
            out_mean = pred.out_mean + r[:, -1]
            out_var = inner + jnp.sum(jnp.square(r[:, :-1]), axis=1)
        else:
            out_mean = pred.out_mean + jnp.sum(pred.weights * qs, axis=1)
            out_var = inner + jnp.sum(jnp.square(jnp.einsum("ijk,ik->ij", pred.weight_root, qs)), axis=1)
        return _finish_moments(pred, out_mean, out_var, qs, mean, var, include_noise)

    def ro(model, mean, var, controls, include_noise=False):
        pred = getattr(model, "predictive", model)

        def step(carry, u):
            m, v = prop(pred, carry[0], carry[1], u, include_noise)
            return (m, v), (m, v)

        _, (ms, vs) = jax.lax.scan(step, (mean, var), controls, unroll=controls.shape[0])
        return ms, vs

    return ro
