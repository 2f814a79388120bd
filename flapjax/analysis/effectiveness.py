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

from flapjax.aero.wrench import paired_state
from flapjax.analysis import dispatch
from flapjax.analysis.averaging import (
    DEFAULT_SAMPLES,
    _opt,
    averaged_wing_wrench,
    concrete_controls,
    rule_for,
    second_wing_phase,
    side_average,
)
from flapjax.controls import display_unit
from flapjax.frames import pair_wrench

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
            "wrench0": np.asarray(self.wrench0).tolist(),
        }

    def display_matrix(self) -> np.ndarray:
        """Matrix in mN and mN·mm per display unit of each input (e.g. per degree)."""
        out_k = np.array([1e3 if u == "N" else 1e6 for u in self.output_units])
        in_k = np.array([display_unit(u)[1] for u in self.input_units])
        return self.matrix * out_k[:, None] / in_k[None, :]


def effectiveness_traced(vehicle, u, v_b=None, w_b=None, *, n_samples, method="auto"):
    """Traceable ``(wrench, B)`` at ``u``."""
    phase, weight = rule_for(vehicle, n_samples, method)
    used = np.asarray(vehicle.controls.active)
    p_left, p_right = vehicle.controls.wing_params(u)
    basis = jnp.eye(p_left.shape[0])[used]

    def side_jacobian(p, ph, vb, wb):
        g = lambda q: side_average(vehicle, q, ph, weight, vb, wb)
        return jax.lax.map(lambda e: jax.jvp(g, (p,), (e,))[1], basis).T  # (6, k)

    j_left = side_jacobian(p_left, phase, v_b, w_b)
    j_right = side_jacobian(
        p_right, second_wing_phase(vehicle, phase), *paired_state(vehicle, v_b, w_b)
    )
    j_right = pair_wrench(vehicle.pairing, j_right.T).T
    c = vehicle.controls
    matrix = j_left @ c.A_left[used] + j_right @ c.A_right[used]
    wrench0 = averaged_wing_wrench(vehicle, p_left, p_right, phase, weight, v_b, w_b)
    if vehicle.thrusters is not None:
        extra = lambda x: vehicle.thrusters.averaged_wrench(vehicle, x, v_b, w_b)
        wrench0 = wrench0 + extra(u)
        matrix = matrix + jax.jacfwd(extra)(u)
    return wrench0, matrix


def _effectiveness(vehicle, u, v_b, w_b, n_samples, method):
    return effectiveness_traced(vehicle, u, v_b, w_b, n_samples=n_samples, method=method)


def control_effectiveness(
    vehicle, u0=None, n_samples: int = DEFAULT_SAMPLES, *, velocity_b=None, omega_b=None,
    method: str = "auto",
) -> Effectiveness:
    """Control-effectiveness matrix ``∂⟨F, M⟩/∂u`` (6 × n_inputs) at ``u0`` (default nominal)."""
    u = concrete_controls(vehicle, u0)
    wrench0, matrix = dispatch.call(
        _effectiveness, vehicle, u, _opt(velocity_b), _opt(omega_b),
        static=(int(n_samples), method),
    )
    c = vehicle.controls
    return Effectiveness(
        matrix=np.asarray(matrix),
        inputs=c.names,
        outputs=WRENCH_NAMES,
        input_units=c.units,
        output_units=WRENCH_UNITS,
        u0=np.asarray(u),
        wrench0=np.asarray(wrench0),
    )
