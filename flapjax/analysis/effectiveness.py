"""Control effectiveness ``B = ∂⟨F, M⟩/∂u`` by forward-mode differentiation.

The controls enter only through the affine per-wing map of the
:class:`~flapjax.controls.ControlSpace` (``p = A u + b``), so

    B = J_left A_left + J_right A_right,   J_side = ∂⟨W_side⟩/∂p_side,

and each ``J_side`` needs one ``jax.jvp`` per kinematic parameter that some
input actually moves (six for the hawkmoth, not twelve), each through one wing
only.  The tangents are mapped with ``jax.lax.map`` (loop-invariant primal work
is hoisted by XLA); ``jax.jacfwd`` of :func:`averaged_wrench` gives the same
matrix and is what the tests compare against.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.aero.wrench import both_members
from flapjax.analysis import dispatch
from flapjax.analysis.averaging import (
    DEFAULT_SAMPLES,
    _opt,
    averaged_wing_wrench,
    averaged_wrench,
    concrete_controls,
    resolved_method,
    rule_for,
    side_average,
)
from flapjax.controls import display_unit
from flapjax.text import table, unit_groups, zero_roundoff

WRENCH_NAMES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
WRENCH_UNITS = ("N", "N", "N", "N*m", "N*m", "N*m")


@dataclasses.dataclass(frozen=True)
class Effectiveness:
    """A 6 × n control-effectiveness matrix with its row and column names (SI)."""

    matrix: np.ndarray  # (6, n): d(wrench_i)/d(u_j), SI per SI input unit
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    input_units: tuple[str, ...]
    output_units: tuple[str, ...]
    u0: np.ndarray
    wrench0: np.ndarray  # averaged wrench at u0

    def __repr__(self) -> str:
        """A short table in SI per SI input unit, round-off written 0
        (:data:`flapjax.text.ROUNDOFF_TOL` of its unit group)."""
        try:
            m = zero_roundoff(np.asarray(self.matrix),
                              unit_groups(self.output_units, self.input_units))
        except Exception:  # traced: no values to show
            return f"Effectiveness({len(self.outputs)} x {len(self.inputs)}, traced)"
        heads = ["d/d"] + [f"{n} [/{u}]" for n, u in zip(self.inputs, self.input_units, strict=True)]
        rows = [[f"{o} [{u}]"] + [float(x) for x in m[i]]
                for i, (o, u) in enumerate(zip(self.outputs, self.output_units, strict=True))]
        return "Effectiveness (SI):\n" + table(heads, rows, floatfmt="{:.4g}")

    __str__ = __repr__

    def column(self, name: str) -> np.ndarray:
        return self.matrix[:, self.inputs.index(name)]

    def entry(self, output: str, input: str) -> float:
        return float(self.matrix[self.outputs.index(output), self.inputs.index(input)])

    def to_dict(self) -> dict:
        return {
            "inputs": list(self.inputs),
            "input_units": list(self.input_units),
            "outputs": list(self.outputs),
            "output_units": list(self.output_units),
            "matrix": np.asarray(self.matrix).tolist(),
            "matrix_units": [
                [f"{o}/{i}" for i in self.input_units] for o in self.output_units
            ],
            "u0": np.asarray(self.u0).tolist(),
            "u0_units": list(self.input_units),
            "wrench0": np.asarray(self.wrench0).tolist(),
            "wrench0_units": list(self.output_units),
        }

    def display_matrix(self) -> np.ndarray:
        """Matrix in mN and mN·mm per display unit of each input (e.g. per degree)."""
        out_k = np.array([1e3 if u == "N" else 1e6 for u in self.output_units])
        in_k = np.array([display_unit(u)[1] for u in self.input_units])
        return self.matrix * out_k[:, None] / in_k[None, :]


def _moved(surface, active):
    """Indices (within the surface's slice) and global rows of the parameters some input moves."""
    lo, hi = surface.params if surface.params is not None else (0, None)
    rows = [i for i in active if i >= lo and (hi is None or i < hi)]
    return np.asarray([i - lo for i in rows], dtype=int), np.asarray(rows, dtype=int)


def surface_effectiveness(surface, controls, params, phase, weight, v_b=None, w_b=None):
    """``∂⟨W_surface⟩/∂u`` (6, n) of one surface's two members, by one ``jvp`` per moved parameter."""
    local, rows = _moved(surface, controls.active)
    if rows.size == 0:
        return jnp.zeros((6, controls.size))
    a_side = (controls.A_left[rows], controls.A_right[rows])
    basis = jnp.eye(params[0].shape[0])[local]

    def side(member, lag, vb, wb):
        g = lambda q: side_average(surface, q, np.asarray(phase) + lag, weight, vb, wb)
        jac = jax.lax.map(lambda e: jax.jvp(g, (params[member],), (e,))[1], basis)  # (k, 6)
        return (jac.T @ a_side[member]).T  # (n, 6)

    return both_members(surface, side, v_b, w_b).T


def _effectiveness(vehicle, u, v_b, w_b, n_samples, method):
    """``(wrench, B)`` at ``u`` (the body of :func:`control_effectiveness`)."""
    if vehicle.has_states:  # through the actuators' (and aero states') periodic steady state
        avg = lambda x: averaged_wrench(vehicle, x, n_samples, velocity_b=v_b, omega_b=w_b,
                                        method=method)
        matrix, wrench = jax.jacfwd(lambda x: (avg(x),) * 2, has_aux=True)(u)
        return wrench, matrix  # one forward pass gives both (two would compile two solves)
    phase, weight = rule_for(vehicle, n_samples, method)
    c = vehicle.controls
    p_left, p_right = c.wing_params(u)
    matrix = sum(
        surface_effectiveness(s, c, (s.take(p_left), s.take(p_right)), phase, weight, v_b, w_b)
        for s in vehicle.surfaces
    )
    wrench0 = averaged_wing_wrench(vehicle, p_left, p_right, phase, weight, v_b, w_b)
    if vehicle.thrusters is not None:
        extra = lambda x: vehicle.thrusters.averaged_wrench(vehicle, x, v_b, w_b)
        wrench0 = wrench0 + extra(u)
        matrix = matrix + jax.jacfwd(extra)(u)
    return wrench0, matrix



def control_effectiveness(
    vehicle, u0=None, n_samples: int = DEFAULT_SAMPLES, *, velocity_b=None, omega_b=None,
    method: str = "auto",
) -> Effectiveness:
    """Control-effectiveness matrix ``∂⟨F, M⟩/∂u`` (6 × n_inputs) at ``u0`` (default nominal).

    Traceable like :func:`~flapjax.averaged_wrench`: under a trace the fields
    of the result are traced arrays.
    """
    u = concrete_controls(vehicle, u0)
    wrench0, matrix = dispatch.call(
        _effectiveness, vehicle, u, _opt(velocity_b), _opt(omega_b),
        static=(int(n_samples), resolved_method(vehicle, method)), recheck=True,
    )
    c = vehicle.controls
    out = (lambda x: x) if isinstance(matrix, jax.core.Tracer) else np.asarray
    return Effectiveness(
        matrix=out(matrix),
        inputs=c.names,
        outputs=WRENCH_NAMES,
        input_units=c.units,
        output_units=WRENCH_UNITS,
        u0=out(u),
        wrench0=out(wrench0),
    )
