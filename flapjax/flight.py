"""Controlled flight as one pure function: :func:`fly`, the :class:`Flight` it returns, :func:`initial_state`.

``fly(vehicle, controller, y0, t1)`` integrates the closed loop from ``y0`` at
``t0`` to ``t1`` (s) and is traced end to end: it can be ``jax.jit``-ted,
``jax.vmap``-ped over ``y0`` or — with ``eqx.filter_vmap`` — over any array leaf
of the controller or the vehicle, and differentiated in reverse mode
(``eqx.filter_grad``; diffrax's ``RecursiveCheckpointAdjoint``, the default:
exact gradients of the discretised flight with memory bounded by
checkpointing) or in forward mode (``adjoint=diffrax.ForwardMode()``, for
``jax.jvp`` and ``jax.jacfwd``, which reverse-mode adjoints do not support).

Sampling.  The horizon is cut into control intervals of ``control_dt``
(default one wingbeat at the vehicle's nominal controls; the last interval may be
shorter).  At the start of each interval the controller (the interface of
:mod:`flapjax.control.base`) sees the measured state and the reference and
returns the controls, held over the interval (zero-order hold).  Without a
controller the controls are ``u``: a vector, or a traceable function ``u(t)``.
Each interval is one ``diffrax.diffeqsolve`` (default ``Tsit5``, adaptive steps
with a PID controller at ``rtol``/``atol``, or ``steps`` equal steps) saving
``saves`` equally spaced states, the last at the interval's end; the intervals
are one ``lax.scan``.

Failure.  An interval whose solve fails (``max_steps`` reached, a non-finite
state), or whose sample the controller cannot act on (its ``envelope``: the
vehicle fell or tumbled, ``outside_envelope``), ends the flight: ``Flight.status`` is the first failure's
:class:`~flapjax.status.Status` and ``Flight.t_fail`` the start of that
interval (s; ``inf`` when the whole horizon was flown); the later intervals are
not integrated and their saved states repeat the last good one.  ``throw=True``
(the default) turns a failure into an error that names the status (in-trace:
``EquinoxRuntimeError``, also under ``vmap`` when one flight fails); pass
``throw=False`` in batches and read ``status``.

The model is a :class:`~flapjax.Vehicle` (its :class:`~flapjax.dynamics.FlightDynamics`
with the ``wing_inertia``, ``aerodynamics``, ``gravity`` switches, or the
articulated Lagrangian body + wings where the vehicle has ``wing_masses``) or any
callable ``model(t, y, u) -> ẏ`` (an equinox Module, so that its arrays are traced); a
model with a ``project(y)`` method (e.g. renormalising a quaternion) has it applied to
the saved states of every interval, so each interval starts on the constraint.
:func:`flapjax.simulate` is the host-side driver over the same intervals (chunks,
progress, error messages that name the interval).
"""

from __future__ import annotations

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.analysis import steady_state
from flapjax.control.base import AbstractController, Held
from flapjax.dynamics.models import StateAccess, as_model, check_state, is_traced
from flapjax.dynamics.stepping import unit_interval
from flapjax.status import Status


class Setup(eqx.Module):
    """Solver settings shared by every interval (static where they pick a code path).

    ``steps``: ``None`` for adaptive steps (PID controller at ``rtol``, ``atol``),
    or that many equal steps per interval; ``first_step``: the first adaptive step as a
    fraction of the interval (``None``: diffrax's choice from the field).
    """

    solver: diffrax.AbstractSolver
    rtol: float
    atol: float
    max_steps: int = eqx.field(static=True)
    n_save: int = eqx.field(static=True)
    adjoint: diffrax.AbstractAdjoint
    steps: int | None = eqx.field(static=True, default=None)
    first_step: float | None = eqx.field(static=True, default=None)


def setup(solver=None, rtol=1e-7, atol=1e-9, max_steps=4096, saves=8, adjoint=None,
          steps=None, first_step=None) -> Setup:
    """Checked :class:`Setup` (defaults: ``Tsit5``, adaptive, ``RecursiveCheckpointAdjoint``)."""
    if int(saves) < 1 or int(max_steps) < 1 or (steps is not None and int(steps) < 1):
        raise ValueError(f"saves, max_steps and steps must be ≥ 1, got saves={saves}, "
                         f"max_steps={max_steps}, steps={steps}")
    if not (rtol > 0 and atol > 0):
        raise ValueError(f"rtol and atol must be positive, got rtol={rtol!r}, atol={atol!r}")
    if first_step is not None and not 0 < first_step <= 1:
        raise ValueError(f"first_step must be a fraction of the interval in (0, 1], got {first_step!r}")
    return Setup(solver or diffrax.Tsit5(), float(rtol), float(atol), int(max_steps), int(saves),
                 adjoint or diffrax.RecursiveCheckpointAdjoint(),
                 None if steps is None else int(steps),
                 None if first_step is None else float(first_step))


def solve_interval(model, setup: Setup, y0, t_a, t_b, u_fun):
    """One solve on ``[t_a, t_b]`` with controls ``u_fun(t)``; ``(ys, status, steps)``."""
    frac = np.arange(1, setup.n_save + 1) / setup.n_save
    # on the interval's normalised time (stepping.unit_interval: no host callback); a model
    # that takes its controls as a function of time (control_path) gets u_fun itself
    if getattr(model, "control_path", False):
        field = model
    else:
        field = lambda t, y, a: model(t, y, a(t))  # noqa: E731
    term = diffrax.ODETerm(unit_interval(field, t_a, t_b - t_a))
    if setup.steps is None:
        ctrl, dt0 = diffrax.PIDController(rtol=setup.rtol, atol=setup.atol), setup.first_step
    else:
        ctrl, dt0 = diffrax.ConstantStepSize(), 1.0 / setup.steps
    sol = diffrax.diffeqsolve(
        term, setup.solver, 0.0, 1.0, dt0, y0, args=u_fun,
        saveat=diffrax.SaveAt(ts=frac),
        stepsize_controller=ctrl, max_steps=setup.max_steps, throw=False, adjoint=setup.adjoint,
    )
    status = st.from_solver(sol.result)
    status = st.where_ok(status, ~jnp.all(jnp.isfinite(sol.ys)), Status.nonfinite)
    return sol.ys, status, sol.stats["num_steps"]


def interval(model, setup: Setup, controller, reference, u_fun, carry, times):
    """One control interval of the loop: ``(carry, outputs)`` for ``lax.scan``.

    ``carry = (y, memory, measured y, status, t_fail)``; the outputs are the saved
    states and controls ``(saves, ·)``, the controller's info, this interval's
    status, its step count and ``|y|`` at its start.  After a failure the
    carry is frozen and no interval is integrated.
    """
    y, mem, meas, status, t_fail = carry
    ta, tb = times
    flying = st.ok(status)
    if controller is None:
        uf, mem_next, info, inside = u_fun, mem, {}, jnp.asarray(True)
    else:
        u_k, mem_next, info = controller(ta, meas, reference, mem)
        uf = controller.hold(ta, tb, u_k, mem)
        inside = controller.envelope(ta, meas)
    alive = flying & inside

    def run(y):
        return solve_interval(model, setup, y, ta, tb, uf)

    def skip(y):
        return jnp.broadcast_to(y, (setup.n_save,) + y.shape), status, jnp.zeros((), int)

    ys, s, steps = jax.lax.cond(alive, run, skip, y)
    project = getattr(model, "project", None)
    if project is not None:
        ys = jax.vmap(project)(ys)
    good = alive & st.ok(s)
    ys = jnp.where(good, ys, y)
    us = jax.vmap(uf)(ta + (tb - ta) * jnp.arange(1, setup.n_save + 1) / setup.n_save)
    meas_next = ys[-1] if controller is None else controller.measure(ta, tb, y, ys)
    keep = lambda new, old: jax.tree.map(lambda a, b: jnp.where(good, a, b), new, old)
    carry = (ys[-1], keep(mem_next, mem), keep(meas_next, meas),
             st.first(status, (flying & ~inside, Status.outside_envelope), (alive & ~st.ok(s), s)),
             jnp.where(flying & ~good, ta, t_fail))
    return carry, (ys, us, info, s, steps, jnp.sqrt(y @ y))


def run_intervals(model, setup, controller, reference, u_fun, carry, t_a, t_b):
    """The intervals ``[t_a[k], t_b[k]]`` in one ``lax.scan``: ``(carry, stacked outputs)``."""
    return jax.lax.scan(
        lambda c, times: interval(model, setup, controller, reference, u_fun, c, times),
        carry, (t_a, t_b))


def start_carry(controller, reference, y0, t0, memory=None, measured=None):
    """The loop's carry at ``t0``: the controller's memory (``init`` unless given), the first
    measurement (``measured``, default ``y0``), success and ``t_fail = inf``."""
    if memory is None and controller is not None:
        memory = controller.init(jnp.asarray(t0, float), y0, reference)
    carry = (y0, memory, y0 if measured is None else measured, Status.successful,
             jnp.asarray(jnp.inf, dtype=float))
    # every array a strongly typed JAX array, as the loop returns it: a weakly typed or NumPy
    # leaf in the first carry would make a chunked flight compile its chunk twice
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=x.dtype)
                        if isinstance(x, jax.Array | np.ndarray) else x, carry)


def controls_function(model, u):
    """Open-loop controls ``u`` (vector, callable ``u(t)`` or ``None``: nominal) as ``u(t)``."""
    if callable(u) and not isinstance(u, jnp.ndarray | np.ndarray):
        return u
    if u is None:
        veh = getattr(model, "vehicle", None)
        if veh is None:
            raise ValueError("u is required for a model without a vehicle (no nominal controls)")
        u = veh.controls.nominal
    elif hasattr(model, "vehicle") and not is_traced(u):
        u = model.vehicle.controls.check(u)
    return Held(jnp.asarray(u, dtype=float))


def start_controls(model, u_fun, controller, t0):
    """The controls at the start: ``u(t0)``, else the controller's ``u_trim``, else nominal."""
    if u_fun is not None:
        return u_fun(jnp.asarray(t0))
    veh = getattr(model, "vehicle", None)
    return getattr(controller, "u_trim", None if veh is None else veh.controls.nominal)


def initial_state(vehicle, u=None, *, t0: float = 0.0, wing_inertia=True, aerodynamics=True,
                  gravity=True):
    """Rest at the origin in the hover attitude, every actuator and hinge on its tethered
    periodic steady state at the controls ``u`` (default nominal), at time ``t0`` (s).

    The wings beat from the start, as they do in hover: the default start of
    :func:`fly` and :func:`flapjax.simulate`.  ``vehicle``: a :class:`~flapjax.Vehicle`
    or a model with ``hover_state()``.
    """
    model = as_model(vehicle, wing_inertia=wing_inertia, aerodynamics=aerodynamics,
                     gravity=gravity)
    if not hasattr(model, "hover_state"):
        raise ValueError("the initial state is required (y0) for a model without hover_state()")
    veh = getattr(model, "vehicle", None)
    if veh is None or not veh.has_states:
        return model.hover_state()
    u0 = veh.controls.nominal if u is None else jnp.asarray(u, dtype=float)
    ss = steady_state.periodic_steady_state(veh, u0)
    if t0 != 0.0:
        z = steady_state.states_at(veh, ss.z0, u0, [t0 / float(veh.period(u0))])[0]
    else:
        z = ss.z0
    return model.hover_state(z)


def default_control_dt(model, controller, u_fun, t0) -> float:
    """One wingbeat (s): at the nominal controls under a controller, at ``u(t0)`` open loop
    (for a model without a vehicle, at the controller's ``u_trim`` or ``None``)."""
    period = getattr(model, "period", None)
    if period is None:
        raise ValueError("control_dt is required for a model without period(u)")
    veh = getattr(model, "vehicle", None)
    try:
        with jax.ensure_compile_time_eval():  # concrete leaves stay concrete under an outer jit
            if controller is not None and veh is not None:
                u0 = veh.controls.nominal
            else:
                u0 = start_controls(model, u_fun, controller, t0)
            return float(period(u0))
    except jax.errors.ConcretizationTypeError:
        raise ValueError("control_dt is required when the vehicle's wingbeat period is traced "
                         "(a transform over the controls or the kinematics)") from None


def interval_edges(t0: float, t1: float, dt: float) -> np.ndarray:
    """Edges ``t0, t0 + dt, …, t1`` of the control intervals (the last may be shorter)."""
    if not (np.isfinite(t1) and t1 > t0):
        raise ValueError(f"t1 must be finite and greater than t0={t0}, got {t1!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"control_dt must be positive, got {dt!r} s")
    n = max(1, math.ceil((t1 - t0) / dt - 1e-9))
    return np.minimum(t0 + dt * np.arange(n + 1), t1)


def save_times(edges, n_save: int) -> np.ndarray:
    """``t0`` then ``n_save`` equally spaced instants per interval, the last at its end."""
    frac = np.arange(1, n_save + 1) / n_save
    return np.concatenate([edges[:1], (edges[:-1, None] + np.diff(edges)[:, None] * frac).ravel()])


class Flight(StateAccess, eqx.Module):
    """A flown horizon: saved states ``y (n, n_y)`` at times ``t (n,)`` (s), controls ``u (n, n_u)``.

    ``info``: the controller's per-sample info, stacked (leading axis: control
    intervals); ``memory``: its memory at the end and ``measured`` its measurement for the
    next sample (with ``y[-1]``, what a flight continued from ``t[-1]`` starts from:
    :func:`fly`'s ``y0``, ``memory`` and ``measured``); ``status``: the first failed
    interval's :class:`~flapjax.status.Status` (``successful`` otherwise) and
    ``t_fail`` (s) its start (``inf`` if none); ``num_steps``: accepted solver steps.
    Under ``vmap`` every field gains the batch axis.
    """

    t: jnp.ndarray
    y: jnp.ndarray
    u: jnp.ndarray
    info: object
    memory: object
    measured: jnp.ndarray
    status: Status
    t_fail: jnp.ndarray
    num_steps: jnp.ndarray
    state_names: tuple[str, ...] = eqx.field(static=True)

    @property
    def converged(self):
        """Was the whole horizon flown (bool array under ``vmap``)?"""
        return st.ok(self.status)


def _failure_messages() -> list[str]:
    """One in-trace error message per status value (equinox errors carry static text)."""
    return [f"fly: the flight failed ({name}: {st.message(Status._name_to_item[name])}); pass "
            "throw=False to get the flight up to the failure (Flight.status, Flight.t_fail)"
            for _, name in sorted(st._NAMES.items())]


@eqx.filter_jit
def _fly(model, controller, reference, u_fun, setup, y0, memory, measured, t_a, t_b, t0, throw):
    carry = start_carry(controller, reference, y0, t0, memory, measured)
    (_, mem, meas, status, t_fail), (ys, us, info, _, steps, _) = run_intervals(
        model, setup, controller, reference, u_fun, carry, t_a, t_b)
    flat = lambda a: a.reshape((a.shape[0] * a.shape[1],) + a.shape[2:])
    y = jnp.concatenate([y0[None], flat(ys)])
    u = jnp.concatenate([us[0, :1], flat(us)])
    if throw:
        y = eqx.branched_error_if(y, ~st.ok(status), status._value, _failure_messages())
    return y, u, info, mem, meas, status, t_fail, jnp.sum(steps)


def fly(vehicle, controller: AbstractController | None, y0, t1: float, *, reference=None,
        control_dt: float | None = None, saves: int = 8, t0: float = 0.0, u=None, memory=None,
        measured=None, solver: diffrax.AbstractSolver | None = None, rtol: float = 1e-7, atol: float = 1e-9,
        steps: int | None = None, max_steps: int = 4096, first_step: float | None = None,
        adjoint: diffrax.AbstractAdjoint | None = None, throw: bool = True,
        wing_inertia: bool = True, aerodynamics: bool = True, gravity: bool = True) -> Flight:
    """Fly ``vehicle`` under ``controller`` from ``y0`` at ``t0`` to ``t1`` (s): a :class:`Flight`.

    Pure and traceable (module docstring).  ``controller``: an
    :class:`~flapjax.control.base.AbstractController`, or ``None`` for the open-loop
    controls ``u`` (vector or ``u(t)``; default nominal).  ``y0``: the starting
    state (``None``: :func:`initial_state` at the first controls).  ``reference``:
    passed to the controller at every sample (``None``, an array, or a Module
    ``reference(t)``).  ``t0``, ``t1`` and ``control_dt`` are Python numbers
    (they fix the number of intervals); ``saves`` states are kept per interval;
    ``steps``: equal solver steps per interval instead of adaptive ones (``first_step``:
    the first adaptive step, a fraction of the interval).  ``memory`` and
    ``measured``: the controller's memory and first measurement (default its ``init`` and
    ``y0``), to continue a flight from its :class:`Flight`.
    """
    model = as_model(vehicle, wing_inertia=wing_inertia, aerodynamics=aerodynamics,
                     gravity=gravity)
    if controller is not None and not isinstance(controller, AbstractController):
        raise ValueError("controller must be a flapjax.control.AbstractController (init, "
                         f"__call__(t, y, reference, memory) -> (u, memory, info)), got {controller!r}")
    u_fun = controls_function(model, u) if controller is None else None
    if y0 is None:
        y0 = initial_state(model, start_controls(model, u_fun, controller, t0), t0=t0)
    y0 = jnp.asarray(check_state(model, y0, "y0"))
    dt = default_control_dt(model, controller, u_fun, t0) if control_dt is None else control_dt
    edges = interval_edges(float(t0), float(t1), float(dt))
    cfg = setup(solver, rtol, atol, max_steps, saves, adjoint, steps, first_step)
    if measured is not None:
        measured = jnp.asarray(measured, float)
    y, u_all, info, mem, meas, status, t_fail, n = _fly(
        model, controller, reference, u_fun, cfg, y0, memory, measured, jnp.asarray(edges[:-1]),
        jnp.asarray(edges[1:]), jnp.asarray(float(t0)), bool(throw))
    names = tuple(getattr(model, "state_names", None) or
                  tuple(f"y{i}" for i in range(y0.shape[0])))
    return Flight(jnp.asarray(save_times(edges, cfg.n_save)), y, u_all, info, mem, meas, status,
                  t_fail, n, names)
