"""Strict numerics for every test: silent rank promotion is the classic covariance bug.

The suite shares one persistent XLA compilation cache, fresh for each session and deleted
after it: many tests build the same planners and fits, and a repeated identical program is
then loaded instead of recompiled (a second toy run: 31 s -> 6 s). Sweep workers and CLI
subprocesses inherit it through the environment. Results are unchanged: JAX keys the cache
on the program, the compiler options and the backend.
"""

import atexit
import os
import shutil
import tempfile

from trmbrl import compilation_cache
from trmbrl.gl import choose_backend

choose_backend()  # the package's one GL policy, before any test imports MuJoCo

_CACHE = tempfile.mkdtemp(prefix="trmbrl-tests-xla-")
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)
os.environ[compilation_cache.ENV_VAR] = _CACHE
os.environ["JAX_COMPILATION_CACHE_DIR"] = _CACHE  # over a user's own: the run stays hermetic
compilation_cache.enable()

import jax  # noqa: E402

jax.config.update("jax_numpy_rank_promotion", "raise")
jax.config.update("jax_enable_x64", True)
