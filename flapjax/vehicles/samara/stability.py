"""Passive attitude stability of the samara over design grids: maps, figure, summary document.

:func:`stability_map` evaluates the reduced model (:mod:`flapjax.vehicles.samara.reduced`)
over a grid of two of its parameters by ``jax.vmap``; :func:`stability_doc`
gathers the rotor coefficients, the hover, the three models' eigenvalues and
the figures of merit that ``flapjax stability samara`` prints.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.vehicles.samara.dynamics import flight_parameters, full_linearisation
from flapjax.vehicles.samara.preset import PUBLISHED
from flapjax.vehicles.samara.preset import vehicle as samara_vehicle
from flapjax.vehicles.samara.reduced import (
    REDUCED_FIELDS,
    passive_stability,
    reduced_linear_model,
)
from flapjax.vehicles.samara.rotor import figures_of_merit, rotor_coefficients


def _map_points(base: dict, name_x, xs, name_y, ys, scale_with_spin: bool):
    gx, gy = jnp.meshgrid(jnp.asarray(xs, dtype=float), jnp.asarray(ys, dtype=float),
                          indexing="xy")
    pts = {k: jnp.full(gx.shape, jnp.asarray(v, dtype=float)) for k, v in base.items()}
    pts[name_x], pts[name_y] = gx, gy
    if scale_with_spin and "Omega" in (name_x, name_y):
        # quasi-steady rotor: the drag and damping derivatives grow with |Ω|
        k = jnp.abs(pts["Omega"]) / jnp.abs(jnp.asarray(base["Omega"], dtype=float))
        pts["b"], pts["c"] = pts["b"] * k, pts["c"] * k
    return pts


@jax.jit
def _map_eigs(pts):
    def one(p):
        full = reduced_linear_model(**p).max_real()
        dd = reduced_linear_model(**p, drag_dominated=True).max_real()
        return full, dd, passive_stability(**p)

    flat = jax.tree.map(jnp.ravel, pts)
    out = jax.vmap(one)(flat)
    shape = pts["I_d"].shape
    return tuple(o.reshape(shape) for o in out)


def stability_map(base: dict, name_x: str, xs, name_y: str, ys, *, scale_with_spin=True):
    """Stability over a grid of two reduced-model parameters, by ``jax.vmap``.

    ``base``: the eight reduced-model parameters (e.g. ``FlightParameters.reduced()``).
    Returns a dict of ``(len(ys), len(xs))`` arrays: ``max_real`` (full reduced
    model, 1/s), ``max_real_drag_dominated`` and ``closed_form`` (bool).  Along
    an ``Omega`` axis, ``b`` and ``c`` scale with ``|Ω|`` unless
    ``scale_with_spin=False``.
    """
    for name in (name_x, name_y):
        if name not in REDUCED_FIELDS:
            raise ValueError(f"unknown map parameter {name!r}; valid: {', '.join(REDUCED_FIELDS)}")
    missing = set(REDUCED_FIELDS) - set(base)
    if missing:
        raise ValueError(f"base design lacks {sorted(missing)}")
    base = {k: float(base[k]) for k in REDUCED_FIELDS}
    pts = _map_points(base, name_x, xs, name_y, ys, scale_with_spin)
    full, dd, closed = _map_eigs(pts)
    return {"x_name": name_x, "x": np.asarray(xs, dtype=float), "y_name": name_y,
            "y": np.asarray(ys, dtype=float), "max_real": np.asarray(full),
            "max_real_drag_dominated": np.asarray(dd), "closed_form": np.asarray(closed),
            "base": base}


_AXIS_LABEL = {"l_cp": ("l_cp (mm)", 1e3), "Omega": ("|Ω| (rad/s)", -1.0),
               "kappa": ("κ (mN·s²)", 1e3), "c": ("c (mN·m·s)", 1e3), "b": ("b (mN·s/m)", 1e3),
               "I_d": ("I_d (g·m²)", 1e3), "I_z": ("I_z (g·m²)", 1e3), "m": ("m (g)", 1e3)}


def stability_figure(maps, title="samara: passive attitude stability of the reduced near-hover "
                                  "model"):
    """One panel per map: max Re λ of the reduced model (one colour scale for all panels),
    its stability boundary, the closed-form (drag-dominated) boundary and the nominal design."""
    from matplotlib.colors import SymLogNorm
    from matplotlib.lines import Line2D

    from flapjax.figures import pyplot, styled

    @styled
    def draw():
        plt = pyplot()
        lim = max(float(np.max(np.abs(mp["max_real"]))) for mp in maps)
        norm = SymLogNorm(0.1, vmin=-lim, vmax=lim)  # one scale for all panels, sign kept
        fig, axes = plt.subplots(1, len(maps), figsize=(4.6 * len(maps) + 1.2, 4.2),
                                 squeeze=False)
        for ax, mp in zip(axes[0], maps, strict=True):
            pc = _panel(ax, mp, norm)
        bar = fig.colorbar(pc, ax=axes[0].tolist(), shrink=0.9)
        bar.set_label("max Re λ of the reduced model (1/s), symmetric log; < 0 stable")
        handles = [Line2D([], [], color="k", ls="--", label="reduced model: Re λ = 0"),
                   Line2D([], [], color="C2", lw=2, label="closed form, drag-dominated"),
                   Line2D([], [], color="k", marker="*", ls="none", ms=10,
                          markerfacecolor="gold", label="nominal design")]
        fig.legend(handles=handles, loc="outside lower center", ncols=3)
        fig.suptitle(title)
        return fig

    return draw()


def _panel(ax, mp, norm):
    (lx, kx), (ly, ky) = _AXIS_LABEL[mp["x_name"]], _AXIS_LABEL[mp["y_name"]]
    x, y = mp["x"] * kx, mp["y"] * ky
    pc = ax.pcolormesh(x, y, mp["max_real"], cmap="RdBu_r", norm=norm, shading="auto")
    ax.contour(x, y, mp["closed_form"].astype(float), levels=[0.5], colors="C2", linewidths=2)
    ax.contour(x, y, mp["max_real"], levels=[0.0], colors="k", linestyles="--")
    b = mp["base"]
    ax.plot(b[mp["x_name"]] * kx, b[mp["y_name"]] * ky, "*", color="k", markerfacecolor="gold",
            ms=12)
    nominal = float(reduced_linear_model(**b).max_real())
    ax.set_title(f"{ly.split(' (')[0]} against {lx.split(' (')[0]}; nominal: "
                 f"{'stable' if nominal < 0 else 'unstable'} (max Re λ = {nominal:+.3g} 1/s)")
    ax.set_xlabel(lx)
    ax.set_ylabel(ly)
    ax.grid(False)
    return pc


#: the models of ``flapjax stability``, what each keeps, and why their verdicts can differ
MODELS = (
    ("reduced", "reduced near-hover model: axisymmetric rotor (I_d = (I_x + I_y)/2), "
                "horizontal drift with its inertia"),
    ("drag_dominated", "reduced, drag-dominated: drift in equilibrium with the rotor drag "
                       "(m p̈ dropped)"),
    ("full", "full spinning model linearised in the spinning frame: the two-bladed rotor's "
             "own inertia (I_y ≈ I_x / 50); its neutral mode (|g_c| = 1) aside"),
)
WHY_THEY_DIFFER = (
    "the verdicts can differ: the reduced models average the rotor's inertia over a "
    "revolution (exact only for an axisymmetric rotor), and the drag-dominated one also drops "
    "the drift's inertia, which removes the slow pair; the full model keeps both, so its "
    "verdict is the one for the vehicle as modelled")


def stability_doc():
    """``(vehicle, reduced parameters, document)``: what ``flapjax stability samara`` reports (SI)."""
    v = samara_vehicle()
    prm = flight_parameters()
    base = {k: float(x) for k, x in prm.reduced().items()}
    red = np.asarray(reduced_linear_model(**base).eigenvalues())
    dd = np.asarray(reduced_linear_model(**base, drag_dominated=True).eigenvalues())
    _, full = full_linearisation(prm)
    ct0, cq0 = rotor_coefficients(inflow=False)
    cplx = lambda z: [[float(np.real(x)), float(np.imag(x))] for x in z]
    return v, base, {
        "vehicle": v.name,
        "C_T": float(prm.C_T), "C_Q": float(prm.C_Q), "C_T_no_inflow": ct0, "C_Q_no_inflow": cq0,
        "C_T_published": PUBLISHED["C_T"], "C_Q_published": PUBLISHED["C_Q"],
        "units": {"C_T": "N*s^2/rad^2", "C_Q": "N*m*s^2/rad^2", "b": "N*s/m", "b_z": "N*s/m",
                  "c": "N*m*s/rad", "kappa": "N*s^2/rad", "l_cp": "m", "Omega": "rad/s",
                  "I_d": "kg*m^2", "I_z": "kg*m^2", "m": "kg", "eigenvalues": "1/s",
                  "max_real": "1/s", "hover_spin_rate": "rad/s", "hover_thrust_each": "N"},
        "hover_spin_rate": float(-prm.hover_spin), "hover_thrust_each": float(prm.hover_thrust),
        "b_z": float(prm.b_z), "reduced_parameters": base,
        "passive_stability_closed_form": bool(passive_stability(**base)),
        "eigenvalues_reduced": cplx(red), "eigenvalues_drag_dominated": cplx(dd),
        "eigenvalues_full_spinning_frame": cplx(full),
        "stable_reduced": bool(np.max(red.real) < 0),
        "stable_drag_dominated": bool(np.max(dd.real) < 0),
        "stable_full": bool(np.max(full.real) < 1e-12),
        "max_real_reduced": float(np.max(red.real)),
        "max_real_drag_dominated": float(np.max(dd.real)),
        "max_real_full": float(np.max(full.real[np.abs(full) > 1e-9])),  # the neutral one aside
        "models": {name: what for name, what in MODELS},
        "why_the_verdicts_differ": WHY_THEY_DIFFER,
        "figures_of_merit_published": figures_of_merit(),
    }


def default_maps(base: dict):
    """The two maps ``flapjax stability --plot`` draws: l_cp against |Ω| and against κ."""
    l_cp = np.linspace(-0.02, 0.05, 41)
    return [stability_map(base, "l_cp", l_cp, "Omega", -np.linspace(10.0, 60.0, 41)),
            stability_map(base, "l_cp", l_cp, "kappa", np.linspace(-1e-3, 3e-3, 41))]
