"""Time-accurate simulation: :func:`simulate` and the :class:`Trajectory` it returns.

The horizon ``[t0, t1]`` (s) is cut into control intervals of ``control_dt``
(default one wingbeat).  At the start of each interval a controller — a pure
function ``controller(t, y, memory) -> (u, memory)`` — chooses the controls,
held constant over the interval (zero-order hold); without a controller the
controls are ``u``: a constant vector or a traceable function ``u(t)``.  Each
interval is one adaptive ``diffrax.diffeqsolve`` (default ``Tsit5`` with a PID
step controller) saving ``saves_per_interval`` equally spaced states.  Intervals
run in jitted chunks of a few wingbeats (``lax.scan``); after each chunk the
solver status is checked and ``progress(t_done, t_total)`` is called.

The model is a :class:`~flapjax.Vehicle` (wrapped in
:class:`~flapjax.dynamics.FlightDynamics` with the ``wing_inertia``,
``aerodynamics``, ``gravity`` switches, or, for articulated wing inertia, in
:class:`~flapjax.dynamics.articulated.ArticulatedFlight`) or any callable ``model(t, y, u) -> ẏ``
(an equinox Module, so that its arrays are traced); optional attributes
``state_names`` and ``period(u)`` are used when present.

A solve that hits ``max_steps`` (per control interval) or produces a
non-finite state raises :class:`IntegrationError` naming the interval, the
solver's message and the state norm; nothing returns NaN silently.  With
``throw=False`` the integration stops at the failed interval instead and the
:class:`Trajectory` (up to the last good interval) carries diffrax's result as
its ``status`` (:class:`flapjax.status.Status`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.analysis import steady_state
from flapjax.control.feedback import (  # noqa: F401  (re-exported)
    StateFeedback,
    discrete_lqr,
    lqr_controller,
    lqr_design,
    twelve_state,
)
from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.articulated import ArticulatedFlight
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.frames import rotmat_to_quat
from flapjax.status import IntegrationError, Status  # noqa: F401  (re-exported)
from flapjax.vehicle import Vehicle

#: the most memory the saved states of one simulation may take, bytes (checked before any work)
MAX_SAVED_BYTES = 2 * 2**30


class HorizonTooLong(ValueError):
    """A horizon whose saved states would not fit in :data:`MAX_SAVED_BYTES`."""


def check_horizon(n_intervals: int, dt: float, values_per_interval: int) -> None:
    """Refuse, before allocating anything, a horizon whose saved values exceed the memory bound."""
    need = 8.0 * float(n_intervals) * float(values_per_interval)
    if need > MAX_SAVED_BYTES:
        raise HorizonTooLong(
            f"the horizon is {float(n_intervals):.3g} control intervals of {dt * 1e3:.3g} ms; "
            f"its saved states would take {need / 2**30:.3g} GiB (limit "
            f"{MAX_SAVED_BYTES / 2**30:g} GiB): shorten it")


class Trajectory(eqx.Module):
    """Saved states ``y (n, n_y)`` at times ``t (n,)`` (s) and the controls ``u (n, n_u)`` held there.

    ``status``: diffrax's result of the first failed interval (``nonfinite`` for
    a non-finite state), ``successful`` if the whole horizon was integrated.
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...] = eqx.field(static=True)
    num_steps: int = eqx.field(static=True, default=0)
    status: Status = eqx.field(default_factory=lambda: Status.successful)

    @property
    def converged(self) -> bool:
        """Was the whole horizon integrated?"""
        return bool(st.ok(self.status))

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.y[:, self.state_names.index(name)]
        except ValueError:
            raise ValueError(
                f"unknown state {name!r}; valid states: {', '.join(self.state_names)}"
            ) from None

    @property
    def position_w(self):
        return self.y[:, rb.POSITION]

    @property
    def quat_wb(self):
        return self.y[:, rb.QUAT]

    @property
    def velocity_b(self):
        return self.y[:, rb.VELOCITY]

    @property
    def omega_b(self):
        return self.y[:, rb.OMEGA]

    @property
    def wing_states(self):
        return self.y[:, rb.RIGID_SIZE:]

    @property
    def euler_zyx(self):
        """``(yaw, pitch, roll)`` (rad, n × 3); positive pitch is nose-down."""
        return rb.euler_zyx(self.quat_wb)

    @property
    def final(self) -> np.ndarray:
        return self.y[-1]

    def to_dict(self) -> dict:
        return {
            "t_s": self.t.tolist(),
            "states": {n: self.y[:, i].tolist() for i, n in enumerate(self.state_names)},
            "controls": self.u.tolist(),
            "units": dict(zip(rb.RIGID_NAMES, rb.RIGID_UNITS, strict=True)),
            "num_steps": self.num_steps,
            "status": st.name(self.status),
        }


def as_model(model, *, wing_inertia=True, aerodynamics=True, gravity=True):
    """A :class:`Vehicle` becomes its :class:`FlightDynamics`; other models pass through.

    A vehicle whose wing inertia is articulated (``wing_masses``, point masses that
    follow the wings) becomes the Lagrangian body + wings
    (:class:`~flapjax.dynamics.articulated.ArticulatedFlight`) when ``wing_inertia``.
    """
    if isinstance(model, Vehicle) and model.wing_masses is not None and wing_inertia:
        return ArticulatedFlight(model, bool(aerodynamics), bool(gravity))
    if isinstance(model, Vehicle):
        return FlightDynamics(model, bool(wing_inertia), bool(aerodynamics), bool(gravity))
    if not callable(model):
        raise ValueError(f"model must be a Vehicle or a callable (t, y, u) -> dy, got {model!r}")
    return model


def _expected_state(model) -> tuple[int | None, str]:
    """State size of ``model`` (None where it does not say) and what its entries are."""
    if isinstance(model, FlightDynamics):
        rigid = (f"{rb.RIGID_SIZE} rigid-body states (position 3, quaternion 4, velocity 3, "
                 "body rate 3)")
        n_z = model.n_z
        if n_z:
            rigid += f" then {n_z} actuator states ({', '.join(model.state_names[rb.RIGID_SIZE:])})"
        return model.size, f"the state of {model.vehicle.name} is {rigid}"
    names = getattr(model, "state_names", None)
    if names:
        return len(names), f"one entry per state of the model: {', '.join(names)}"
    return None, ""


def check_state(model, x0, name: str = "x0") -> np.ndarray:
    """Validate a concrete initial state of ``model`` (NumPy, before any solve): shape and finite."""
    try:
        y = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {x0!r}") from None
    size, what = _expected_state(model)
    if size is not None and y.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {y.shape}: {what}")
    if y.ndim != 1 or y.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D state vector, got shape {y.shape}")
    bad = np.flatnonzero(~np.isfinite(y))
    if bad.size:
        names = getattr(model, "state_names", None) or ()
        label = f" ({names[bad[0]]})" if bad[0] < len(names) else ""
        raise ValueError(f"{name} must be finite, got {name}[{bad[0]}]{label} = {y[bad[0]]}")
    return y


class _Constant(eqx.Module):
    value: jnp.ndarray

    def __call__(self, t):
        return self.value


class Setup(eqx.Module):
    """Solver settings shared by every interval (static where they pick a code path)."""

    solver: diffrax.AbstractSolver
    rtol: float
    atol: float
    max_steps: int = eqx.field(static=True)
    n_save: int = eqx.field(static=True)
    adjoint: diffrax.AbstractAdjoint


def solve_interval(model, setup: Setup, y0, t_a, t_b, u_fun):
    """One adaptive solve on ``[t_a, t_b]`` with controls ``u_fun(t)``; ``(ys, status, steps)``."""
    frac = jnp.arange(1, setup.n_save + 1) / setup.n_save
    term = diffrax.ODETerm(lambda t, y, a: model(t, y, a(t)))
    sol = diffrax.diffeqsolve(
        term, setup.solver, t_a, t_b, None, y0, args=u_fun,
        saveat=diffrax.SaveAt(ts=t_a + (t_b - t_a) * frac),
        stepsize_controller=diffrax.PIDController(rtol=setup.rtol, atol=setup.atol),
        max_steps=setup.max_steps, throw=False, adjoint=setup.adjoint,
    )
    return sol.ys, st.from_solver(sol.result), sol.stats["num_steps"]


@eqx.filter_jit
def _run_chunk(model, setup, controller, u_fun, y0, memory, t_a, t_b):
    def step(carry, times):
        y, mem = carry
        ta, tb = times
        if controller is None:
            uf = u_fun
        else:
            u_k, mem = controller(ta, y, mem)
            uf = _Constant(u_k)
        ys, status, steps = solve_interval(model, setup, y, ta, tb, uf)
        us = jax.vmap(uf)(ta + (tb - ta) * jnp.arange(1, setup.n_save + 1) / setup.n_save)
        status = st.where_ok(status, ~jnp.all(jnp.isfinite(ys)), Status.nonfinite)
        return (ys[-1], mem), (ys, us, status, steps, jnp.sqrt(y @ y))

    (y, mem), out = jax.lax.scan(step, (y0, memory), (t_a, t_b))
    return y, mem, out


def _first_failure(out):
    """Index of the first failed interval of a chunk, or ``None``."""
    good = np.asarray(st.ok(out[2]))
    return None if good.all() else int(np.argmin(good))


def _failure_message(out, k, t_a, t_b, setup):
    status = st.index(out[2], k)
    why = (f"the solver reached max_steps={setup.max_steps} (steps also collapse where the "
           "vector field returns NaN/inf)" if st.name(status) == "max_steps_reached"
           else "the state became non-finite (NaN/inf)" if st.name(status) == "nonfinite"
           else f"the solver failed ({st.describe(status)})")
    return (
        f"integration failed on the control interval t = {float(t_a[k]):.6g} … "
        f"{float(t_b[k]):.6g} s: {why} (status {st.name(status)}); |y| at the interval start = "
        f"{float(out[4][k]):.6g}, rtol={setup.rtol:g}, atol={setup.atol:g} (raise max_steps or "
        f"loosen the tolerances if the motion is genuine)"
    )


def _controls_function(model, u):
    if callable(u) and not isinstance(u, jnp.ndarray | np.ndarray):
        return u
    if u is None:
        veh = getattr(model, "vehicle", None)
        if veh is None:
            raise ValueError("u is required for a model without a vehicle (no nominal controls)")
        u = veh.controls.nominal
    elif hasattr(model, "vehicle"):
        u = model.vehicle.controls.check(u)
    return _Constant(jnp.asarray(u, dtype=float))


def _default_start(model, u_fun, controller, t0):
    """Rest in hover; actuator states on their tethered steady state (``simulate`` docstring)."""
    if not hasattr(model, "hover_state"):
        raise ValueError("x0 is required for a model without hover_state()")
    veh = getattr(model, "vehicle", None)
    if veh is None or not veh.actuators:
        return model.hover_state()
    if u_fun is not None:
        u0 = u_fun(jnp.asarray(t0))
    else:
        u0 = getattr(controller, "u_trim", veh.controls.nominal)
    ss = steady_state.periodic_steady_state(veh, jnp.asarray(u0, dtype=float))
    if t0 != 0.0:
        ss_z = steady_state.states_at(veh, ss.z0, u0, [t0 / float(veh.period(u0))])[0]
    else:
        ss_z = ss.z0
    return model.hover_state(ss_z)


def _default_dt(model, u_fun, t0):
    period = getattr(model, "period", None)
    if period is None:
        raise ValueError("control_dt is required for a model without period(u)")
    return float(period(u_fun(jnp.asarray(t0))))


def simulate(
    model,
    x0=None,
    t1: float = 1.0,
    *,
    u=None,
    controller: Callable | None = None,
    memory=None,
    t0: float = 0.0,
    control_dt: float | None = None,
    saves_per_interval: int = 8,
    wing_inertia: bool = True,
    aerodynamics: bool = True,
    gravity: bool = True,
    solver: diffrax.AbstractSolver | None = None,
    rtol: float = 1e-7,
    atol: float = 1e-9,
    max_steps: int = 4096,
    adjoint: diffrax.AbstractAdjoint | None = None,
    chunk_time: float | None = None,
    progress: Callable[[float, float], None] | None = None,
    throw: bool = True,
) -> Trajectory:
    """Integrate ``model`` from state ``x0`` at ``t0`` to ``t1`` (s); see the module docstring.

    ``x0`` defaults to rest in the hover attitude, a vehicle's actuator states on
    their tethered periodic steady state at the first controls (the controller's
    ``u_trim`` where it has one), so the wings beat from the start.  A
    controller with an ``initial_memory(y0)`` method starts from that memory
    when ``memory`` is not given.  ``max_steps`` bounds each
    control interval; ``chunk_time`` (s, default two intervals' worth of at least
    two wingbeats) sets how often the status is checked and ``progress`` called.
    ``throw=False``: a failed interval ends the trajectory there (``status`` says why)
    instead of raising :class:`IntegrationError`.
    """
    model = as_model(model, wing_inertia=wing_inertia, aerodynamics=aerodynamics,
                     gravity=gravity)
    if not (np.isfinite(t1) and t1 > t0):
        raise ValueError(f"t1 must be finite and greater than t0={t0}, got {t1!r}")
    u_fun = _controls_function(model, u) if controller is None else None
    if x0 is None:
        x0 = _default_start(model, u_fun, controller, t0)
    x0 = jnp.asarray(check_state(model, x0))
    if memory is None and hasattr(controller, "initial_memory"):
        memory = controller.initial_memory(x0)
    if controller is not None and control_dt is None:
        veh = getattr(model, "vehicle", None)
        control_dt = float(model.period(veh.controls.nominal)) if veh is not None else None
    dt = control_dt if control_dt is not None else _default_dt(model, u_fun, t0)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"control_dt must be positive, got {dt!r} s")
    if saves_per_interval < 1 or max_steps < 1:
        raise ValueError("saves_per_interval and max_steps must be ≥ 1")
    n = max(1, math.ceil((t1 - t0) / dt - 1e-9))
    check_horizon(n, dt, saves_per_interval * x0.shape[0])
    per_chunk = max(1, round((chunk_time or max(2 * dt, 2.0 / 26.0)) / dt))
    n_chunks = math.ceil(n / per_chunk)
    edges = np.minimum(t0 + dt * np.arange(n_chunks * per_chunk + 1), t1)
    setup = Setup(solver or diffrax.Tsit5(), float(rtol), float(atol), int(max_steps),
                  int(saves_per_interval), adjoint or diffrax.RecursiveCheckpointAdjoint())
    ys, us, steps, y, mem = [x0[None]], [], 0, x0, memory
    status, u_first, n_done = Status.successful, None, 0
    for c in range(n_chunks):
        t_a = jnp.asarray(edges[c * per_chunk:(c + 1) * per_chunk])
        t_b = jnp.asarray(edges[c * per_chunk + 1:(c + 1) * per_chunk + 1])
        y, mem, out = _run_chunk(model, setup, controller, u_fun, y, mem, t_a, t_b)
        u_first = np.asarray(out[1])[0, :1] if u_first is None else u_first
        k = _first_failure(out)
        if k is not None and throw:
            raise IntegrationError(_failure_message(out, k, t_a, t_b, setup))
        done = len(t_a) if k is None else k
        ys.append(np.asarray(out[0])[:done].reshape(-1, x0.shape[0]))
        us.append(np.asarray(out[1])[:done].reshape(-1, out[1].shape[-1]))
        steps += int(np.sum(np.asarray(out[3])[:done]))
        n_done += done
        if k is not None:
            status = st.index(out[2], k)
            break
        if progress is not None:
            progress(float(edges[(c + 1) * per_chunk]) - t0, t1 - t0)
    edges = edges[:n_done + 1]
    frac = np.arange(1, saves_per_interval + 1) / saves_per_interval
    times = (edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * frac).reshape(-1)
    keep = np.concatenate([[True], np.repeat(edges[1:] > edges[:-1], saves_per_interval)])
    y_all = np.concatenate(ys)[keep]
    u_all = np.concatenate([u_first, *us])[keep]
    names = tuple(getattr(model, "state_names", None) or
                  tuple(f"y{i}" for i in range(x0.shape[0])))
    return Trajectory(np.concatenate([[t0], times])[keep], y_all, u_all, names, steps, status)


def trim_state_vector(model, attitude_wb):
    """Rest at the origin with attitude ``attitude_wb`` as a full state vector of ``model``."""
    y = rb.rigid_state(quat_wb=rotmat_to_quat(np.asarray(attitude_wb)))
    n_z = getattr(model, "n_z", 0)
    return jnp.concatenate([y, jnp.zeros(n_z)])
