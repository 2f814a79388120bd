"""Tethered periodic steady state of the wings' ODE states (:func:`periodic_steady_state`).

For kinematics families whose wings carry ODE states (e.g.
:class:`~flapjax.kinematics.passive_pitch.PassivePitchKinematics`), the
periodic steady state of one wing with the body held still: ``z₀`` with
``φ_T(z₀; p) = z₀``, by Newton shooting (optimistix).  ``optimistix.root_find``'s
implicit adjoint differentiates it by the implicit function theorem,
``dz₀/dp = (1 − ∂φ_T/∂z)⁻¹ ∂φ_T/∂p``, so cycle averages, effectiveness and
trims differentiate through it unchanged.  The family itself checks the
closure in the trace (a failed wing-pitch solve raises inside any average);
:func:`periodic_steady_state` reports it as a :class:`~flapjax.status.Status`.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.dynamics.vehicle import wing_state_size
from flapjax.frames import PAIR_PHASE
from flapjax.status import ShootingError, Status


class SteadyState(eqx.Module):
    """Tethered periodic steady state of both wings' ODE states at ``t = 0``.

    ``z0`` (2, n_z): first and second wing (each in its own first-wing formula);
    ``residual`` (2, n_z): ``φ_T(z₀) − z₀``; ``period`` (s); ``status``
    (:class:`~flapjax.status.Status`): ``successful``, ``nonfinite`` or, above
    ``tol``, the shooting solver's failure (``residual_too_large`` if it
    reported none).
    """

    z0: jnp.ndarray
    residual: jnp.ndarray
    period: jnp.ndarray
    status: Status

    @property
    def flat(self):
        """Both wings' states in the order of the free-flight state vector."""
        return self.z0.reshape(-1)

    @property
    def residual_max(self):
        """``max |z(T) − z(0)|`` over both wings (SI)."""
        return jnp.max(jnp.abs(self.residual))


STEADY_TOL = 1e-9  # on the closure residual of each wing's states (SI)


def _solve_wing(kin, p):
    """``(z0, residual, solver status)`` of one wing, the family's own check off."""
    if hasattr(kin, "steady_state_solution"):
        z, r, result = kin.steady_state_solution(p)
        return z, r, st.from_solver(result)
    z, r = kin.steady_state(p)
    return z, r, Status.successful


def steady_state_status(z, residual, solver_status, tol) -> Status:
    """Judge a steady state on its closure residual (traceable)."""
    finite = jnp.all(jnp.isfinite(z)) & jnp.all(jnp.isfinite(residual))
    large = ~(jnp.max(jnp.abs(residual)) <= tol)
    why = Status.where(st.ok(solver_status), Status.residual_too_large, solver_status)
    return st.first(Status.successful, (~finite, Status.nonfinite), (large, why))


def steady_state_failure(vehicle, ss: SteadyState, tol) -> str:
    """The message of a failed (concrete) steady state."""
    kin = vehicle.kinematics
    return (f"{vehicle.name}: wing steady state did not close (status {st.name(ss.status)}): "
            f"max |z(T) − z(0)| = {float(ss.residual_max):.3e} > tol {tol:.1e} (states "
            f"{getattr(kin, 'state_names', '')}, z0 = {np.asarray(ss.z0).tolist()}); check the "
            "hinge stiffness and damping or the kinematics, or raise the shooting iterations "
            "(newton_steps)")


def periodic_steady_state(vehicle, u=None, *, tol: float = STEADY_TOL,
                          throw: bool = True) -> SteadyState:
    """Periodic steady state of the wings' ODE states with the body held still.

    Newton shooting on one period per wing
    (``vehicle.kinematics.steady_state``), differentiable in ``u`` and in the
    vehicle's arrays by the implicit function theorem (optimistix's implicit
    adjoint), so ``jax.jacfwd`` of anything built on it — cycle averages,
    :func:`~flapjax.control_effectiveness`, :func:`~flapjax.hover_trim` — works
    unchanged.  With ``throw=True`` a residual above ``tol`` or a non-finite
    state raises :class:`ShootingError` (an ``EquinoxRuntimeError`` with the
    same message under ``jit``) naming the residual; with ``throw=False`` the
    result carries ``status``.
    """
    from flapjax.analysis.averaging import checked_controls

    kin = vehicle.kinematics
    if wing_state_size(kin) == 0:
        raise ValueError(f"{vehicle.name}: kinematics {type(kin).__name__} has no wing states")
    u = checked_controls(vehicle, u)
    p1, p2 = vehicle.controls.wing_params(u)
    z1, r1, s1 = _solve_wing(kin, p1)
    z2, r2, s2 = _solve_wing(kin, p2)
    z, res = jnp.stack([z1, z2]), jnp.stack([r1, r2])
    status = steady_state_status(z, res, Status.where(st.ok(s1), s2, s1), tol)
    lag = PAIR_PHASE[vehicle.pairing]
    if lag:
        z = z.at[1].set(kin.states_at(jnp.asarray(lag), p2, throw=False).reshape(-1))
    ss = SteadyState(z, res, kin.period(p1), status)
    if not throw:
        return ss
    if not isinstance(status._value, jax.core.Tracer):
        if not bool(st.ok(status)):
            raise ShootingError(steady_state_failure(vehicle, ss, tol), ss)
        return ss
    z = eqx.error_if(z, ~st.ok(status), "wing steady state did not close (residual above tol or "
                                        "non-finite): periodic_steady_state")
    return eqx.tree_at(lambda s: s.z0, ss, z)
