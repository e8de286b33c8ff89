"""Random Fourier features of an ARD squared-exponential kernel, thesis Eq. (2.2)-(2.4).

Bochner's theorem writes the SE kernel as an expectation over frequencies
ω ~ N(0, diag(ℓ)⁻²). With n frequency rows V = Ω / ℓ (Ω fixed standard-normal draws,
rescaled by the lengthscales ℓ so that hyperparameter changes move the features
smoothly) the feature map with a bias term is

    Φ(x) = [1, n^{-1/2} cos(V x)ᵀ, n^{-1/2} sin(V x)ᵀ]ᵀ ∈ R^M,   M = 2n + 1,   Eq. (2.4)

so that φ(x)ᵀφ(x') → k_SE(x, x') = exp(-½‖(x - x')/ℓ‖²) as n → ∞.

Inputs are normalised, x_n = (x - m)/s, inside the model. We fold the normalisation into
an *affine* frequency map a(x) = W x + b with W = Ω / (ℓ s) and b = -W m, so every
consumer (prediction, moment matching) works on raw, user-unit inputs.

Shapes: ``omega`` (n, Din); ``W`` (n, Din); ``b`` (n,); features (..., M).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def draw_base_frequencies(
    key: jax.Array, num_outputs: int, num_frequencies: int, input_dim: int, dtype=jnp.float64
) -> jax.Array:
    """Fixed standard-normal base draws Ω.

    Args:
        key: PRNG key.
        num_outputs: number of independent feature sets (D for per-output, 1 for shared).
        num_frequencies: n, so M = 2n + 1.
        input_dim: Din = D + U.

    Returns:
        Ω, shape (num_outputs, n, Din).
    """
    return jax.random.normal(key, (num_outputs, num_frequencies, input_dim), dtype=dtype)


def affine_frequencies(
    omega: jax.Array, lengthscales: jax.Array, x_mean: jax.Array, x_std: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """Frequency map in raw input units: a(x) = W x + b.

    Args:
        omega: base draws Ω, shape (..., n, Din).
        lengthscales: ℓ in normalised input units, shape (..., Din).
        x_mean: input normalisation mean m, shape (Din,).
        x_std: input normalisation scale s, shape (Din,).

    Returns:
        W, shape (..., n, Din), and b, shape (..., n).
    """
    scale = lengthscales * x_std  # ℓ in raw units
    W = omega / scale[..., None, :]
    b = -jnp.einsum("...kj,j->...k", W, x_mean)
    return W, b


def feature_map(x: jax.Array, W: jax.Array, b: jax.Array) -> jax.Array:
    """Φ(x) of Eq. (2.4) for raw inputs.

    Args:
        x: inputs, shape (N, Din).
        W: frequencies, shape (n, Din).
        b: phase offsets, shape (n,).

    Returns:
        Φ, shape (N, M) with M = 2n + 1; column 0 is the bias.
    """
    n = W.shape[0]
    a = x @ W.T + b[None, :]
    scale = 1.0 / jnp.sqrt(jnp.asarray(n, dtype=a.dtype))
    ones = jnp.ones((x.shape[0], 1), dtype=a.dtype)
    return jnp.concatenate([ones, scale * jnp.cos(a), scale * jnp.sin(a)], axis=1)
