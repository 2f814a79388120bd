"""The split-cycle MAV's closed loop: solver options and the start on the wingbeat's periodic motion.

A run (:mod:`~flapjax.vehicles.split_cycle_mav.closed_loop`) starts hovering on the
periodic motion of its wingbeat (:func:`periodic_start`); a case with unsteady strips on its
quasi-steady twin's, its wake at rest (:func:`start_state`).
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax.numpy as jnp
import optimistix as optx

from flapjax import status as st
from flapjax.analysis import periodic_map as pm
from flapjax.control.base import interval_mean
from flapjax.dynamics import rigid_body as rb
from flapjax.flight import fly as flapjax_fly

STEPS = 32  # Tsit5 steps per wingbeat (fixed; the first step of an adaptive solve)
SAVES = 8  # saved samples per wingbeat
MAX_STEPS = 4096  # adaptive steps per wingbeat before a run is declared failed


def wingbeat_mean(y0, ys):
    """Trapezoid mean over one wingbeat of the rigid states (start ``y0``, then equally spaced
    ``ys`` to its end); the quaternion renormalised.  It nulls every wingbeat harmonic."""
    return interval_mean(y0[:rb.RIGID_SIZE], ys[:, :rb.RIGID_SIZE])


def solver_options(model, steps: int = STEPS, saves: int = SAVES, forward: bool = False) -> dict:
    """The solver options of :func:`flapjax.fly` and :func:`flapjax.flight.setup` for ``model``:
    ``steps`` fixed Tsit5 steps per wingbeat, or adaptive ones at the model's tolerance
    (``forward``: forward-mode adjoint, for ``jax.jacfwd``)."""
    opts = dict(saves=int(saves), solver=diffrax.Tsit5(),
                adjoint=diffrax.ForwardMode() if forward else None)
    if model.rtol is None:
        return {**opts, "steps": int(steps)}
    # the first adaptive step T₀/steps: with diffrax's own first step (chosen from the field)
    # the step sequence, and so the wingbeat map, varies with the start by ~3e-6 on the
    # flexible wing, above periodic_start's tolerance 1e-7 (measured; with this first step the
    # iteration settles between 1e-9 and 1e-7)
    return {**opts, "rtol": model.rtol, "atol": 1e-2 * model.rtol, "max_steps": MAX_STEPS,
            "first_step": 1.0 / int(steps)}


def _start_residual(model, y_rest, x, steps, saves):
    """Chart (12,) of the first wingbeat's mean rigid state (trim held) from the start
    ``boxplus(rest, x)``, relative to the rest state (NaN if the wingbeat's solve fails)."""
    target = y_rest[:rb.RIGID_SIZE]
    y = y_rest.at[:rb.RIGID_SIZE].set(rb.boxplus(target, x))
    beat = flapjax_fly(model, None, y, model.period, u=model.controller.u_trim, throw=False,
                       control_dt=model.period, **solver_options(model, steps, saves))
    r = rb.boxminus(wingbeat_mean(y, beat.y[1:]), target)
    return st.poison(r, ~beat.converged)


@eqx.filter_jit
def _start(model, y_rest, steps, saves, tol, max_iterations):
    """The start's chart offsets: the fixed point of ``x ↦ x − r(x)`` (:mod:`periodic_map`)."""
    def start_map(x, _):
        return x - _start_residual(model, y_rest, x, steps, saves)

    return pm.fixed_point(start_map, jnp.zeros(12), tol=tol, max_steps=max_iterations,
                          solver=optx.FixedPointIteration(rtol=0.0, atol=tol), throw=False)


def periodic_start(model, *, steps: int = STEPS, saves: int = SAVES, tol: float | None = None,
                   max_iterations: int = 12):
    """Hover on the wingbeat's periodic motion: the state at the first reversal whose
    first-wingbeat mean (trim held) is the rest state of :meth:`ClosedLoopModel.initial_state`.

    Starting the flapping wings with the body at rest would be a start-up impulse: the
    wings' momentum recoils on the body (about 0.1 m/s and 4.5 rad/s of pitch rate with
    the 0.1 g wings), which the controller would first have to undo.  The start's chart
    offsets ``x`` (position, rotation vector, velocity, rate) from rest are the fixed point
    of the map ``x ↦ x − r(x)``, ``r`` the first-wingbeat mean's offsets
    (:func:`flapjax.analysis.periodic_map.fixed_point`).  The map is within a few per cent of
    the identity, so its own iteration (``optx.FixedPointIteration``) gains more than a digit
    a step; Newton would need the wingbeat's ``jacfwd``, whose compilation takes longer than
    the iterations it saves (measured: a first start of 50 s against 20 s).  ``ValueError``
    (the command line's one-line errors) naming the residual if ``|r|`` (SI, chart units)
    stays above ``tol`` after ``max_iterations`` iterations (default 1e-9 with fixed steps,
    ten times the tolerance of adaptive ones, which bounds what the iteration can reach).
    """
    tol = (1e-9 if model.rtol is None else 10.0 * model.rtol) if tol is None else float(tol)
    y_rest = model.initial_state()
    fp = _start(model, y_rest, int(steps), int(saves), tol, int(max_iterations))
    if not fp.converged:
        raise ValueError(pm.failure_message(
            fp, tol, what="periodic_start: the first wingbeat's mean (its offset from rest)",
            names=rb.CHART_NAMES, advice="raise max_iterations, or check the trim and the model",
            steps="iterations"))
    return y_rest.at[:rb.RIGID_SIZE].set(rb.boxplus(y_rest[:rb.RIGID_SIZE], fp.value))


def start_state(model, *, steps: int = STEPS, saves: int = SAVES):
    """The state a run starts from: :func:`periodic_start`; for a model whose wing has
    unsteady strips, its quasi-steady twin's (the same vehicle and controller) with the wake
    states at rest (module docstring)."""
    if not model.dyn.vehicle.unsteady:
        return periodic_start(model, steps=steps, saves=saves)

    def steady(v):
        return eqx.tree_at(lambda v: [s.aero.unsteady for s in v.surfaces], v,
                           [None] * len(v.surfaces))

    twin = eqx.tree_at(lambda m: (m.dyn.vehicle, m.vehicle), model,
                       (steady(model.dyn.vehicle), steady(model.vehicle)))
    y = periodic_start(twin, steps=steps, saves=saves)
    wake = model.n_flight - twin.n_flight
    return jnp.concatenate([y[:twin.n_flight], jnp.zeros(wake), y[twin.n_flight:]])
