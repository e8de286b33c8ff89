"""The persistent compilation cache: a second process loads what the first compiled."""

import os
import subprocess
import sys

from trmbrl import compilation_cache

_SCRIPT = """
import jax, jax.numpy as jnp
from trmbrl import compilation_cache
path = compilation_cache.enable()
print(path)
print(float(jax.jit(lambda x: jnp.sin(x) * 3.0 + x)(jnp.ones(7)).sum()))
"""


def _run(env):
    out = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_second_process_reuses_the_cache_dir(tmp_path):
    env = dict(os.environ, TRMBRL_COMPILATION_CACHE=str(tmp_path / "cache"), JAX_PLATFORMS="cpu")
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    first = _run(env)
    assert first[0] == str(tmp_path / "cache")
    entries = sorted(p.name for p in (tmp_path / "cache").iterdir())
    assert entries, "the first process wrote no cache entry"
    second = _run(env)
    assert second[1] == first[1]
    assert sorted(p.name for p in (tmp_path / "cache").iterdir()) == entries  # hits, no new


def test_env_var_turns_it_off(monkeypatch):
    monkeypatch.setenv(compilation_cache.ENV_VAR, "off")
    assert compilation_cache.cache_dir() is None
    assert compilation_cache.enable() is None
    monkeypatch.delenv(compilation_cache.ENV_VAR)
    monkeypatch.setenv("XDG_CACHE_HOME", "/some/where")
    assert str(compilation_cache.cache_dir()) == "/some/where/trmbrl/jax"
