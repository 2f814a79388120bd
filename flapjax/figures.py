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


def effectiveness_floor(eff, scale, spans) -> np.ndarray:
    """A physical floor for the round-off rule of an effectiveness matrix, in its display units:
    ``scale`` = (weight N, weight × wing length N·m) per each input's published span (SI)."""
    out_k = np.array([1e3] * 3 + [1e6] * 3)
    in_k = np.array([display_unit(u)[1] for u in eff.input_units])
    rows = np.repeat(np.asarray(scale, dtype=float), 3) * out_k
    return rows[:, None] / (np.abs(np.asarray(spans, dtype=float)) * in_k)[None, :]


def heatmap_data(eff, floor=None) -> tuple[np.ndarray, np.ndarray]:
    """``(shown, colour)``: the display matrix with round-off written as exact zeros
    (:data:`flapjax.text.ROUNDOFF_TOL` of the largest |entry| of its unit group, or of
    ``floor``, :func:`effectiveness_floor`, where larger), and each entry over the largest
    |entry| of its unit group (forces together and moments together, per input unit)."""
    groups = effectiveness_groups(eff)
    shown = zero_roundoff(eff.display_matrix(), groups, floor=floor)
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
def heatmap_figure(eff, title="", floor=None):
    """Effectiveness matrix coloured on one scale per unit group (forces together, moments
    together, per input unit), never row by row; round-off drawn and written as 0."""
    plt = pyplot()
    m, colour = heatmap_data(eff, floor)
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


def sweep_data(values, w, floor=None) -> np.ndarray:
    """A sweep's wrench in mN and mN·mm, round-off (:data:`flapjax.text.ROUNDOFF_TOL` of the
    largest force, or moment, of the sweep, or of ``floor`` = (force, moment) in N and N·m
    where larger) written as exact zeros."""
    f = None if floor is None else np.repeat(np.asarray(floor, dtype=float), 3) * WRENCH_SCALE
    return zero_roundoff(np.asarray(w) * WRENCH_SCALE, WRENCH_GROUPS[None, :], floor=f)


def wrench_scales(sweeps, scale=None) -> np.ndarray:
    """(force N, moment N·m): the largest of each group over every sweep of a figure, or the
    physical ``scale`` (weight, weight × wing length) where larger."""
    w = np.concatenate([np.abs(np.asarray(s[3])) for s in sweeps])
    out = np.array([np.max(w[:, :3]), np.max(w[:, 3:])])
    return out if scale is None else np.maximum(out, np.abs(np.asarray(scale, dtype=float)))


def _zero_note(ax, names):
    """Name the curves that are exactly zero over the sweep (drawn on top of each other)."""
    if names:
        ax.set_title("zero throughout: " + ", ".join(names), loc="right", fontsize=7,
                     color="0.35")


def _sweep_panels(ax_f, ax_m, name, unit, values, w, weight, floor):
    hu, k = display_unit(unit)
    wh = sweep_data(values, w, floor)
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
def sweep_grid_figure(sweeps, title="", weight=None, scale=None):
    """Per input, a force panel (with the weight line, N, where given) above a moment panel.

    Round-off is zero on the scale of the whole figure (:func:`wrench_scales`; ``scale``: the
    physical (force N, moment N·m) floor), so a sweep whose moments are all round-off draws 0.
    """
    plt = pyplot()
    rows, cols = grid_shape(len(sweeps))
    width = 4.0 * cols + (1.0 if cols == 1 else 0.0)
    fig, axes = plt.subplots(2 * rows, cols, figsize=(width, 4.4 * rows + 0.8), squeeze=False)
    floor = wrench_scales(sweeps, scale)
    for k in range(rows * cols):
        ax_f, ax_m = axes[2 * (k // cols), k % cols], axes[2 * (k // cols) + 1, k % cols]
        if k >= len(sweeps):
            ax_f.set_visible(False)
            ax_m.set_visible(False)
            continue
        ax_m.sharex(ax_f)
        _sweep_panels(ax_f, ax_m, *sweeps[k], weight, floor)
    lines = axes[0, 0].get_lines() + axes[1, 0].get_lines()
    fig.legend(lines, [h.get_label() for h in lines], loc="outside lower center",
               ncols=min(7, len(lines)) if cols > 1 else 4)
    fig.suptitle(wrap(title or "cycle-averaged wrench against each input, the others at nominal",
                      width))
    return fig


def sweep_figure(name, unit, values, wrenches, title="", weight=None, scale=None):
    return sweep_grid_figure([(name, unit, np.asarray(values), wrenches)], title, weight, scale)


def _symlog_limits(x, linthresh):
    """Limits on a symlog axis that keep every marker well inside (half a decade of margin)."""
    lo, hi = min(float(np.min(x)), -linthresh), max(float(np.max(x)), linthresh)
    grow = 10 ** 0.5
    return (lo * grow if lo < -linthresh else lo - linthresh,
            hi * grow if hi > linthresh else hi + linthresh)


def _plain_tick(x, _pos=None) -> str:
    """A symlog tick as a plain number (−100, −10, −1, 0, 1, 10), never ``−10⁰``."""
    if x == 0:
        return "0"
    return f"{x:.0f}" if abs(x) >= 1 else f"{x:g}"


def _symlog_ticks(lo, hi):
    ticks = [0.0]
    for k in range(0, 7):
        for sgn in (-1.0, 1.0):
            t = sgn * 10.0**k
            if lo <= t <= hi:
                ticks.append(t)
    return sorted(ticks)


def _label_modes(ax, lam_all, scale):
    """Each distinct eigenvalue (Im ≥ 0) labelled with its value; neighbours on the (symlog)
    x axis get alternating offsets so close markers (−19, −21) are told apart; repeats ×n."""
    seen = []
    for z in sorted(lam_all, key=lambda z: z.real):
        if z.imag < 0 or any(abs(z - s) <= 1e-6 * scale for s in seen):
            continue
        seen.append(z)
    for k, z in enumerate(seen):
        count = int(np.sum(np.abs(lam_all - z) <= 1e-6 * scale))
        text = ("0" if z == 0 else f"{z.real:.3g}" if z.imag == 0
                else f"{z.real:.3g} ± {z.imag:.3g}j")
        if count > 1:
            text += f" (×{count})"
        up = 10 + 16 * (k % 2)
        ax.annotate(text, (z.real, z.imag), textcoords="offset points", xytext=(0, up),
                    ha="center", fontsize=7, color="0.25",
                    arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.5})


@styled
def eigenvalue_figure(md, title=""):
    """Eigenvalues in the complex plane, longitudinal (filled circles) and lateral (open squares)
    apart, each labelled with its value; repeated eigenvalues (the neutral ones) say their count.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    lam_all = np.array([m.eigenvalue for m in md])
    for group, style in (("longitudinal", {"marker": "o", "ms": 5}),
                         ("lateral", {"marker": "s", "ms": 9, "fillstyle": "none", "mew": 1.3})):
        lam = np.array([m.eigenvalue for m in md if m.group == group])
        if lam.size:
            ax.plot(lam.real, lam.imag, ls="none", label=group, **style)
    scale = max(1.0, float(np.max(np.abs(lam_all))))
    _label_modes(ax, lam_all, scale)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.4)
    ax.set_xscale("symlog", linthresh=1.0)
    lo, hi = _symlog_limits(lam_all.real, 1.0)
    ax.set_xlim(lo, hi)
    ax.set_xticks(_symlog_ticks(lo, hi))
    ax.xaxis.set_major_formatter(_plain_tick)
    ax.xaxis.set_minor_formatter(lambda *_: "")
    im = np.abs(lam_all.imag)
    top = 1.3 * float(np.max(im)) if np.max(im) > 0 else 1.0
    ax.set_ylim(-top, top)
    ax.set_xlabel("Re λ (1/s), symmetric log scale (linear for |Re λ| < 1)")
    ax.set_ylabel("Im λ (rad/s)")
    ax.legend(loc="lower left")
    ax.set_title(title or "eigenvalues of the cycle-averaged hover model")
    return fig


def wingbeat_means(t, x, period):
    """``(t_mid, mean, lo, hi)`` of ``x`` over each whole wingbeat of ``period`` s (the samples
    inside it, at least ``MIN_PER_BEAT`` of them), or ``None`` when too few samples per beat."""
    t, x = np.asarray(t), np.asarray(x)
    beat = np.floor((t - t[0]) / period + 1e-9).astype(int)
    whole = [k for k in np.unique(beat) if (t[0] + (k + 1) * period) <= t[-1] + 1e-9 * period]
    rows = [(t[0] + (k + 0.5) * period, x[beat == k]) for k in whole]
    rows = [(tm, v) for tm, v in rows if v.size >= MIN_PER_BEAT]
    if len(rows) < 2:
        return None
    return tuple(np.array(c) for c in zip(*[(tm, v.mean(), v.min(), v.max()) for tm, v in rows],
                                          strict=True))


MIN_PER_BEAT = 8  # fewer samples per wingbeat than this: no wingbeat means, the samples shown


def beat_curve(ax, t, x, period, label, colour, lw=1.0):
    """``x(t)`` as wingbeat means over a light band of each beat's range (``period`` s, enough
    samples per beat), else the samples as they are; ``True`` when banded."""
    means = None if period is None else wingbeat_means(t, x, period)
    if means is None:
        ax.plot(t, x, ".-", ms=2.5, lw=0.8 * lw, color=colour, label=label)
        return False
    tm, mean, lo, hi = means
    ax.fill_between(tm, lo, hi, color=colour, alpha=0.2, lw=0)
    ax.plot(tm, mean, "-", color=colour, lw=lw, label=f"{label} (wingbeat mean)")
    return True


@styled
def trajectory_figure(tr, title, period=None, reference_velocity_w=None):
    """Free flight: displacement and attitude change against time, and the path in space.

    Attitude is tilt and heading from the quaternion (:func:`flapjax.frames.tilt_heading`: no
    gimbal-lock jumps).  With the wingbeat ``period`` (s) and at least ``MIN_PER_BEAT`` samples
    per beat, the time curves are wingbeat means over a light band of the in-beat range.  With
    ``reference_velocity_w`` (m/s, W) the displacement is the departure from straight flight at
    that velocity.  The side and top views are drawn to equal scale.
    """
    from flapjax.frames import tilt_heading

    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10.0, 6.4), width_ratios=(1.35, 1.0))
    t = np.asarray(tr.t)
    pos = (np.asarray(tr.position_w) - np.asarray(tr.position_w)[0]) * 1e3
    ref = np.zeros(3) if reference_velocity_w is None else np.asarray(reference_velocity_w) * 1e3
    dep = pos - (t - t[0])[:, None] * ref[None, :]
    banded = False
    for k, (lab, c) in enumerate(zip("xyz", ("C0", "C1", "C2"), strict=True)):
        banded |= beat_curve(axes[0, 0], t, dep[:, k], period, lab, c)
    what = ("departure from straight flight at "
            f"{np.linalg.norm(ref) * 1e-3:.3g} m/s" if reference_velocity_w is not None
            else "displacement from the start")
    axes[0, 0].set_ylabel(f"{what},\nworld axes (mm)")
    tilt, heading = tilt_heading(tr.quat_wb)
    beat_curve(axes[1, 0], t, np.degrees(tilt), period, "tilt", "C3")
    beat_curve(axes[1, 0], t, np.degrees(heading), period, "heading", "C4")
    axes[1, 0].set_ylabel("attitude change from the start (deg)")
    axes[1, 0].set_xlabel("time (s)")
    axes[0, 0].set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.legend(ncols=3, fontsize=8)
    for ax, (i, j, name) in zip(axes[:, 1], ((0, 2, "side view"), (0, 1, "top view")),
                                strict=True):
        ax.plot(pos[:, i], pos[:, j], "-", lw=0.9, color="0.2")
        ax.plot(pos[:1, i], pos[:1, j], "o", color="C2", ms=5, label="start")
        ax.plot(pos[-1:, i], pos[-1:, j], "s", color="C3", ms=5, label="end")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[i]}, world (mm)")
        ax.set_ylabel(f"{'xyz'[j]}, world (mm)")
        ax.set_title(f"path, {name} (equal scale)", fontsize=9)
        ax.legend(fontsize=8)
    note = ("; lines: wingbeat means, bands: range within each beat" if banded else "")
    fig.suptitle(title + note)
    return fig
