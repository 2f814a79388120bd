"""Host (NumPy) copies of concrete JAX arrays, made once per array.

A check repeated on every call (a control vector against the vehicle's limits
and affine map, in NumPy so that its error can name the value) would otherwise
convert the same immutable arrays each time, which costs as much as a small
compiled average.
"""

from __future__ import annotations

import weakref

import jax
import numpy as np

_HOST: dict = {}  # id(array) -> (weak reference, NumPy copy)
_HOST_MAX = 1024


def host(x) -> np.ndarray:
    """``np.asarray(x)``, kept per concrete JAX array (immutable) so that checks repeated on
    every call (a control vector against the vehicle's limits and affine map) do not convert
    the same arrays each time; NumPy arrays and other values are converted as they are."""
    if not isinstance(x, jax.Array) or isinstance(x, jax.core.Tracer):
        return np.asarray(x)
    hit = _HOST.get(id(x))
    if hit is not None and hit[0]() is x:
        return hit[1]
    value = np.asarray(x)
    value.flags.writeable = False
    key = id(x)

    def forget(dead, table=_HOST):  # the table bound here: at exit the module's names are gone
        if table.get(key, (None,))[0] is dead:
            del table[key]

    if len(_HOST) >= _HOST_MAX:
        _HOST.clear()
    _HOST[key] = (weakref.ref(x, forget), value)
    return value
