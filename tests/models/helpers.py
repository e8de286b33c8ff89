"""Random LGM-FF models built at fixed hyperparameters (no evidence maximisation)."""

import jax
import numpy as np

from trmbrl.models import LGMFF


def random_model(
    d: int,
    u: int,
    *,
    n: int = 16,
    shared: bool = False,
    delta: bool = False,
    seed: int = 0,
    num_samples: int = 60,
) -> LGMFF:
    """A posterior on random smooth data with random hyperparameters."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(num_samples, d + u)) * rng.uniform(0.5, 2.0, size=d + u)
    A = rng.normal(size=(d + u, d)) / np.sqrt(d + u)
    Y = np.sin(X @ A) + 0.3 * X[:, :d] + 0.05 * rng.normal(size=(num_samples, d))
    g = 1 if shared else d
    return LGMFF.with_hyperparameters(
        X,
        Y,
        lengthscales=rng.uniform(0.7, 2.5, size=(g, d + u)),
        noise=rng.uniform(0.05, 0.3, size=d),
        signal=rng.uniform(0.5, 2.0, size=d),
        num_frequencies=n,
        key=jax.random.key(seed),
        shared_features=shared,
        delta_targets=delta,
    )
