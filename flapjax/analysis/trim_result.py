"""Hover-trim results: :class:`TrimResult`, its status, and the account of a failed trim.

``TrimResult.status`` is a :class:`flapjax.status.Status`: ``successful``, the
solver's own outcome promoted (e.g. ``nonlinear_max_steps_reached``,
``nonlinear_divergence``), ``residual_too_large`` (the solver stopped above the
tolerance, as Levenberg–Marquardt does at a non-zero minimum),
``nonfinite``, ``outside_limits`` or, with ``bounds="ranges"``,
``outside_ranges``.  ``converged`` is ``status == successful``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS
from flapjax.controls import display_unit
from flapjax.frames import rotmat_to_euler_zyx
from flapjax.status import Status, TrimError
from flapjax.text import table

ATTITUDE_NAMES = ("pitch", "roll")


class TrimResult(eqx.Module):
    """A hover trim.  Arrays gain a leading axis when trims are vmapped.

    ``u``: full control vector (SI); ``x``: free variables in the order of
    ``free`` (SI inputs, rad angles); ``attitude``: (pitch, roll) perturbations
    of the hover attitude (rad, zero unless free); ``attitude_wb``: trimmed
    ``R_wb``; ``residual``: (6,) in N and N·m, B about the CoM; ``iterations``;
    ``status`` (:class:`~flapjax.status.Status`; ``converged`` is its success);
    ``solver_status``: the solver's own outcome; ``outside_range`` /
    ``outside_limits`` per free variable.
    """

    u: jnp.ndarray
    x: jnp.ndarray
    attitude: jnp.ndarray
    attitude_wb: jnp.ndarray
    residual: jnp.ndarray
    scaled_residual: jnp.ndarray
    iterations: jnp.ndarray
    status: Status
    solver_status: Status
    outside_range: jnp.ndarray
    outside_limits: jnp.ndarray
    free: tuple[str, ...] = eqx.field(static=True)
    equations: tuple[str, ...] = eqx.field(static=True)
    solver: str = eqx.field(static=True)
    vehicle_name: str = eqx.field(static=True)
    tol: float = eqx.field(static=True)  # on the scaled residual
    n_samples: int = eqx.field(static=True)  # quadrature samples per wingbeat
    method: str = eqx.field(static=True)

    @property
    def converged(self):
        """``status == successful`` (bool array, batched like the result)."""
        return st.ok(self.status)

    @property
    def solver_success(self):
        """Did the solver itself report success (it may still stop above ``tol``)?"""
        return st.ok(self.solver_status)

    def __repr__(self) -> str:
        """A short table (free values, residual); a batch says its shape and how many converged."""
        try:
            batch = np.shape(np.asarray(self.converged))
            ok = np.asarray(self.converged)
        except Exception:  # traced: no values to show
            return f"TrimResult({self.vehicle_name}, traced)"
        head = f"TrimResult({self.vehicle_name}, {self.solver}, solved {', '.join(self.equations)})"
        if batch:
            return f"{head}: batch {batch}, {int(ok.sum())} of {ok.size} converged"
        rows = [(n, float(x), "rad" if n in ATTITUDE_NAMES else "SI")
                for n, x in zip(self.free, np.asarray(self.x), strict=True)]
        res = [(n, float(x), u) for n, x, u in zip(WRENCH_NAMES, np.asarray(self.residual),
                                                   WRENCH_UNITS, strict=True)]
        return "\n".join([
            f"{head}: {st.name(self.status)} after {int(self.iterations)} iterations",
            table(["free", "value", "unit"], rows),
            table(["residual", "value", "unit"], res)])

    __str__ = __repr__

    def value(self, name: str):
        """Trimmed value of one free variable (SI / rad)."""
        return self.x[..., self.free.index(name)]

    def to_dict(self) -> dict:
        """SI document of a single (not batched) trim."""
        return {
            "vehicle": self.vehicle_name,
            "converged": bool(self.converged),
            "status": st.name(self.status),
            "solver": self.solver,
            "iterations": int(self.iterations),
            "free": list(self.free),
            "free_values": [float(v) for v in np.asarray(self.x)],
            "equations_solved": list(self.equations),
            "u": np.asarray(self.u).tolist(),
            "attitude_change_pitch_roll_rad": np.asarray(self.attitude).tolist(),
            "attitude_wb": np.asarray(self.attitude_wb).tolist(),
            "attitude_euler_zyx_rad": dict(zip(
                ("yaw", "pitch", "roll"),
                np.asarray(rotmat_to_euler_zyx(np.asarray(self.attitude_wb))).tolist(),
                strict=True)),
            "residual": np.asarray(self.residual).tolist(),
            "residual_names": list(WRENCH_NAMES),
            "residual_units": list(WRENCH_UNITS),
            "outside_range": [n for n, b in zip(self.free, np.asarray(self.outside_range),
                                                strict=True) if b],
            "outside_limits": [n for n, b in zip(self.free, np.asarray(self.outside_limits),
                                                 strict=True) if b],
            "units": {
                "free_values": "SI unit of each input (see free_units where given); rad for "
                               "pitch and roll",
                "u": "SI unit of each control input",
                "attitude_change_pitch_roll_rad": "rad, from the vehicle's hover attitude "
                                                  "(zero unless pitch/roll are free)",
                "attitude_wb": "-, rotation matrix body to world (the attitude trimmed)",
                "attitude_euler_zyx_rad": "rad, of attitude_wb; positive pitch is nose-down",
                "residual": "N, N, N, N*m, N*m, N*m (body axes, about the CoM)",
            },
        }



def within_ranges(result: TrimResult) -> TrimResult:
    """The result with success also requiring the free inputs inside their ranges."""
    status = st.where_ok(result.status, jnp.any(result.outside_range, axis=-1), Status.outside_ranges)
    return eqx.tree_at(lambda r: r.status, result, status)


def _fmt_value(vehicle, name, value):
    if name in ATTITUDE_NAMES:
        return f"{np.degrees(value):.4g} deg"
    unit, k = display_unit(vehicle.controls.units[vehicle.controls.index(name)])
    return f"{value * k:.4g} {unit}"


def _fmt_range(vehicle, name, which):
    j = vehicle.controls.index(name)
    unit, k = display_unit(vehicle.controls.units[j])
    lo, hi = np.asarray(getattr(vehicle.controls, which))[j] * k
    return f"{lo:.4g} to {hi:.4g} {unit}"


def _nonfinite_cause(vehicle, u) -> str:
    """Why the average at the last iterate ``u`` is not finite: a failed guard inside it
    (an actuator steady state or an inflow that did not close, :mod:`flapjax.status`),
    recomputed with the guards raising."""
    from flapjax.analysis.averaging import averaged_wrench

    try:
        averaged_wrench(vehicle, np.asarray(u))
    except Exception as err:  # the guard's own message
        lines = [ln.strip() for ln in str(err).splitlines() if "did not" in ln or "needs" in ln]
        return "the cycle average there is not finite: " + (lines[0] if lines else
                                                             str(err).splitlines()[0])
    return "the cycle average there is not finite"


def failure_message(result: TrimResult, vehicle) -> str:
    """A one-paragraph account of why a (concrete, single) trim failed."""
    scaled = np.asarray(result.scaled_residual)
    res = np.asarray(result.residual)
    i = int(np.argmax(np.abs(scaled)))
    unit = WRENCH_UNITS[i]
    parts = [
        f"hover trim of {vehicle.name} failed (status {st.name(result.status)}; {result.solver}, "
        f"{int(result.iterations)} iterations, solver: {st.name(result.solver_status)}; free: "
        f"{', '.join(result.free)}): largest residual {WRENCH_NAMES[i]} = "
        f"{res[i]:.4g} {unit} ({abs(scaled[i]):.2g} of weight{'' if i < 3 else ' x wing length'}, "
        f"tolerance {result.tol:.0e})"
    ]
    x = np.asarray(result.x)
    over_lim = [n for n, b in zip(result.free, np.asarray(result.outside_limits), strict=True) if b]
    over_rng = [n for n, b in zip(result.free, np.asarray(result.outside_range), strict=True) if b]
    if over_lim:
        parts.append("beyond physical limits: " + "; ".join(
            f"{n} = {_fmt_value(vehicle, n, x[result.free.index(n)])}"
            + (f" (limits {_fmt_range(vehicle, n, 'limits')})" if n not in ATTITUDE_NAMES
               else " (|angle| < 90 deg)")
            for n in over_lim))
    if over_rng:
        parts.append("at or beyond range bounds: " + "; ".join(
            f"{n} = {_fmt_value(vehicle, n, x[result.free.index(n)])} "
            f"(range {_fmt_range(vehicle, n, 'ranges')})" for n in over_rng))
    if not over_lim and not over_rng:
        parts.append("no free input reached its range bounds")
    if not bool(np.all(np.isfinite(x))):
        parts.append("the iterate became non-finite (NaN/inf)")
    elif not bool(np.all(np.isfinite(res))):
        parts.append(_nonfinite_cause(vehicle, result.u))
    parts.append("free more inputs (or the attitude), lighten the vehicle, start from another u0"
                 + (", or raise max_steps" if "max_steps" in st.name(result.solver_status) else ""))
    return "; ".join(parts)


def check(result: TrimResult, vehicle) -> TrimResult:
    """Raise :class:`TrimError` unless a concrete, single trim converged."""
    if np.ndim(result.converged) != 0:
        raise ValueError("check() takes a single trim; index the batch first")
    if not bool(result.converged):
        raise TrimError(failure_message(result, vehicle), result)
    return result

