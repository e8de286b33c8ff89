"""JAX's persistent compilation cache for trmbrl's entry points.

A fresh process otherwise recompiles every jitted function (fitting, planning, moment
matching: seconds per process). :func:`enable` points JAX's on-disk cache at

    $TRMBRL_COMPILATION_CACHE          if set (an empty value or "off" disables the cache),
    else $XDG_CACHE_HOME/trmbrl/jax    (default ~/.cache/trmbrl/jax),

so a second process loads the compiled executables instead. The settings go through JAX's
environment variables (``JAX_COMPILATION_CACHE_DIR`` ...), so enabling it does not import
JAX (``trmbrl list`` stays fast) and worker processes of a sweep inherit it. The cache is
keyed by JAX on the computation, the compiler options and the backend, so CPU and GPU
entries never mix; deleting the directory is always safe.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ENV_VAR = "TRMBRL_COMPILATION_CACHE"


def cache_dir() -> Path | None:
    """The directory :func:`enable` uses, or None when disabled through the env var."""
    value = os.environ.get(ENV_VAR)
    if value is not None:
        return None if value.strip().lower() in ("", "off", "0", "none") else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "trmbrl" / "jax"


def enable() -> Path | None:
    """Turn on the persistent cache (idempotent); returns its directory or None if off."""
    path = cache_dir()
    if path is None:
        return None
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None  # a read-only home must not stop the program: it just compiles
    settings = {
        "jax_compilation_cache_dir": str(path),
        # our programs are small: cache every compilation, not only those over 1 s
        "jax_persistent_cache_min_compile_time_secs": 0.0,
        "jax_persistent_cache_min_entry_size_bytes": 0,
    }
    for name, value in settings.items():  # read by JAX when it is imported (and by workers)
        os.environ.setdefault(name.upper(), str(value))
    if "jax" in sys.modules:  # already imported: its config has read the environment
        jax = sys.modules["jax"]
        for name, value in settings.items():
            jax.config.update(name, type(value)(os.environ[name.upper()]))
    return path
