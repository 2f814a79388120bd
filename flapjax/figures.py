"""Figures of the report and the command line, all in one style (``flapjax.mplstyle``).

Every panel has its axes labelled with units — ``quantity (unit)`` throughout
— every colour bar says what it shows, annotation text picks black or white
by the luminance of the cell beneath it, and values below a tolerance of the
largest one of the same unit group are written ``0`` and drawn as zero
(:data:`flapjax.text.ROUNDOFF_TOL`: round-off is not a number worth printing).
Figure functions return a ``matplotlib.figure.Figure`` drawn under the style;
:func:`flapjax.report.save_figure` writes it atomically.
"""

from __future__ import annotations

import functools
import textwrap
from pathlib import Path

import numpy as np

from flapjax.analysis.effectiveness import WRENCH_NAMES
from flapjax.controls import display_unit
from flapjax.text import ROUNDOFF_TOL, unit_groups, zero_roundoff

STYLE = Path(__file__).with_name("flapjax.mplstyle")
FORCE_UNIT, MOMENT_UNIT = "mN", "mN·mm"
WRENCH_SCALE = np.array([1e3, 1e3, 1e3, 1e6, 1e6, 1e6])
WRENCH_LABELS = tuple(f"{n} ({FORCE_UNIT if i < 3 else MOMENT_UNIT})"
                      for i, n in enumerate(WRENCH_NAMES))
#: relative to the largest magnitude of the same unit group: smaller values are written 0
ZERO_TOL = ROUNDOFF_TOL


def pyplot():
    """``matplotlib.pyplot``: on Agg unless a backend was chosen (``MPLBACKEND``, a notebook,
    pyplot already imported), so the command line never needs a display."""
    import os
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def styled(fn):
    """Draw ``fn``'s figure under the package style."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        plt = pyplot()
        with plt.style.context(STYLE):
            return fn(*args, **kwargs)

    return wrapper


def text_colour(rgba) -> str:
    """Black on light cells, white on dark ones (relative luminance, ITU-R BT.709)."""
    r, g, b = (float(c) for c in rgba[:3])
    return "black" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.45 else "white"


def cell_text(x, scale, digits=2) -> str:
    """``x`` with ``digits`` significant digits; ``0`` if ``|x| ≤ ZERO_TOL · scale``."""
    return "0" if abs(x) <= ZERO_TOL * scale else f"{x:.{digits}g}"


def wrap(title: str, width_in: float) -> str:
    """``title`` broken into lines that fit a figure ``width_in`` inches wide (9 pt text)."""
    width = max(30, int(width_in * 13))
    return "\n".join(line for part in title.splitlines() for line in textwrap.wrap(part, width))


def grid_shape(n: int, max_cols: int = 4) -> tuple[int, int]:
    """Rows and columns for ``n`` panels: one row up to ``max_cols``, then full rows."""
    cols = min(n, max_cols)
    return int(np.ceil(n / cols)), cols


def effectiveness_groups(eff) -> np.ndarray:
    """Unit group of each entry of an effectiveness matrix: its output's unit and its input's."""
    return unit_groups(eff.output_units, eff.input_units)


def heatmap_data(eff) -> tuple[np.ndarray, np.ndarray]:
    """``(shown, colour)``: the display matrix with round-off written as exact zeros
    (:data:`flapjax.text.ROUNDOFF_TOL`), and each entry over the largest |entry| of its unit
    group (forces together and moments together, per input unit), in [-1, 1]."""
    groups = effectiveness_groups(eff)
    shown = zero_roundoff(eff.display_matrix(), groups)
    colour = np.zeros_like(shown)
    for g in np.unique(groups):
        sel = groups == g
        scale = np.max(np.abs(shown[sel]), initial=0.0)
        colour[sel] = shown[sel] / scale if scale > 0 else 0.0
    return shown, colour


def _group_scales(shown, groups):
    out = np.zeros_like(shown)
    for g in np.unique(groups):
        sel = groups == g
        out[sel] = np.max(np.abs(shown[sel]), initial=0.0)
    return out


@styled
def heatmap_figure(eff, title=""):
    """Effectiveness matrix coloured on one scale per unit group (forces together, moments
    together, per input unit), never row by row; round-off drawn and written as 0."""
    plt = pyplot()
    m, colour = heatmap_data(eff)
    scale = _group_scales(m, effectiveness_groups(eff))
    width = 1.6 + 0.62 * m.shape[1]
    fig, ax = plt.subplots(figsize=(width, 3.6))
    im = ax.imshow(colour, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    labels = [f"{n} (per {display_unit(u)[0]})" for n, u in
              zip(eff.inputs, eff.input_units, strict=True)]
    ax.set_xticks(range(m.shape[1]), labels, rotation=50, ha="right", rotation_mode="anchor")
    ax.set_yticks(range(6), list(WRENCH_LABELS))
    ax.set_xlabel("input moved (each column per the unit shown)")
    ax.set_ylabel("averaged output about the CoM (unit on each row)")
    ax.grid(False)
    ax.axhline(2.5, color="0.3", lw=0.8)  # forces above, moments below: two colour scales
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            ax.text(j, i, cell_text(m[i, j], scale[i, j]), ha="center", va="center",
                    fontsize=7, color=text_colour(im.cmap(im.norm(colour[i, j]))))
    bar = fig.colorbar(im, ax=ax, shrink=0.9)
    bar.set_label("entry / largest |entry| of its unit group:\nforces together, moments "
                  "together (-)")
    ax.set_title(wrap(title or "control effectiveness at nominal controls", width))
    return fig


FORCE_COLOURS, MOMENT_COLOURS = ("C0", "C1", "C2"), ("C3", "C4", "C5")
WRENCH_GROUPS = np.array([0, 0, 0, 1, 1, 1])  # forces, moments


def sweep_data(values, w) -> np.ndarray:
    """A sweep's wrench in mN and mN·mm, round-off (:data:`flapjax.text.ROUNDOFF_TOL` of the
    largest force, or moment, of the sweep) written as exact zeros."""
    return zero_roundoff(np.asarray(w) * WRENCH_SCALE, WRENCH_GROUPS[None, :])


def _zero_note(ax, names):
    if names:
        ax.text(0.98, 0.04, "≡ 0: " + ", ".join(names), transform=ax.transAxes, ha="right",
                va="bottom", fontsize=7, color="0.35")


def _sweep_panels(ax_f, ax_m, name, unit, values, w, weight):
    hu, k = display_unit(unit)
    wh = sweep_data(values, w)
    x = np.asarray(values) * k
    zero = [WRENCH_NAMES[c] for c in range(6) if not np.any(wh[:, c])]
    for c in range(3):
        ax_f.plot(x, wh[:, c], "-", color=FORCE_COLOURS[c], label=WRENCH_LABELS[c])
        ax_m.plot(x, wh[:, 3 + c], "--", color=MOMENT_COLOURS[c], label=WRENCH_LABELS[3 + c])
    if weight is not None:
        ax_f.axhline(weight * 1e3, color="0.3", lw=0.9, ls=":", label="weight (compare Fz)")
    ax_f.set_ylabel(f"force ({FORCE_UNIT})")
    ax_m.set_ylabel(f"moment ({MOMENT_UNIT})")
    ax_m.set_xlabel(f"{name} ({hu})")
    ax_f.tick_params(labelbottom=False)
    _zero_note(ax_f, [n for n in zero if n.startswith("F")])
    _zero_note(ax_m, [n for n in zero if n.startswith("M")])


@styled
def sweep_grid_figure(sweeps, title="", weight=None):
    """Per input, a force panel (with the weight line, N, where given) above a moment panel."""
    plt = pyplot()
    rows, cols = grid_shape(len(sweeps))
    width = 4.0 * cols + (1.0 if cols == 1 else 0.0)
    fig, axes = plt.subplots(2 * rows, cols, figsize=(width, 4.4 * rows + 0.8), squeeze=False)
    for k in range(rows * cols):
        ax_f, ax_m = axes[2 * (k // cols), k % cols], axes[2 * (k // cols) + 1, k % cols]
        if k >= len(sweeps):
            ax_f.set_visible(False)
            ax_m.set_visible(False)
            continue
        ax_m.sharex(ax_f)
        _sweep_panels(ax_f, ax_m, *sweeps[k], weight)
    lines = axes[0, 0].get_lines() + axes[1, 0].get_lines()
    fig.legend(lines, [h.get_label() for h in lines], loc="outside lower center",
               ncols=min(7, len(lines)) if cols > 1 else 4)
    fig.suptitle(wrap(title or "cycle-averaged wrench against each input, the others at nominal",
                      width))
    return fig


def sweep_figure(name, unit, values, wrenches, title="", weight=None):
    return sweep_grid_figure([(name, unit, np.asarray(values), wrenches)], title, weight)


def _symlog_limits(x, linthresh):
    """Limits on a symlog axis that keep every marker inside (a quarter decade of margin)."""
    lo, hi = min(float(np.min(x)), -linthresh), max(float(np.max(x)), linthresh)
    grow = 10 ** 0.25
    return (lo * grow if lo < -linthresh else lo - linthresh,
            hi * grow if hi > linthresh else hi + linthresh)


@styled
def eigenvalue_figure(md, title=""):
    """Eigenvalues in the complex plane, longitudinal and lateral marked apart.

    Repeated eigenvalues (the neutral ones) are one marker labelled with their count.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    lam_all = np.array([m.eigenvalue for m in md])
    for group, marker in (("longitudinal", "o"), ("lateral", "s")):
        lam = np.array([m.eigenvalue for m in md if m.group == group])
        if lam.size:
            ax.plot(lam.real, lam.imag, marker, fillstyle="none", mew=1.3, label=group)
    scale = max(1.0, float(np.max(np.abs(lam_all))))
    seen = []
    for z in lam_all:
        if any(abs(z - s) <= 1e-6 * scale for s in seen):
            continue
        seen.append(z)
        count = int(np.sum(np.abs(lam_all - z) <= 1e-6 * scale))
        if count > 1:
            ax.annotate(f"×{count}", (z.real, z.imag), textcoords="offset points",
                        xytext=(6, 6), fontsize=8)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.4)
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlim(*_symlog_limits(lam_all.real, 1.0))
    im = np.abs(lam_all.imag)
    top = 1.15 * float(np.max(im)) if np.max(im) > 0 else 1.0
    ax.set_ylim(-top, top)
    ax.set_xlabel("Re λ (1/s), symmetric log scale (linear for |Re λ| < 1)")
    ax.set_ylabel("Im λ (rad/s)")
    ax.legend(loc="upper left")
    ax.set_title(title or "eigenvalues of the cycle-averaged hover model")
    return fig


@styled
def trajectory_figure(tr, title):
    """Position (mm) and attitude (deg) of a free-flight run against time."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True)
    for k, lab in enumerate("xyz"):
        axes[0].plot(tr.t, (tr.position_w[:, k] - tr.position_w[0, k]) * 1e3, label=lab)
    axes[0].set_ylabel("displacement, world axes (mm)")
    axes[0].legend(ncols=3)
    euler = np.degrees(tr.euler_zyx)
    axes[1].plot(tr.t, -(euler[:, 1] - euler[0, 1]), label="nose-up pitch")
    axes[1].plot(tr.t, euler[:, 2] - euler[0, 2], label="roll")
    axes[1].plot(tr.t, euler[:, 0] - euler[0, 0], label="yaw")
    axes[1].set_ylabel("attitude change (deg)")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(ncols=3)
    fig.suptitle(title)
    return fig
