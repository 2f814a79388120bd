"""Low-overhead jitted calls of analysis functions on a vehicle.

``eqx.filter_jit`` re-partitions the whole vehicle pytree on every call, which
costs about as much as a small cycle average.  :func:`call` flattens the
vehicle once per call, keys a cache of ``jax.jit`` functions on its tree
structure and its non-array leaves (so static numbers such as the feathering
sharpness stay compile-time constants, as the phase tables need), and passes
only the array leaves as arguments.  The flattening itself is remembered per
vehicle object (vehicles are immutable), so a repeated call on the same vehicle
costs one dictionary lookup before the jitted function runs.
"""

from __future__ import annotations

import jax
import numpy as np

from flapjax import status as st
from flapjax.arrays import ObjectCache

_CACHE: dict = {}
# vehicle -> (array leaves, structure key, {(fn, static): jitted}), while that vehicle lives
_FLAT = ObjectCache(256)


def _is_array(x) -> bool:
    return isinstance(x, (jax.Array, np.ndarray))


def _flatten(vehicle):
    """``(array leaves, structure key, per-object jit table)`` of a vehicle."""
    hit = _FLAT.get(vehicle)
    if hit is not None:
        return hit
    leaves, treedef = jax.tree_util.tree_flatten(vehicle)
    mask = tuple(_is_array(x) for x in leaves)
    consts = tuple(x for x, a in zip(leaves, mask, strict=True) if not a)
    arrays = [x for x, a in zip(leaves, mask, strict=True) if a]
    structure = (treedef, mask, consts)
    if any(isinstance(x, jax.core.Tracer) for x in arrays):
        return arrays, structure, {}  # a vehicle built inside a trace: never kept
    return _FLAT.put(vehicle, (arrays, structure, {}))


def call(fn, vehicle, *args, static=(), recheck: bool = False):
    """``fn(vehicle, *args, *static)`` under ``jax.jit``; ``static`` must be hashable.

    ``recheck``: a result with a non-finite entry is computed once more with the
    guards raising (:class:`flapjax.status.raising`), so that a failed inner solve
    is an error naming its cause; the result is returned as it is when none raises.
    """
    arrays, structure, mine = _flatten(vehicle)
    jitted = mine.get((fn, static))
    if jitted is None:
        jitted = mine[(fn, static)] = _jitted(fn, structure, static)
    out = jitted(arrays, *args)
    leaves = jax.tree.leaves(out)
    if recheck and not any(isinstance(x, jax.core.Tracer) for x in leaves) and not all(
            np.all(np.isfinite(np.asarray(x))) for x in leaves
            if np.issubdtype(np.asarray(x).dtype, np.inexact)):
        with st.raising():
            jax.block_until_ready(_jitted(fn, structure, static, checking=True)(arrays, *args))
    return out


def _jitted(fn, structure, static, checking: bool = False):
    """The shared ``jax.jit`` of ``fn`` for one vehicle structure (compiled once per shape);
    ``checking``: the variant traced with the guards raising."""
    key = (fn, structure, static, checking)
    jitted = _CACHE.get(key)
    if jitted is None:
        treedef, mask, consts = structure

        def run(arrays, *a):
            it = iter(arrays)
            cit = iter(consts)
            full = [next(it) if m else next(cit) for m in mask]
            return fn(jax.tree_util.tree_unflatten(treedef, full), *a, *static)

        jitted = _CACHE[key] = jax.jit(run)
    return jitted


def default_chunk() -> int:
    """Rows per vectorised step of a batched map (``jax.lax.map(..., batch_size=…)``).

    1 on CPU: measured fastest there for cycle averages, effectiveness matrices
    and trims (a vmapped chunk spreads the constant phase tables across the
    chunk and splits XLA's fusions: 10,200 averages/s one at a time against
    6,600/s in chunks of 256, hawkmoth, 256 samples); 256 on accelerators,
    which need the width.
    """
    return 1 if jax.default_backend() == "cpu" else 256


def batch_devices(vehicle, devices=None, solves: bool = False) -> tuple:
    """The devices a batched map of ``vehicle`` splits its rows over (``()``: one device).

    ``None``: every local device of the default backend when there are several (on CPU,
    one per core: :func:`flapjax.config.default_cpu_devices`), for rows without a solve.
    Rows that solve — ``solves`` (a trim), or any analysis of a vehicle with states (its
    periodic steady state) — are mapped on one device: optimistix's and lineax's solvers do
    not run under ``jax.shard_map`` (they compare operand types that a manual mesh axis
    sets apart), so asking for several devices for them is an error naming the vehicle.
    """
    one = solves or vehicle.has_states
    if devices is not None:
        devices = tuple(devices)
        if len(devices) > 1 and one:
            what = "a vehicle with states (its periodic steady state)" if vehicle.has_states \
                else "a trim"
            raise ValueError(f"{vehicle.name}: {what} is mapped on one device; got "
                             f"{len(devices)} devices (pass devices=() or leave it out)")
        return devices
    local = tuple(jax.local_devices())
    return local if len(local) > 1 and not one else ()
