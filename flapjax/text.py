"""Plain-text helpers that any layer may use: aligned tables, name lookups that say what is valid.

:mod:`flapjax.report` re-exports :func:`table`; analysis results format
themselves with it without depending on the report layer.
"""

from __future__ import annotations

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
