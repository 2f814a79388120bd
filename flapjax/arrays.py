"""Values kept per live object, and host (NumPy) copies of concrete JAX arrays made once.

:class:`ObjectCache` remembers a value for an object while that very object lives
(keyed by identity, forgotten by a weak-reference callback when it dies); the
jitted-call dispatcher keeps each vehicle's flattened leaves in one.  :func:`host`
keeps the NumPy copy of a concrete JAX array: a check repeated on every call (a
control vector against the vehicle's limits and affine map, in NumPy so that its
error can name the value) would otherwise convert the same immutable arrays each
time, which costs as much as a small compiled average.
"""

from __future__ import annotations

import weakref

import jax
import numpy as np


class ObjectCache:
    """``value`` per live object, at most ``limit`` of them (emptied when full)."""

    def __init__(self, limit: int):
        self._table: dict = {}  # id(obj) -> (weak reference, value)
        self._limit = limit

    def __len__(self) -> int:
        """How many live objects have a value kept."""
        return len(self._table)

    def ids(self) -> set[int]:
        """The ``id`` of each live object with a value kept."""
        return set(self._table)

    def get(self, obj):
        """The value kept for ``obj`` itself, else ``None``."""
        hit = self._table.get(id(obj))
        return hit[1] if hit is not None and hit[0]() is obj else None

    def put(self, obj, value):
        """Keep ``value`` for ``obj`` (not kept if ``obj`` cannot be weakly referenced);
        returns ``value``."""
        key, table = id(obj), self._table

        def forget(dead):  # binds the table: at interpreter exit the module's names are gone
            if table.get(key, (None,))[0] is dead:
                del table[key]

        try:
            ref = weakref.ref(obj, forget)
        except TypeError:
            return value
        if len(table) >= self._limit:
            table.clear()
        table[key] = (ref, value)
        return value


_HOST = ObjectCache(1024)


def host(x) -> np.ndarray:
    """``np.asarray(x)``, kept per concrete JAX array (immutable, so the copy is read-only);
    NumPy arrays, tracers and other values are converted as they are."""
    if not isinstance(x, jax.Array) or isinstance(x, jax.core.Tracer):
        return np.asarray(x)
    value = _HOST.get(x)
    if value is None:
        value = np.asarray(x)
        value.flags.writeable = False
        _HOST.put(x, value)
    return value
