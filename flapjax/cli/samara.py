"""Samara commands: ``stability`` (rotor coefficients, derivatives, hover, passive stability)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flapjax import report as rp


def register(sub):
    p = sub.add_parser("stability", help="samara rotor coefficients, derivatives and stability")
    p.add_argument("vehicle", nargs="?", default="samara", help="preset name (only samara)")
    p.add_argument("--json", action="store_true", help="print a JSON document in SI units")
    p.add_argument("--plot", type=Path, default=None, help="write the stability maps here")
    p.set_defaults(func=cmd_stability)


def stability_doc():
    from flapjax.vehicles import samara

    v = samara.vehicle()
    prm = samara.flight_parameters()
    base = {k: float(x) for k, x in prm.reduced().items()}
    red = np.asarray(samara.reduced_linear_model(**base).eigenvalues())
    dd = np.asarray(samara.reduced_linear_model(**base, drag_dominated=True).eigenvalues())
    _, full = samara.full_linearisation(prm)
    ct0, cq0 = samara.rotor_coefficients(inflow=False)
    cplx = lambda z: [[float(np.real(x)), float(np.imag(x))] for x in z]
    return v, base, {
        "vehicle": v.name,
        "C_T": float(prm.C_T), "C_Q": float(prm.C_Q), "C_T_no_inflow": ct0, "C_Q_no_inflow": cq0,
        "C_T_published": samara.PUBLISHED["C_T"], "C_Q_published": samara.PUBLISHED["C_Q"],
        "units": {"C_T": "N*s^2/rad^2", "C_Q": "N*m*s^2/rad^2", "b": "N*s/m", "b_z": "N*s/m",
                  "c": "N*m*s/rad", "kappa": "N*s^2/rad", "l_cp": "m", "Omega": "rad/s",
                  "I_d": "kg*m^2", "I_z": "kg*m^2", "m": "kg", "eigenvalues": "1/s"},
        "hover_spin_rate": float(-prm.hover_spin), "hover_thrust_each": float(prm.hover_thrust),
        "b_z": float(prm.b_z), "reduced_parameters": base,
        "passive_stability_closed_form": bool(samara.passive_stability(**base)),
        "eigenvalues_reduced": cplx(red), "eigenvalues_drag_dominated": cplx(dd),
        "eigenvalues_full_spinning_frame": cplx(full),
        "stable_reduced": bool(np.max(red.real) < 0),
        "stable_drag_dominated": bool(np.max(dd.real) < 0),
        "stable_full": bool(np.max(full.real) < 1e-12),
        "figures_of_merit_published": samara.figures_of_merit(),
    }


def cmd_stability(args):
    from flapjax.vehicles import samara

    if args.vehicle != "samara":
        raise ValueError(f"stability is defined for the samara only, got vehicle {args.vehicle!r}")
    v, base, doc = stability_doc()
    if args.plot is not None:
        from flapjax.vehicles.samara_dynamics import stability_figure

        maps = [
            samara.stability_map(base, "l_cp", np.linspace(-0.02, 0.05, 41), "Omega",
                                 -np.linspace(10.0, 60.0, 41)),
            samara.stability_map(base, "l_cp", np.linspace(-0.02, 0.05, 41), "kappa",
                                 np.linspace(-1e-3, 3e-3, 41)),
        ]
        rp.save_figure(stability_figure(maps), args.plot)
        doc["figure"] = str(args.plot)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    rows = [("C_T (BEMT, inflow)", doc["C_T"], doc["C_T"] / doc["C_T_published"]),
            ("C_Q (BEMT, inflow)", doc["C_Q"], doc["C_Q"] / doc["C_Q_published"]),
            ("C_T (no inflow)", doc["C_T_no_inflow"], doc["C_T_no_inflow"] / doc["C_T_published"]),
            ("C_Q (no inflow)", doc["C_Q_no_inflow"], doc["C_Q_no_inflow"] / doc["C_Q_published"])]
    print(rp.table(["coefficient", "value (SI)", "/ published"], rows))
    print(rp.table(["parameter", "value (SI)"], [(k, x) for k, x in base.items()]
                   + [("b_z", doc["b_z"]), ("hover |Omega| rad/s", doc["hover_spin_rate"]),
                      ("hover thrust each N", doc["hover_thrust_each"])]))
    for name in ("reduced", "drag_dominated", "full"):
        print(f"stable ({name}): {doc['stable_' + name]}")
    print(f"closed-form criterion (drag-dominated): {doc['passive_stability_closed_form']}")
    if args.plot is not None:
        print(f"figure: {args.plot}")
    return 0
