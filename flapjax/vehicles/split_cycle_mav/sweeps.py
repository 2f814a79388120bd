"""Open-loop sweeps of the split-cycle MAV, as in the publication: each primary input alone.

A *symmetric* input moves both wings alike (``X_r = X_l = x``), a
*differential* one oppositely (``X_r = +x/2``, ``X_l = −x/2``, so
``x = X_r − X_l``).  Each sweep pairs an input with the wrench component it
chiefly controls:

=====================  =====================  ==============
input                  range                  component
=====================  =====================  ==============
symmetric Δω           ±0.3 ω₀                Fz (lift)
differential Δω        ±0.3 ω₀                Mx (roll)
symmetric δ            ±0.3 ω₀                Fx (forward)
differential δ         ±0.3 ω₀                Mz (yaw)
symmetric η            ±0.175 rad             My (pitch)
differential η         ±0.175 rad             Mz (yaw)
=====================  =====================  ==============

:func:`open_loop_sweeps` evaluates the simple and the blade-element model
(cycle averages by :func:`flapjax.analysis.sweep.sweep_batch`) and the linear
control-design model ``W₀ + B u`` with ``B`` the simple model's effectiveness at
hover; :func:`sweep_figure` draws them, one panel per input.
"""

from __future__ import annotations

import numpy as np

from flapjax.analysis.effectiveness import WRENCH_NAMES, control_effectiveness
from flapjax.analysis.sweep import sweep_batch
from flapjax.vehicles.split_cycle_mav.preset import ETA_RANGE, SPLIT_RANGE, hover_omega, vehicle

#: (label, per-wing input, kind, wrench component)
PRIMARY = (
    ("symmetric Δω", "d_omega", "sym", "Fz"),
    ("differential Δω", "d_omega", "diff", "Mx"),
    ("symmetric δ", "delta", "sym", "Fx"),
    ("differential δ", "delta", "diff", "Mz"),
    ("symmetric η", "eta", "sym", "My"),
    ("differential η", "eta", "diff", "Mz"),
)
_COLUMNS = {"d_omega": (0, 3), "delta": (1, 4), "eta": (2, 5)}  # (right, left)


def input_values(name: str, omega0: float, n_points: int) -> np.ndarray:
    """The publication's range of ``name`` (SI): ±0.3 ω₀ for Δω and δ, ±0.175 rad for η."""
    if n_points < 2:
        raise ValueError(f"n_points must be ≥ 2, got {n_points}")
    half = ETA_RANGE if name == "eta" else SPLIT_RANGE * omega0
    return np.linspace(-half, half, int(n_points))


def control_rows(name: str, kind: str, values) -> np.ndarray:
    """Control grid ``(m, 6)`` moving input ``name`` symmetrically or differentially."""
    right, left = _COLUMNS[name]
    rows = np.zeros((len(values), 6))
    k = (1.0, 1.0) if kind == "sym" else (0.5, -0.5)
    rows[:, right], rows[:, left] = k[0] * np.asarray(values), k[1] * np.asarray(values)
    return rows


def open_loop_sweeps(n_points: int = 11, n_samples: int = 64, n_strips: int = 8) -> dict:
    """Averaged wrench against each primary input for the three models (SI).

    Returns ``{"omega0": {model: rad/s}, "sweeps": [dict(label, input, kind, component,
    values, simple, blade_element, linear)]}``, the last three the component (N or N·m)
    at each value; ``values`` in SI (rad/s or rad).
    """
    models = {m: vehicle(m, n_strips=n_strips) for m in ("simple", "blade_element")}
    omega0 = hover_omega("simple", n_strips)
    design = control_effectiveness(models["simple"], n_samples=n_samples)
    grids, rows = [], []
    for label, name, kind, comp in PRIMARY:
        values = input_values(name, omega0, n_points)
        grids.append((label, name, kind, comp, values))
        rows.append(control_rows(name, kind, values))
    us = np.concatenate(rows)
    out = {m: sweep_batch(v, us, n_samples) for m, v in models.items()}
    linear = np.asarray(design.wrench0)[None, :] + us @ np.asarray(design.matrix).T
    sweeps = []
    for k, (label, name, kind, comp, values) in enumerate(grids):
        sl, j = slice(k * n_points, (k + 1) * n_points), WRENCH_NAMES.index(comp)
        sweeps.append(dict(label=label, input=name, kind=kind, component=comp, values=values,
                           simple=out["simple"][sl, j], blade_element=out["blade_element"][sl, j],
                           linear=linear[sl, j]))
    return {"omega0": {m: hover_omega(m, n_strips) for m in models}, "sweeps": sweeps}


def sweep_figure(result: dict, title: str = "split-cycle MAV: open-loop sweeps"):
    """One panel per primary input: simple, blade-element and linear model."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    omega0 = result["omega0"]["simple"]
    fig, axes = plt.subplots(2, 3, figsize=(13.0, 7.5))
    for ax, s in zip(axes.ravel(), result["sweeps"], strict=True):
        is_angle = s["input"] == "eta"
        x = np.degrees(s["values"]) if is_angle else s["values"] / omega0
        force = s["component"].startswith("F")
        k, unit = (1e3, "mN") if force else (1e6, "mN·mm")
        ax.plot(x, k * s["simple"], "o-", ms=3, label="simple (k φ̇²)")
        ax.plot(x, k * s["blade_element"], "s-", ms=3, label="blade element")
        ax.plot(x, k * s["linear"], "k--", lw=1, label="linear design model")
        name = {"d_omega": "Δω", "delta": "δ", "eta": "η"}[s["input"]]
        ax.set_xlabel(f"{s['label']}: {name} [deg]" if is_angle else f"{s['label']}: {name}/ω₀ [-]")
        ax.set_ylabel(f"{s['component']} [{unit}]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{title} (ω₀ = {omega0 / (2 * np.pi):.2f} Hz simple, "
                 f"{result['omega0']['blade_element'] / (2 * np.pi):.2f} Hz blade element)")
    fig.tight_layout()
    return fig
