"""Human tables, JSON documents and matplotlib figures.

Tables show angles in degrees, forces in mN and moments in mN·mm; JSON stays in
SI with the units named.  Every file is written atomically (to a temporary
file in the same folder, then renamed), so a failure never leaves a
half-written result; it gets the permissions of any new file (``0666`` less
the umask).  The folder must exist: a missing one is an error naming it,
never created silently, and an ``OSError`` names the file asked for, not
the temporary one.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS
from flapjax.controls import display_unit
from flapjax.text import table  # re-exported: report.table is the text table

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
    return write_text(path, json.dumps(doc, indent=2) + "\n")


def save_figure(fig, path) -> Path:
    import matplotlib.pyplot as plt

    suffix = Path(path).suffix or ".png"
    with atomic_path(path, suffix=suffix) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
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


def effectiveness_table(eff) -> str:
    """Rows: outputs (mN, mN·mm); columns: inputs, per display unit (per degree)."""
    m = eff.display_matrix()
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


def sweep_table(name, unit, values, wrenches) -> str:
    hu, k = display_unit(unit)
    w = np.asarray(wrenches) * HUMAN_WRENCH_SCALE
    units = zip(WRENCH_NAMES, HUMAN_WRENCH_UNITS, strict=True)
    headers = [f"{name} [{hu}]"] + [f"{n} [{u}]" for n, u in units]
    rows = [[float(v * k)] + [float(x) for x in row] for v, row in zip(values, w, strict=True)]
    return table(headers, rows)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def heatmap_figure(eff, title=""):
    """Effectiveness matrix, each row scaled by its largest entry (per display unit)."""
    plt = _plt()
    m = eff.display_matrix()
    scale = np.max(np.abs(m), axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    fig, ax = plt.subplots(figsize=(1.0 + 0.75 * m.shape[1], 4.2))
    im = ax.imshow(m / scale, cmap="RdBu_r", vmin=-1, vmax=1)
    ax.set_xticks(range(m.shape[1]), [f"{n}" for n in eff.inputs], rotation=60, ha="right")
    ax.set_yticks(range(6), [f"{o} [{u}]" for o, u in zip(eff.outputs, HUMAN_WRENCH_UNITS, strict=True)])
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            ax.text(j, i, f"{m[i, j]:.2g}", ha="center", va="center", fontsize=6)
    ax.set_title(title or "control effectiveness (per deg; row-normalised colour)")
    fig.colorbar(im, ax=ax, shrink=0.8)
    return fig


def sweep_grid_figure(sweeps, title=""):
    """One panel per input: the six averaged wrench components against the input."""
    plt = _plt()
    n = len(sweeps)
    cols = 4
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.0 * rows), squeeze=False)
    for ax, (name, unit, values, w) in zip(axes.flat, sweeps, strict=False):
        hu, k = display_unit(unit)
        wh = np.asarray(w) * HUMAN_WRENCH_SCALE
        for c in range(3):
            ax.plot(values * k, wh[:, c], "-", label=f"{WRENCH_NAMES[c]} [mN]")
        for c in range(3, 6):
            ax.plot(values * k, wh[:, c] / 10.0, "--", label=f"{WRENCH_NAMES[c]} [10 mN·mm]")
        ax.set_xlabel(f"{name} [{hu}]")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def sweep_figure(name, unit, values, wrenches, title=""):
    return sweep_grid_figure([(name, unit, np.asarray(values), wrenches)], title)
