"""Strict numerics for every test: silent rank promotion is the classic covariance bug."""

from trmbrl.gl import choose_backend

choose_backend()  # the package's one GL policy, before any test imports MuJoCo

import jax  # noqa: E402

jax.config.update("jax_numpy_rank_promotion", "raise")
jax.config.update("jax_enable_x64", True)
