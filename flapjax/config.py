"""Process-wide JAX settings flapjax makes, written once: float64, the compilation cache and
one CPU device per core.

Each goes through JAX's environment variables when JAX has not been imported
yet (so that importing flapjax, or a command that never computes, does not
load JAX), and through JAX's config when it has.
"""

from __future__ import annotations

import os
import sys

_DEVICE_FLAG = "--xla_force_host_platform_device_count"


def _set(option: str, env: str, value) -> None:
    """``option`` set to ``value``: through JAX's config once JAX is loaded, else through its
    environment variable ``env`` (read when JAX loads); a later call wins either way."""
    if "jax" in sys.modules:
        sys.modules["jax"].config.update(option, value)
    else:
        os.environ[env] = str(value)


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


def cpu_cores() -> int:
    """The cores this process may run on (its CPU affinity, else ``os.cpu_count()``)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _backends_started() -> bool:
    if "jax" not in sys.modules:
        return False
    from jax._src import xla_bridge

    return xla_bridge.backends_are_initialized()


def set_cpu_devices(count: int) -> bool:
    """Ask JAX for ``count`` CPU devices (``jax_num_cpu_devices``).

    Batched work (sweeps, studies) splits its rows over the local devices, so on
    a CPU one device per core uses every core.  It takes effect only before JAX
    runs its first operation: returns whether it could still be set.
    """
    count = int(count)
    if count < 1:
        raise ValueError(f"CPU device count must be >= 1, got {count}")
    if _backends_started():
        return False
    if "jax" in sys.modules:
        sys.modules["jax"].config.update("jax_num_cpu_devices", count)
    else:
        os.environ["JAX_NUM_CPU_DEVICES"] = str(count)  # replaces an earlier choice
    return True


def default_cpu_devices() -> None:
    """One CPU device per core unless the user chose: ``FLAPJAX_CPU_DEVICES=N`` sets the count
    (``1``: a single device, JAX's own default); a count already chosen through JAX
    (``JAX_NUM_CPU_DEVICES``, ``--xla_force_host_platform_device_count`` in ``XLA_FLAGS``)
    is kept, and so is everything once JAX has run an operation.  A value of
    ``FLAPJAX_CPU_DEVICES`` that is not a positive integer is an error naming it."""
    chosen = os.environ.get("FLAPJAX_CPU_DEVICES")
    if chosen is not None:
        try:
            count = int(chosen)
        except ValueError:
            count = 0
        if count < 1:
            raise ValueError(f"FLAPJAX_CPU_DEVICES must be a positive integer, got {chosen!r}")
        set_cpu_devices(count)
        return
    if "JAX_NUM_CPU_DEVICES" in os.environ or _DEVICE_FLAG in os.environ.get("XLA_FLAGS", ""):
        return
    if "jax" in sys.modules and sys.modules["jax"].config.jax_num_cpu_devices != -1:
        return
    set_cpu_devices(cpu_cores())
