"""Stability derivatives: the averaged wrench's derivatives w.r.t. body velocity and rate.

At a trim ``u*`` the 6 × 6 matrix ``∂⟨F, M⟩/∂(u, v, w, p, q, r)`` is taken by
``jax.jacfwd`` of the cycle-averaged wrench (general strip path) with respect
to the body velocity ``v_b = (u, v, w)`` (m/s) and rate ``ω_b = (p, q, r)``
(rad/s), all in the body frame B (x forward, y left, z up) about the CoM.
Rows are named ``X, Y, Z`` (forces, N) and ``L, M, N`` (moments, N·m), so
``X_u = ∂Fx/∂u`` in N/(m/s) and ``M_q = ∂My/∂q`` in N·m/(rad/s).

Non-dimensional derivatives use the hovering-insect scaling of Sun & Xiong
(2005): reference speed the mean wingtip speed ``U = R ⟨|φ̇|⟩`` (``= 2ΦRf``
for a harmonic stroke of peak-to-peak amplitude ``Φ``), reference area ``S``
one wing's area, reference length the mean chord ``c̄ = S/R``; forces over
``ρU²S``, moments over ``ρU²Sc̄``, velocities over ``U`` and rates over
``U/c̄``.  So ``X_u⁺ = X_u/(ρUS)``, ``X_q⁺ = X_q/(ρUSc̄)``,
``M_u⁺ = M_u/(ρUSc̄)``, ``M_q⁺ = M_q/(ρUSc̄²)``.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.analysis import dispatch, steady_state
from flapjax.analysis.averaging import (
    DEFAULT_SAMPLES,
    averaged_wrench,
    checked_controls,
    member_rule,
    resolved_method,
    rule_for,
)
from flapjax.analysis.effectiveness import WRENCH_UNITS
from flapjax.analysis.trim import TrimError, TrimResult, failure_message, hover_trim
from flapjax.dynamics import coupled
from flapjax.text import table, unit_groups, zero_roundoff

FORCE_SYMBOLS = ("X", "Y", "Z", "L", "M", "N")
MOTION_SYMBOLS = ("u", "v", "w", "p", "q", "r")
MOTION_UNITS = ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
U_REF_IS = ("the hover reference speed: the mean wing-tip speed R <|dphi/dt|> = 2 Phi f R "
            "(Phi the peak-to-peak stroke, f the wingbeat frequency, R the wing length)")
OUTPUT_UNITS = WRENCH_UNITS


def derivative_names() -> tuple[str, ...]:
    """``X_u, X_v, …, N_r`` in row-major order."""
    return tuple(f"{a}_{b}" for a in FORCE_SYMBOLS for b in MOTION_SYMBOLS)


def _derivatives(vehicle, u, n_samples, method):
    """``(6, 6)`` ``∂⟨W⟩/∂(v_b, ω_b)`` at rest, controls ``u``."""
    def wrench(s):
        return averaged_wrench(vehicle, u, n_samples, velocity_b=s[:3], omega_b=s[3:],
                               method=method)

    return jax.jacfwd(wrench)(jnp.zeros(6))


def _driven_stroke(vehicle):
    """The state index of the stroke rate of the first wing when an actuator drives it, else None."""
    for act, member, start in coupled.layout(vehicle):
        if act.surface == 0 and member == 0 and act.index == 0:
            return start + 1
    return None


def _mean_tip_speed(vehicle, u, n_samples, method):
    """Mean wingtip speed ``R ⟨|φ̇|⟩ = 2ΦfR`` (m/s) of the first wing (``Φ`` its peak-to-peak
    stroke): from its kinematics, or, where an actuator drives the stroke (the RoboBee), from
    the actuators' tethered periodic steady state."""
    phase, weight = rule_for(vehicle, n_samples, method)
    driven = _driven_stroke(vehicle)
    if driven is not None:
        ss = steady_state.solve_steady_state(vehicle, u)
        rates = steady_state.states_at(vehicle, ss.z0, u, phase)[:, driven]
    else:
        p_left, _ = vehicle.controls.wing_params(u)
        first = vehicle.surfaces[0]
        phase, weight = member_rule(first, first.take(p_left), phase, weight)
        rates = vehicle.kinematics.angle_rates(jnp.asarray(phase), first.take(p_left))[1][0]
    return vehicle.wing.tip_radius * (jnp.asarray(weight) @ jnp.abs(rates))


def _derivatives_and_speed(vehicle, u, n_samples, method):
    return _derivatives(vehicle, u, n_samples, method), _mean_tip_speed(vehicle, u, n_samples,
                                                                         method)


@dataclasses.dataclass(frozen=True)
class StabilityDerivatives:
    """Dimensional (SI) and non-dimensional stability derivatives at a trim."""

    matrix: np.ndarray  # (6, 6) rows X Y Z L M N, columns u v w p q r, SI
    nondimensional: np.ndarray  # (6, 6), scaling of the module docstring
    reference: dict  # U_ref (m/s), S (m²), c_bar (m), R (m), rho (kg/m³), frequency (Hz)
    u_trim: np.ndarray
    vehicle_name: str = ""

    @property
    def names(self) -> tuple[str, ...]:
        return derivative_names()

    def __getitem__(self, name: str) -> float:
        return float(self.matrix.reshape(-1)[self._flat(name)])

    def nondim(self, name: str) -> float:
        return float(self.nondimensional.reshape(-1)[self._flat(name)])

    def unit(self, name: str) -> str:
        i, j = divmod(self._flat(name), 6)
        return f"{OUTPUT_UNITS[i]}/({MOTION_UNITS[j]})"

    def _flat(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(
                f"unknown stability derivative {name!r}; names are X_u … N_r "
                f"(forces X Y Z, moments L M N; motions u v w p q r)"
            ) from None

    def as_dict(self) -> dict[str, float]:
        return {n: float(x) for n, x in zip(self.names, self.matrix.reshape(-1), strict=True)}

    def units(self) -> dict[str, str]:
        """Unit of each dimensional derivative: its output's unit per its motion's unit."""
        return {n: f"{OUTPUT_UNITS[k // 6]}/({MOTION_UNITS[k % 6]})"
                for k, n in enumerate(self.names)}

    def to_dict(self) -> dict:
        return {
            "vehicle": self.vehicle_name,
            "derivatives_units": self.units(),
            "nondimensional_derivatives_units": "-",
            "units": {"matrix": "row_units[i]/(column_units[j])", "nondimensional": "-",
                      "reference": "as the key's suffix",
                      "u_trim": "SI unit of each control input of the vehicle"},
            "rows": list(FORCE_SYMBOLS), "columns": list(MOTION_SYMBOLS),
            "row_units": list(OUTPUT_UNITS), "column_units": list(MOTION_UNITS),
            "matrix": self.matrix.tolist(), "nondimensional": self.nondimensional.tolist(),
            "derivatives": self.as_dict(),
            "nondimensional_derivatives": {
                n: float(x) for n, x in zip(self.names, self.nondimensional.reshape(-1), strict=True)
            },
            "reference": dict(self.reference),
            "scaling": "forces / (rho U^2 S), moments / (rho U^2 S c_bar), velocities / U, "
                       "rates / (U / c_bar); U = U_ref = 2 Phi f R, the mean wing-tip speed (hover "
                       "has no flight speed), S = one wing's area, c_bar = S / R",
            "u_trim": self.u_trim.tolist(),
            **({} if np.all(np.isfinite(self.nondimensional)) else {"nondimensional_null_reason": (
                "the reference speed U_ref (mean wing-tip speed) is zero: nothing sweeps the wing")}),
        }

    def table(self, nondimensional: bool = False) -> str:
        m = self.nondimensional if nondimensional else self.matrix
        m = zero_roundoff(m, unit_groups(OUTPUT_UNITS, MOTION_UNITS))  # round-off written 0
        rows = [[FORCE_SYMBOLS[i] + ("" if nondimensional else f" [{OUTPUT_UNITS[i]}]")]
                + [float(x) for x in m[i]] for i in range(6)]
        heads = ["d/d"] + [s + ("+" if nondimensional else f" [{u}]")
                           for s, u in zip(MOTION_SYMBOLS, MOTION_UNITS, strict=True)]
        return table(heads, rows)


def nondimensionalise(matrix, u_ref, area, c_bar, rho):
    """Apply the scaling of the module docstring to a (6, 6) SI matrix."""
    q = rho * u_ref**2 * area
    out = np.array([q] * 3 + [q * c_bar] * 3)
    motion = np.array([u_ref] * 3 + [u_ref / c_bar] * 3)
    return np.asarray(matrix) * motion[None, :] / out[:, None]


def from_linear_model(vehicle, linear) -> np.ndarray:
    """``(6, 6)`` ``∂⟨W⟩/∂(v_b, ω_b)`` read off the averaged model's ``A`` at hover
    (:mod:`flapjax.analysis.linearize`): at rest ``ω_b × v_b`` and ``ω_b × J ω_b`` have zero
    derivatives, so ``∂v̇_b/∂(v_b, ω_b) = (∂⟨F⟩/∂(v_b, ω_b))/m`` and
    ``∂ω̇_b/∂(v_b, ω_b) = J⁻¹ ∂⟨M⟩/∂(v_b, ω_b)``."""
    a = np.asarray(linear.A, dtype=float)
    return np.vstack([float(vehicle.mass) * a[6:9, 6:12],
                      np.asarray(vehicle.inertia_b, dtype=float) @ a[9:12, 6:12]])


def stability_derivatives(vehicle, trim=None, *, n_samples=None, method=None,
                          linear=None) -> StabilityDerivatives:
    """Stability derivatives at a trim (default :func:`~flapjax.analysis.trim.hover_trim`).

    ``trim`` may be a converged ``TrimResult`` or a control vector (SI).  ``linear``: the
    :class:`~flapjax.analysis.linearize.LinearModel` of this vehicle at this trim with the
    same rule, if one is at hand: the derivatives are read off its ``A``
    (:func:`from_linear_model`) instead of compiling their own Jacobian.
    """
    if trim is None:
        trim = hover_trim(vehicle)
    if isinstance(trim, TrimResult):
        if np.ndim(trim.converged) != 0:
            raise ValueError("stability_derivatives takes a single trim; index the batch first")
        if not bool(trim.converged):
            raise TrimError("no stability derivatives: " + failure_message(trim, vehicle), trim)
        u = jnp.asarray(trim.u)
        n = trim.n_samples if n_samples is None else n_samples
        method = trim.method if method is None else method
    else:
        u = checked_controls(vehicle, trim)
        n = DEFAULT_SAMPLES if n_samples is None else n_samples
        method = "auto" if method is None else method
    static = (int(n), resolved_method(vehicle, method))
    if linear is None:
        d, u_ref = dispatch.call(_derivatives_and_speed, vehicle, jnp.asarray(u), static=static,
                                 recheck=True)
    else:
        if getattr(linear, "A", None) is None or np.shape(linear.A) != (12, 12):
            raise ValueError(f"linear must be the LinearModel of flapjax.linearize (12 states), "
                             f"got {type(linear).__name__}")
        if linear.u_trim is None or not np.array_equal(np.asarray(linear.u_trim), np.asarray(u)):
            raise ValueError("linear: a linear model about other controls "
                             f"({linear.u_trim}) than the trim's ({np.asarray(u)})")
        d = from_linear_model(vehicle, linear)
        u_ref = dispatch.call(_mean_tip_speed, vehicle, jnp.asarray(u), static=static, recheck=True)
    area = float(vehicle.wing.area)
    radius = float(vehicle.wing.tip_radius)
    c_bar = area / radius
    rho = float(vehicle.aero.rho)
    p_left, _ = vehicle.controls.wing_params(u)
    f = float(vehicle.kinematics.frequency(p_left))
    ref = {"U_ref_m_s": float(u_ref), "S_m2": area, "c_bar_m": c_bar, "R_m": radius,
           "rho_kg_m3": rho, "frequency_Hz": f,
           "stroke_peak_to_peak_rad": float(u_ref) / (2 * f * radius),
           "U_ref_is": U_REF_IS}
    d = np.asarray(d)
    if not float(u_ref) > 0:  # nothing sweeps the wing: no speed to scale by
        nondim = np.full((6, 6), np.nan)
    else:
        nondim = nondimensionalise(d, float(u_ref), area, c_bar, rho)
    return StabilityDerivatives(
        matrix=d, nondimensional=nondim,
        reference=ref, u_trim=np.asarray(u), vehicle_name=vehicle.name,
    )
