"""A linear-Gaussian stand-in for the dynamics model: x' = A x + B u + c, Σ' = A Σ Aᵀ + W.

It propagates diagonal beliefs like LGMFF.propagate (the off-diagonal terms of AΣAᵀ are
dropped, which is exact for the diagonal A used where that matters).
"""

import dataclasses

import jax
import jax.numpy as jnp


@dataclasses.dataclass(frozen=True)
class LinearGaussian:
    a: jax.Array
    b: jax.Array
    c: jax.Array
    w: jax.Array  # process-noise variances, shape (D,)

    @classmethod
    def create(cls, a, b, c=None, w=None):
        a, b = jnp.asarray(a, float), jnp.asarray(b, float)
        d = a.shape[0]
        c = jnp.zeros(d) if c is None else jnp.asarray(c, float)
        w = jnp.zeros(d) if w is None else jnp.asarray(w, float)
        return cls(a, b, c, w)

    def propagate(self, mean, var, u):
        m = self.a @ mean + self.b @ u + self.c
        v = (self.a * self.a) @ var + self.w
        return m, v


LinearGaussian = jax.tree_util.register_dataclass(
    LinearGaussian, data_fields=["a", "b", "c", "w"], meta_fields=[]
)
