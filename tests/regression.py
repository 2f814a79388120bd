"""Recorded outputs of the project, to catch unintended changes of any printed number.

``python tests/regression.py`` recomputes every value below and writes
``tests/data/regression.json``; the tests (``test_regression.py``, and the
Floquet and NDI checks beside their fixtures in ``test_periodic.py`` and
``test_samara.py``) recompute the same values and compare.  Arrays are compared
with a tolerance relative to their largest entry (entries that vanish by
symmetry are then held to the same absolute error): ``RTOL`` for the
fixed-step and algebraic results, ``RTOL_ADAPTIVE`` for metrics of
adaptive-step simulations.  Eigenvalues and multipliers are sorted by real,
then imaginary part.

Recorded with the hawkmoth in body axes parallel to its stroke plane (stroke
plane horizontal in hover).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

PATH = Path(__file__).parent / "data" / "regression.json"
RTOL = 1e-9
RTOL_ADAPTIVE = 1e-6
# the stability-map grids of `flapjax stability samara --plot`
MAP_AXES = (("l_cp", (-0.02, 0.05, 41), "Omega", (10.0, 60.0, 41)),
            ("l_cp", (-0.02, 0.05, 41), "kappa", (-1e-3, 3e-3, 41)))


def _sorted_complex(z):
    z = np.asarray(z, dtype=complex).ravel()
    z = z[np.lexsort((np.round(z.imag, 8), np.round(z.real, 8)))]
    return np.stack([z.real, z.imag], axis=-1)


def hawkmoth_values(moth, trim) -> dict:
    import flapjax

    lin = flapjax.linearize(moth, trim)
    return {
        "effectiveness_64": flapjax.control_effectiveness(moth, n_samples=64).matrix,
        "effectiveness_256": flapjax.control_effectiveness(moth, n_samples=256).matrix,
        "wrench_nominal_128": flapjax.averaged_wrench(moth),
        "trim_u": np.asarray(trim.u),
        "linear_eigenvalues": _sorted_complex(np.linalg.eigvals(np.asarray(lin.A))),
    }


def floquet_values(comparison) -> dict:
    return {
        "multipliers_wings_lumped": _sorted_complex(comparison.orbit_rigid.multipliers),
        "multipliers_wing_inertia": _sorted_complex(comparison.orbit_inertia.multipliers),
    }


def samara_values() -> dict:
    from flapjax.vehicles import samara

    _, base, doc = samara.stability_doc()
    out = {key: np.asarray(doc[key], dtype=float) for key in (
        "C_T", "C_Q", "C_T_no_inflow", "C_Q_no_inflow", "hover_spin_rate", "hover_thrust_each",
        "b_z", "eigenvalues_reduced", "eigenvalues_drag_dominated")}
    out["reduced_parameters"] = np.array([base[k] for k in sorted(base)])
    for i, (nx, (x0, x1, n_x), ny, (y0, y1, n_y)) in enumerate(MAP_AXES):
        ys = np.linspace(y0, y1, n_y) * (-1.0 if ny == "Omega" else 1.0)
        m = samara.stability_map(base, nx, np.linspace(x0, x1, n_x), ny, ys)
        corners = (slice(None, None, n_y - 1), slice(None, None, n_x - 1))
        out[f"map{i}_corners_max_real"] = m["max_real"][corners]
        out[f"map{i}_corners_max_real_drag_dominated"] = m["max_real_drag_dominated"][corners]
    return out


def passive_values(passive) -> dict:
    """The passive-pitch hawkmoth: averaged wrench (16 samples) and the hinge steady state."""
    import flapjax

    return {"passive_pitch_wrench_16": flapjax.averaged_wrench(passive, n_samples=16),
            "passive_pitch_z0": np.asarray(flapjax.periodic_steady_state(passive).flat)}


def ndi_values(run) -> dict:
    from flapjax.vehicles import samara

    m = samara.step_metrics(run)
    return {f"ndi_{k}": np.asarray(float(v)) for k, v in m.items()
            if not isinstance(v, (bool, np.bool_)) and np.isfinite(float(v))}


def load() -> dict:
    return {k: np.asarray(v) for k, v in json.loads(PATH.read_text())["values"].items()}


def assert_matches(values: dict, rtol: float = RTOL):
    ref = load()
    for key, value in values.items():
        want = ref[key]
        got = np.asarray(value, dtype=float)
        assert got.shape == want.shape, f"{key}: shape {got.shape} != recorded {want.shape}"
        scale = max(float(np.max(np.abs(want))), 1e-300)
        err = float(np.max(np.abs(got - want))) / scale
        assert err <= rtol, f"{key}: relative change {err:.3g} > {rtol:g}"


def _ndi_run():
    from flapjax.vehicles import samara

    # the fixture of test_samara.py
    return samara.lateral_step(samara.flight_parameters(), altitude=1.0, step=(0.2, 0.0),
                            t_step=1.0, t_final=18.0)


def main():
    import flapjax
    from flapjax.vehicles.hawkmoth import passive_pitch_vehicle

    moth = flapjax.vehicle("hawkmoth")
    trim = flapjax.hover_trim(moth)
    values = {**hawkmoth_values(moth, trim),
              **floquet_values(flapjax.compare_averaging(moth, trim)),
              **samara_values(), **ndi_values(_ndi_run()),
              **passive_values(passive_pitch_vehicle())}
    doc = {"source": "python tests/regression.py", "rtol": RTOL, "rtol_adaptive": RTOL_ADAPTIVE,
           "values": {k: np.asarray(v, dtype=float).tolist() for k, v in values.items()}}
    PATH.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {PATH} ({len(values)} entries)", file=sys.stderr)


if __name__ == "__main__":
    main()
