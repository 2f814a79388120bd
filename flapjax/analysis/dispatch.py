"""Low-overhead jitted calls of analysis functions on a vehicle.

``eqx.filter_jit`` re-partitions the whole vehicle pytree on every call, which
costs about as much as a small cycle average.  :func:`call` flattens the
vehicle once per call, keys a cache of ``jax.jit`` functions on its tree
structure and its non-array leaves (so static numbers such as the feathering
sharpness stay compile-time constants, as the phase tables need), and passes
only the array leaves as arguments.
"""

from __future__ import annotations

import jax
import numpy as np

_CACHE: dict = {}


def _is_array(x) -> bool:
    return isinstance(x, (jax.Array, np.ndarray))


def call(fn, vehicle, *args, static=()):
    """``fn(vehicle, *args, *static)`` under ``jax.jit``; ``static`` must be hashable."""
    leaves, treedef = jax.tree_util.tree_flatten(vehicle)
    mask = tuple(_is_array(x) for x in leaves)
    consts = tuple(x for x, a in zip(leaves, mask, strict=True) if not a)
    key = (fn, treedef, mask, consts, static)
    jitted = _CACHE.get(key)
    if jitted is None:

        def run(arrays, *a):
            it = iter(arrays)
            cit = iter(consts)
            full = [next(it) if m else next(cit) for m in mask]
            return fn(jax.tree_util.tree_unflatten(treedef, full), *a, *static)

        jitted = _CACHE[key] = jax.jit(run)
    return jitted([x for x, a in zip(leaves, mask, strict=True) if a], *args)
