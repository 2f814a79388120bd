"""Tethered periodic steady state of the actuator states, and cycle averages built on it.

With the body held in steady motion (default: at rest), the actuator states
``z`` (every actuator, every member; :mod:`flapjax.dynamics.coupled`) obey
``ż = tethered_rates(t, z)``, periodic with the wingbeat.  Their periodic
steady state ``z₀ = Φ_T(z₀)`` is found by Newton shooting on one period
(:func:`flapjax.analysis.periodic_map.fixed_point` with
:class:`~flapjax.analysis.periodic_map.JacobianNewton`: the closure and its Jacobian
from one forward pass, and the root returned is the iterate whose closure was
evaluated, so no further integration is compiled for the residual; the flow by
diffrax with ``STEPS`` equal Tsit5 steps and the forward-mode adjoint).
``optimistix.root_find``'s implicit adjoint differentiates it by the implicit function theorem,
``dz₀/du = (1 − ∂Φ_T/∂z)⁻¹ ∂Φ_T/∂u``, so ``jax.jacfwd`` of any average built on
it (effectiveness, trim) is exact.

A cycle average of such a vehicle (:func:`actuated_average`) samples the
steady trajectory at the quadrature phases (one more solve, saving there) and
evaluates every surface's wrench with the actuators' coordinates applied
(:func:`flapjax.dynamics.coupled.tethered_wrench`).  Inside an average a
steady state whose scaled closure residual exceeds ``STEADY_TOL`` fails the
average (a guard, :func:`flapjax.status.guard_residual`: NaN inside the
computation, and from a concrete call an error naming the residual): a failed
solve never passes silently into an average.  :func:`periodic_steady_state` reports it as a
:class:`~flapjax.status.Status`, or raises :class:`~flapjax.status.ShootingError`.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.analysis import periodic_map as pm
from flapjax.dynamics import coupled
from flapjax.dynamics.stepping import unit_interval
from flapjax.status import ShootingError, Status

STEPS = 128  # Tsit5 steps per period
NEWTON_STEPS = 40
STEADY_TOL = 1e-9  # on the closure residual, each state scaled by its typical size
ADVICE = ("check the actuators' stiffness and damping or the kinematics, or raise the shooting "
          "iterations (newton_steps)")


class SteadyState(eqx.Module):
    """Tethered periodic steady state of the actuator states at ``t = 0``.

    ``z0`` (n_z,): in state-vector order; ``residual`` (n_z,): ``Φ_T(z₀) − z₀`` (SI);
    ``period`` (s); ``status`` (:class:`~flapjax.status.Status`): ``successful``,
    ``nonfinite`` or, above ``tol``, the shooting solver's failure
    (``residual_too_large`` if it reported none).
    """

    z0: jnp.ndarray
    residual: jnp.ndarray
    period: jnp.ndarray
    status: Status
    scaled_residual: jnp.ndarray  # max |Φ_T(z₀) − z₀| / state scale

    @property
    def flat(self):
        """The states in the order of the free-flight state vector."""
        return self.z0

    @property
    def residual_max(self):
        """``max |z(T) − z(0)|`` (SI)."""
        return jnp.max(jnp.abs(self.residual))


def initial_guess(vehicle, u):
    """Actuators' own guesses; unsteady aero states from rest (zero)."""
    p = vehicle.controls.wing_params(u)
    parts = [act.initial_state(act.take(p[m])) for act, m, _ in coupled.layout(vehicle)]
    n_aero = coupled.state_size(vehicle) - coupled.actuator_size(vehicle)
    return jnp.concatenate(parts + [jnp.zeros(n_aero)])


def state_scale(vehicle, u):
    """Typical magnitude per state: 1 rad for angles, 2π f rad/s for rates; for the unsteady
    strip states (downwash, m/s) the surface's mean tip speed scale ``2π f R``."""
    w = 2.0 * jnp.pi / vehicle.period(u)
    one = jnp.ones_like(w)
    parts = [jnp.stack([one, w] + [one] * (act.size - 2)) for act, _, _ in coupled.layout(vehicle)]
    parts += [w * vehicle.surfaces[k].planform.tip_radius * jnp.ones(n * size)
              for k, _, _, n, size in coupled.aero_layout(vehicle)]
    return jnp.concatenate(parts)


def flow(vehicle, z0, u, v_b=None, w_b=None, phase=None, steps: int = STEPS):
    """States ``(len(phase), n_z)`` on the ``phase`` grid (cycles in ``[0, 1]``; default: the
    one state after a period) from ``z0`` at ``t = 0``.

    Saved states between steps are the solver's dense interpolant, read after the solve:
    diffrax checks ``SaveAt(ts=…)`` with an in-trace error whose host callback would keep
    the program out of the persistent compilation cache (:func:`~flapjax.dynamics.stepping.unit_interval`).
    """
    period = vehicle.period(u)
    saveat = diffrax.SaveAt(t1=True) if phase is None else diffrax.SaveAt(dense=True)
    field = lambda t, z, args: coupled.tethered_rates(vehicle, t, z, u, v_b, w_b)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(unit_interval(field, 0.0, period)), diffrax.Tsit5(), 0.0, 1.0,
        1.0 / steps, z0,
        stepsize_controller=diffrax.ConstantStepSize(), max_steps=steps + 1,
        adjoint=diffrax.ForwardMode(), saveat=saveat, throw=False,
    )
    if phase is None:
        return sol.ys
    return jax.vmap(sol.evaluate)(jnp.asarray(phase, dtype=float))


def solve_steady_state(vehicle, u, v_b=None, w_b=None, *, tol=STEADY_TOL,
                       newton_steps: int = NEWTON_STEPS) -> SteadyState:
    """:class:`SteadyState` with its status (traceable, never raises)."""
    scale = state_scale(vehicle, u)

    def period_map(z, _):
        return flow(vehicle, z, u, v_b, w_b)[-1]

    def residual(P, x, args):  # the closure in states scaled by their typical size
        return (P(x * scale, args) - x * scale) / scale

    fp = pm.fixed_point(period_map, initial_guess(vehicle, u) / scale, residual=residual,
                        tol=tol, max_steps=int(newton_steps), throw=False,
                        solver=pm.JacobianNewton(rtol=1e-12, atol=1e-12, evaluated=True))
    res, z0, err, status = fp.residual, fp.value * scale, fp.residual_max, fp.status
    return SteadyState(z0, res * scale, vehicle.period(u), status, err)


# one compiled solve per vehicle structure (eager calls otherwise dispatch op by op: ~10 s)
_solve_jitted = eqx.filter_jit(solve_steady_state)


def states_at(vehicle, z0, u, phase, v_b=None, w_b=None):
    """Steady states (len(phase), n_z) on the concrete ``phase`` grid (cycles)."""
    phase = np.mod(np.asarray(phase, dtype=float), 1.0)
    order = np.argsort(phase)
    return flow(vehicle, z0, u, v_b, w_b, phase=phase[order])[np.argsort(order)]


def actuated_history(vehicle, u, phase, v_b=None, w_b=None):
    """Wrench ``(len(phase), 6)`` of the surfaces of a vehicle with states at the concrete
    wingbeat ``phase`` grid (cycles) on its tethered periodic steady state (guarded as the
    average is: module docstring)."""
    ss = solve_steady_state(vehicle, u, v_b, w_b)
    z0 = st.guard_residual(ss.z0, ss.scaled_residual, STEADY_TOL,
                           "actuator periodic steady state", ADVICE)
    zs = states_at(vehicle, z0, u, phase, v_b, w_b)
    ts = jnp.asarray(np.asarray(phase)) * vehicle.period(u)
    per_sample = jax.vmap(lambda t, z: coupled.tethered_wrench(vehicle, t, z, u, v_b, w_b))
    return per_sample(ts, zs)


def actuated_average(vehicle, u, phase, weight, v_b=None, w_b=None):
    """Cycle-averaged wrench of the surfaces of a vehicle with actuators (module docstring)."""
    return jnp.asarray(weight) @ actuated_history(vehicle, u, phase, v_b, w_b)


def steady_state_failure(vehicle, ss: SteadyState, tol) -> str:
    """The message of a failed (concrete) steady state."""
    return (f"{vehicle.name}: actuator steady state did not close (status {st.name(ss.status)}): "
            f"max |z(T) − z(0)| = {float(ss.residual_max):.3e} (scaled "
            f"{float(ss.scaled_residual):.3e} > tol {tol:.1e}; states "
            f"{', '.join(coupled.state_names(vehicle))}, z0 = {np.asarray(ss.z0).tolist()}); "
            f"{ADVICE}")


def periodic_steady_state(vehicle, u=None, *, v_b=None, w_b=None, tol: float = STEADY_TOL,
                          newton_steps: int = NEWTON_STEPS, throw: bool = True) -> SteadyState:
    """Periodic steady state of the actuator states with the body held still (or in steady motion).

    Differentiable in ``u`` and in the vehicle's arrays by the implicit function
    theorem.  With ``throw=True`` a scaled residual above ``tol`` or a
    non-finite state raises :class:`~flapjax.status.ShootingError` naming the
    residual (an ``EquinoxRuntimeError`` under ``jit``); with ``throw=False``
    the result carries ``status``.
    """
    if not vehicle.has_states:
        raise ValueError(f"{vehicle.name}: no actuators and no unsteady surfaces, so no "
                         "states to solve for")
    u = vehicle.controls.nominal if u is None else jnp.asarray(u, dtype=float)
    ss = _solve_jitted(vehicle, u, v_b, w_b, tol=tol, newton_steps=newton_steps)
    if not throw:
        return ss
    if isinstance(ss.scaled_residual, jax.core.Tracer):
        z0 = st.error_if_residual(ss.z0, ss.scaled_residual, tol,
                                  "actuator periodic steady state", ADVICE)
        return eqx.tree_at(lambda s: s.z0, ss, z0)
    if not bool(st.ok(ss.status)):
        raise ShootingError(steady_state_failure(vehicle, ss, tol), ss)
    return ss
