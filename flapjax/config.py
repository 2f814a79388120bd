"""Process-wide JAX settings flapjax makes, written once: float64 and the compilation cache.

Each goes through JAX's environment variables when JAX has not been imported
yet (so that importing flapjax, or a command that never computes, does not
load JAX), and through JAX's config when it has.
"""

from __future__ import annotations

import os
import sys


def _set(option: str, env: str, value) -> None:
    if "jax" in sys.modules:
        sys.modules["jax"].config.update(option, value)
    else:
        os.environ.setdefault(env, str(value))


def enable_x64() -> None:
    """Double precision everywhere (``jax_enable_x64``)."""
    if "jax" in sys.modules:
        sys.modules["jax"].config.update("jax_enable_x64", True)
    else:
        os.environ["JAX_ENABLE_X64"] = "1"


def enable_compilation_cache(cache: str, min_seconds: float = 1.0) -> None:
    """JAX's persistent compilation cache in folder ``cache``, for programs compiling ≥ ``min_seconds``."""
    _set("jax_compilation_cache_dir", "JAX_COMPILATION_CACHE_DIR", cache)
    _set("jax_persistent_cache_min_compile_time_secs", "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS",
         min_seconds)
