"""Human tables, JSON documents, and the atomic writing of files and figures.

Tables show angles in degrees, forces in mN and moments in mN·mm; JSON stays in
SI with the units named, strict (a non-finite number is ``null`` with its reason).
Round-off is zero wherever a person reads: an entry below
:data:`~flapjax.text.ROUNDOFF_TOL` (1e-12) times the largest |entry| of its unit
group (forces together, moments together, per input unit) is written ``0`` in
tables and drawn as zero in heat maps and sweeps; the JSON keeps the raw numbers.
The figures are drawn in :mod:`flapjax.figures`
(re-exported here).  Every file is written atomically (to a temporary
file in the same folder, then renamed), so a failure never leaves a
half-written result; it gets the permissions of any new file (``0666`` less
the umask).  The folder must exist: a missing one is an error naming it,
never created silently, and an ``OSError`` names the file asked for, not
the temporary one.
"""

from __future__ import annotations

import numpy as np

from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS
from flapjax.controls import display_unit
from flapjax.figures import (  # noqa: F401  (re-exported: the report's figures)
    STYLE,
    heatmap_figure,
    sweep_figure,
    sweep_grid_figure,
)
from flapjax.figures import pyplot as _plt  # noqa: F401  (kept for callers of report._plt)
from flapjax.outputs import (  # noqa: F401  (re-exported: the report writes through them)
    atomic_path,
    save_figure,
    write_json,
    write_text,
)
from flapjax.text import (
    table,  # re-exported: report.table is the text table
    unit_groups,
    zero_roundoff,
)

HUMAN_WRENCH_UNITS = ("mN", "mN", "mN", "mN*mm", "mN*mm", "mN*mm")
HUMAN_WRENCH_SCALE = np.array([1e3, 1e3, 1e3, 1e6, 1e6, 1e6])


def input_headers(controls):
    return [f"{n} [{display_unit(u)[0]}]" for n, u in zip(controls.names, controls.units, strict=True)]


def wrench_table(wrench) -> str:
    w = np.asarray(wrench) * HUMAN_WRENCH_SCALE
    return table(
        ["output", "value", "unit"],
        [(n, float(x), u) for n, x, u in zip(WRENCH_NAMES, w, HUMAN_WRENCH_UNITS, strict=True)],
    )


def effectiveness_table(eff, floor=None) -> str:
    """Rows: outputs (mN, mN·mm); columns: inputs, per display unit (per degree); round-off
    (below :data:`~flapjax.text.ROUNDOFF_TOL` of its unit group's largest entry) written 0."""
    m = zero_roundoff(eff.display_matrix(), unit_groups(eff.output_units, eff.input_units),
                      floor=floor)  # floor: figures.effectiveness_floor, display units
    pairs = zip(eff.inputs, eff.input_units, strict=True)
    headers = ["d/d"] + [f"{n} [/{display_unit(u)[0]}]" for n, u in pairs]
    rows = [
        [f"{o} [{hu}]"] + [float(x) for x in m[i]]
        for i, (o, hu) in enumerate(zip(eff.outputs, HUMAN_WRENCH_UNITS, strict=True))
    ]
    return table(headers, rows, floatfmt="{:.4g}")


def effectiveness_csv(eff) -> str:
    pairs = zip(eff.inputs, eff.input_units, strict=True)
    lines = ["output,unit," + ",".join(f"{i} [{u}]" for i, u in pairs)]
    for k, (o, u) in enumerate(zip(eff.outputs, eff.output_units, strict=True)):
        lines.append(f"{o},{u}," + ",".join(f"{x:.12e}" for x in eff.matrix[k]))
    return "\n".join(lines) + "\n"


def sweep_doc(name, unit, values, wrenches) -> dict:
    return {
        "input": name,
        "input_unit": unit,
        "values": np.asarray(values).tolist(),
        "outputs": list(WRENCH_NAMES),
        "output_units": list(WRENCH_UNITS),
        "wrench": np.asarray(wrenches).tolist(),
    }


def sweep_table(name, unit, values, wrenches, scale=None) -> str:
    """The sweep in mN and mN·mm; round-off written 0 (``scale``: the physical (force N,
    moment N·m) floor of the round-off rule, e.g. weight and weight × wing length)."""
    hu, k = display_unit(unit)
    floor = None if scale is None else np.repeat(np.asarray(scale, float), 3) * HUMAN_WRENCH_SCALE
    w = zero_roundoff(np.asarray(wrenches) * HUMAN_WRENCH_SCALE, np.array([[0, 0, 0, 1, 1, 1]]),
                      floor=floor)
    units = zip(WRENCH_NAMES, HUMAN_WRENCH_UNITS, strict=True)
    headers = [f"{name} [{hu}]"] + [f"{n} [{u}]" for n, u in units]
    rows = [[float(v * k)] + [float(x) for x in row] for v, row in zip(values, w, strict=True)]
    return table(headers, rows)
