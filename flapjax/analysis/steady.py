"""Tethered periodic steady state of the actuator states, and cycle averages built on it.

With the body held in steady motion (default: at rest), the actuator states
``z`` (every actuator, every member; :mod:`flapjax.dynamics.coupled`) obey
``ż = tethered_rates(t, z)``, periodic with the wingbeat.  Their periodic
steady state ``z₀ = Φ_T(z₀)`` is found by Newton shooting on one period
(optimistix; the flow by diffrax with ``STEPS`` equal Tsit5 steps and forward-mode
adjoint), and differentiated by the implicit function theorem — so ``jax.jacfwd``
of any average built on it (effectiveness, trim) is exact.

A cycle average of such a vehicle samples the steady trajectory at the
quadrature phases (one more solve, saving there) and evaluates every
surface's wrench with the actuators' coordinates applied
(:func:`flapjax.dynamics.coupled.tethered_wrench`).  A steady state whose
closure residual exceeds ``STEADY_TOL`` raises :class:`ShootingError`
(``EquinoxRuntimeError`` with the same words under ``jit``): a failed solve
never passes silently into an average.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from flapjax.dynamics import coupled

STEPS = 128  # Tsit5 steps per period
STEADY_TOL = 1e-9  # on the scaled closure residual
STEADY_MESSAGE = ("actuator periodic steady state did not close (scaled residual above "
                  f"{STEADY_TOL:g} or non-finite): periodic_steady_state")


class ShootingError(RuntimeError):
    """A periodic-orbit or steady-state shooting solve did not close; the message gives the residual."""


class SteadyState(eqx.Module):
    """Tethered periodic steady state of the actuator states at ``t = 0``.

    ``z0`` (n_z,): in state-vector order; ``residual`` (n_z,): ``Φ_T(z₀) − z₀`` (SI);
    ``period`` (s).
    """

    z0: jnp.ndarray
    residual: jnp.ndarray
    period: jnp.ndarray

    @property
    def flat(self):
        """The states in the order of the free-flight state vector."""
        return self.z0


def initial_guess(vehicle, u):
    p = vehicle.controls.wing_params(u)
    return jnp.concatenate([act.initial_state(act.take(p[m])) for act, m, _ in
                            coupled.layout(vehicle)])


def state_scale(vehicle, u):
    """Typical magnitude per state: 1 rad for angles, 2π f rad/s for rates."""
    w = 2.0 * jnp.pi / vehicle.period(u)
    return jnp.concatenate([jnp.stack([jnp.ones_like(w), w] + [jnp.ones_like(w)] * (act.size - 2))
                            for act, _, _ in coupled.layout(vehicle)])


def flow(vehicle, z0, u, v_b=None, w_b=None, ts=None, steps: int = STEPS):
    """States at ``ts`` (or at one period) from ``z0`` at ``t = 0``."""
    period = vehicle.period(u)
    saveat = diffrax.SaveAt(t1=True) if ts is None else diffrax.SaveAt(ts=ts)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, z, args: coupled.tethered_rates(vehicle, t, z, u, v_b, w_b)),
        diffrax.Tsit5(), 0.0 * period, period, period / steps, z0,
        stepsize_controller=diffrax.ConstantStepSize(), max_steps=steps + 1,
        adjoint=diffrax.ForwardMode(), saveat=saveat,
    )
    return sol.ys


def steady_state_traced(vehicle, u, v_b=None, w_b=None):
    """:class:`SteadyState` (traceable) and the scaled residual norm."""
    scale = state_scale(vehicle, u)

    def fn(x, args):
        return (flow(vehicle, x * scale, u, v_b, w_b)[-1] - x * scale) / scale

    sol = optx.root_find(fn, optx.Newton(rtol=1e-12, atol=1e-12),
                         initial_guess(vehicle, u) / scale, max_steps=40, throw=False)
    z0 = sol.value * scale
    res = fn(sol.value, None)
    return SteadyState(z0, res * scale, vehicle.period(u)), jnp.max(jnp.abs(res))


def checked_steady_state(vehicle, u, v_b=None, w_b=None):
    """:func:`steady_state_traced` that fails loudly (``eqx.error_if``) when it did not close."""
    ss, err = steady_state_traced(vehicle, u, v_b, w_b)
    bad = ~(err <= STEADY_TOL) | ~jnp.all(jnp.isfinite(ss.z0))
    return eqx.tree_at(lambda s: s.z0, ss, eqx.error_if(ss.z0, bad, STEADY_MESSAGE))


def states_at(vehicle, z0, u, phase, v_b=None, w_b=None):
    """Steady states (len(phase), n_z) at the concrete ``phase`` grid (cycles in [0, 1))."""
    phase = np.mod(np.asarray(phase, dtype=float), 1.0)
    order = np.argsort(phase)
    ts = jnp.asarray(phase[order]) * vehicle.period(u)
    zs = flow(vehicle, z0, u, v_b, w_b, ts=ts)
    return zs[np.argsort(order)]


def actuated_average(vehicle, u, phase, weight, v_b=None, w_b=None):
    """Cycle-averaged wrench of the surfaces of a vehicle with actuators (module docstring)."""
    ss = checked_steady_state(vehicle, u, v_b, w_b)
    zs = states_at(vehicle, ss.z0, u, phase, v_b, w_b)
    ts = jnp.asarray(np.asarray(phase)) * vehicle.period(u)
    per_sample = jax.vmap(lambda t, z: coupled.tethered_wrench(vehicle, t, z, u, v_b, w_b))
    return jnp.asarray(weight) @ per_sample(ts, zs)


def periodic_steady_state(vehicle, u=None, *, v_b=None, w_b=None,
                          tol: float = STEADY_TOL) -> SteadyState:
    """Periodic steady state of the actuator states with the body held still (or steady).

    Differentiable in ``u`` and in the vehicle's arrays by the implicit function
    theorem.  A scaled residual above ``tol`` or a non-finite state raises
    :class:`ShootingError` naming the residual (under ``jit``: an
    ``EquinoxRuntimeError``).
    """
    if not vehicle.actuators:
        raise ValueError(f"{vehicle.name}: no actuators, so no actuator states to solve for")
    u = vehicle.controls.nominal if u is None else u
    ss, err = steady_state_traced(vehicle, jnp.asarray(u, dtype=float), v_b, w_b)
    if isinstance(err, jax.core.Tracer):
        return eqx.tree_at(lambda s: s.z0, ss, eqx.error_if(ss.z0, ~(err <= tol), STEADY_MESSAGE))
    if not (float(err) <= tol and np.all(np.isfinite(np.asarray(ss.z0)))):
        raise ShootingError(
            f"{vehicle.name}: actuator steady state did not close: scaled max |z(T) − z(0)| = "
            f"{float(err):.3e} > tol {tol:.1e} (states {', '.join(coupled.state_names(vehicle))};"
            f" z0 = {np.asarray(ss.z0).tolist()})")
    return ss
