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

import contextlib
import errno
import os
import tempfile
from pathlib import Path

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
from flapjax.text import (
    dumps,
    table,  # re-exported: report.table is the text table
    unit_groups,
    zero_roundoff,
)

HUMAN_WRENCH_UNITS = ("mN", "mN", "mN", "mN*mm", "mN*mm", "mN*mm")
HUMAN_WRENCH_SCALE = np.array([1e3, 1e3, 1e3, 1e6, 1e6, 1e6])


def _new_file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _naming(err: OSError, path: Path) -> OSError:
    return type(err)(err.errno, err.strerror, str(path))


@contextlib.contextmanager
def atomic_path(path, suffix=""):
    """Yield a temporary path beside ``path``; rename onto ``path`` only on success."""
    path = Path(path)
    if not path.parent.is_dir():
        what = "is not a folder" if path.parent.exists() else "does not exist"
        raise FileNotFoundError(errno.ENOENT, f"folder {path.parent} {what}", str(path))
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    except OSError as err:
        raise _naming(err, path) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _new_file_mode())
        os.replace(tmp, path)
    except OSError as err:
        raise _naming(err, path) from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(path, doc) -> Path:
    """Strict JSON (:func:`flapjax.text.dumps`): a non-finite number is ``null``, its reason
    listed under ``"null_reasons"``."""
    return write_text(path, dumps(doc, indent=2) + "\n")


def save_figure(fig, path) -> Path:
    """Write ``fig`` (200 dpi for raster formats, tight bounding box) and close it."""
    plt = _plt()
    suffix = Path(path).suffix or ".png"
    try:  # under the style: colours named "C0" … resolve when drawn
        with plt.style.context(STYLE), atomic_path(path, suffix=suffix) as tmp:
            fig.savefig(tmp, dpi=200, bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(path)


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
