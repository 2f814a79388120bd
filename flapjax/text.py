"""Plain-text helpers that any layer may use: aligned tables, name lookups that say what is valid,
the one round-off rule (:data:`ROUNDOFF_TOL`) and strict JSON (:func:`dumps`).

:mod:`flapjax.report` re-exports :func:`table`; analysis results format
themselves with it without depending on the report layer.
"""

from __future__ import annotations

import json

import numpy as np


def table(headers, rows, *, floatfmt="{:.4g}") -> str:
    """A plain aligned text table."""
    cells = [[h for h in headers]] + [
        [floatfmt.format(c) if isinstance(c, (float, np.floating)) else str(c) for c in r]
        for r in rows
    ]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def index_of(names, name: str, what: str, valid: str = "valid") -> int:
    """Position of ``name`` in ``names``; ``ValueError`` listing the valid names otherwise."""
    try:
        return tuple(names).index(name)
    except ValueError:
        raise ValueError(f"unknown {what} {name!r}; {valid}: {', '.join(names)}") from None


#: The one round-off rule: an entry below ``ROUNDOFF_TOL`` times the largest |entry| of its
#: unit group (forces together, moments together; per input unit) is an exact zero wherever
#: a person reads it (tables, heat maps, sweeps).
ROUNDOFF_TOL = 1e-12


def zero_roundoff(x, groups=None, tol: float = ROUNDOFF_TOL, floor=None) -> np.ndarray:
    """A copy of ``x`` with the entries below ``tol`` × the largest |entry| of their group set to 0.

    ``groups``: an integer array of ``x``'s shape (or broadcastable to it) labelling each
    entry's unit group; ``None``: the whole array is one group.  ``floor`` (broadcastable to
    ``x``, same unit): a scale the group's largest entry is not allowed to fall below — the
    same unit group elsewhere in the figure, or a physical scale (weight, weight × wing
    length) — so that a group made of round-off alone is zero too.  A group of zeros stays zero.
    """
    x = np.array(x, dtype=float)
    labels = np.zeros(x.shape, dtype=int) if groups is None else np.broadcast_to(groups, x.shape)
    floors = np.zeros(x.shape) if floor is None else np.broadcast_to(np.abs(floor), x.shape)
    for g in np.unique(labels):
        sel = labels == g
        scale = max(np.max(np.abs(x[sel]), initial=0.0), np.max(floors[sel], initial=0.0))
        x[sel & (np.abs(x) <= tol * scale)] = 0.0
    return x


def unit_groups(row_units, column_units=None) -> np.ndarray:
    """Integer labels of the unit group of each entry of a matrix (rows × columns).

    Entries share a group when their row unit and their column unit are the same
    (``mN`` per ``rad`` apart from ``mN·mm`` per ``rad`` and from ``mN`` per ``Hz``).
    With ``column_units`` ``None`` the labels follow the rows alone (1-D).
    """
    rows = list(row_units)
    if column_units is None:
        keys = rows
        return np.array([sorted(set(keys)).index(k) for k in keys])
    cols = list(column_units)
    keys = [(r, c) for r in rows for c in cols]
    order = sorted(set(keys))
    return np.array([order.index(k) for k in keys]).reshape(len(rows), len(cols))


def strict_json(doc, where: str = "", nulls: dict | None = None):
    """``doc`` with every non-finite number replaced by ``None``, the reason kept in ``nulls``.

    Arrays and NumPy scalars become lists and Python numbers.  ``nulls`` maps each
    replaced entry's path (``a.b[2]``) to what it stood for.
    """
    nulls = {} if nulls is None else nulls
    if isinstance(doc, dict):
        return {k: strict_json(x, f"{where}.{k}" if where else str(k), nulls)
                for k, x in doc.items()}
    if isinstance(doc, (list, tuple)):
        return [strict_json(x, f"{where}[{i}]", nulls) for i, x in enumerate(doc)]
    if isinstance(doc, np.ndarray):
        return strict_json(doc.tolist(), where, nulls)
    if isinstance(doc, (bool, np.bool_)):
        return bool(doc)
    if isinstance(doc, (int, np.integer)):
        return int(doc)
    if isinstance(doc, (float, np.floating)):
        x = float(doc)
        if np.isfinite(x):
            return x
        nulls[where] = ("not a number: undefined at this point" if np.isnan(x)
                        else f"{'+' if x > 0 else '-'}infinite: unbounded at this point")
        return None
    return doc


def dumps(doc, **kwargs) -> str:
    """Strict JSON text of ``doc``: no ``NaN``/``Infinity``; each ``null`` put there for a
    non-finite number is listed with its reason under ``"null_reasons"`` (a dict's top level)."""
    nulls: dict = {}
    out = strict_json(doc, nulls=nulls)
    if nulls and isinstance(out, dict):
        out = {**out, "null_reasons": {**out.get("null_reasons", {}), **nulls}}
    return json.dumps(out, allow_nan=False, **kwargs)
