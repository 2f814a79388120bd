"""Time-accurate simulation on the host: :func:`simulate` and the :class:`Trajectory` it returns.

:func:`simulate` is the host-side driver over the intervals of :func:`flapjax.fly`
(the same sampling, solver and controller interface, :mod:`flapjax.flight`): it runs
them in jitted chunks of a few wingbeats (``lax.scan``), checks the solver
status after each chunk, calls ``progress(t_done, t_total)`` and returns NumPy
arrays.  A solve that hits ``max_steps`` (per control interval) or produces a
non-finite state raises :class:`IntegrationError` naming the interval, the
solver's message and the state norm; nothing returns NaN silently.  With
``throw=False`` the integration stops at the failed interval instead and the
:class:`Trajectory` (up to the last good interval) carries diffrax's result as
its ``status`` (:class:`flapjax.status.Status`).  Use :func:`flapjax.fly` inside
``jit``, ``vmap`` or ``grad``; use :func:`simulate` for long horizons with progress.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import flight as fl
from flapjax import status as st
from flapjax.control.feedback import (  # noqa: F401  (re-exported)
    StateFeedback,
    discrete_lqr,
    lqr_controller,
    lqr_design,
    twelve_state,
)
from flapjax.dynamics import rigid_body as rb
from flapjax.flight import Setup, as_model, check_state, solve_interval  # noqa: F401  (re-exported)
from flapjax.frames import rotmat_to_quat
from flapjax.status import IntegrationError, Status  # noqa: F401  (re-exported)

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


class Trajectory(fl.StateAccess, eqx.Module):
    """Saved states ``y (n, n_y)`` at times ``t (n,)`` (s) and the controls ``u (n, n_u)`` held there.

    ``status``: diffrax's result of the first failed interval (``nonfinite`` for
    a non-finite state), ``successful`` if the whole horizon was integrated;
    ``info``: the controller's per-sample info (stacked over the intervals flown).
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...] = eqx.field(static=True)
    num_steps: int = eqx.field(static=True, default=0)
    status: Status = eqx.field(default_factory=lambda: Status.successful)
    info: object = None

    @property
    def converged(self) -> bool:
        """Was the whole horizon integrated?"""
        return bool(st.ok(self.status))

    def to_dict(self) -> dict:
        return {
            "t_s": self.t.tolist(),
            "states": {n: self.y[:, i].tolist() for i, n in enumerate(self.state_names)},
            "controls": self.u.tolist(),
            "units": dict(zip(rb.RIGID_NAMES, rb.RIGID_UNITS, strict=True)),
            "num_steps": self.num_steps,
            "status": st.name(self.status),
        }


_run_chunk = eqx.filter_jit(fl.run_intervals)


def _first_failure(out):
    """Index of the first failed interval of a chunk, or ``None``."""
    good = np.asarray(st.ok(out[3]))
    return None if good.all() else int(np.argmin(good))


def _failure_message(out, k, t_a, t_b, setup):
    status = st.index(out[3], k)
    why = (f"the solver reached max_steps={setup.max_steps} (steps also collapse where the "
           "vector field returns NaN/inf)" if st.name(status) == "max_steps_reached"
           else "the state became non-finite (NaN/inf)" if st.name(status) == "nonfinite"
           else "the measured state left the controller's envelope (the vehicle fell or "
                "tumbled)" if st.name(status) == "outside_envelope"
           else f"the solver failed ({st.describe(status)})")
    return (
        f"integration failed on the control interval t = {float(t_a[k]):.6g} … "
        f"{float(t_b[k]):.6g} s: {why} (status {st.name(status)}); |y| at the interval start = "
        f"{float(out[5][k]):.6g}, rtol={setup.rtol:g}, atol={setup.atol:g} (raise max_steps or "
        f"loosen the tolerances if the motion is genuine)"
    )


def simulate(
    model,
    x0=None,
    t1: float = 1.0,
    *,
    u=None,
    controller=None,
    reference=None,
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
    steps: int | None = None,
    max_steps: int = 4096,
    adjoint: diffrax.AbstractAdjoint | None = None,
    chunk_time: float | None = None,
    progress: Callable[[float, float], None] | None = None,
    throw: bool = True,
) -> Trajectory:
    """Integrate ``model`` from state ``x0`` at ``t0`` to ``t1`` (s); see the module docstring.

    The arguments are :func:`flapjax.fly`'s (``saves_per_interval`` is its
    ``saves``).  ``x0`` defaults to :func:`flapjax.initial_state` at the first
    controls (the controller's ``u_trim`` where it has one), so the wings beat
    from the start; the controller's memory starts at its ``init`` unless
    ``memory`` is given.  ``chunk_time`` (s, default two intervals' worth of at
    least two wingbeats) sets how often the status is checked and ``progress``
    called.  ``throw=False``: a failed interval ends the trajectory there
    (``status`` says why) instead of raising :class:`IntegrationError`.
    """
    model = as_model(model, wing_inertia=wing_inertia, aerodynamics=aerodynamics,
                     gravity=gravity)
    if not (np.isfinite(t1) and t1 > t0):
        raise ValueError(f"t1 must be finite and greater than t0={t0}, got {t1!r}")
    if controller is not None and not isinstance(controller, fl.AbstractController):
        raise ValueError("controller must be a flapjax.control.AbstractController (init, "
                         f"__call__(t, y, reference, memory) -> (u, memory, info)), got {controller!r}")
    u_fun = fl.controls_function(model, u) if controller is None else None
    if x0 is None:
        x0 = fl.initial_state(model, fl.start_controls(model, u_fun, controller, t0), t0=t0)
    x0 = jnp.asarray(check_state(model, x0))
    dt = fl.default_control_dt(model, controller, u_fun, t0) if control_dt is None else control_dt
    setup = fl.setup(solver, rtol, atol, max_steps, saves_per_interval, adjoint, steps)
    n = len(fl.interval_edges(float(t0), float(t1), float(dt))) - 1
    check_horizon(n, dt, saves_per_interval * x0.shape[0])
    per_chunk = max(1, round((chunk_time or max(2 * dt, 2.0 / 26.0)) / dt))
    n_chunks = math.ceil(n / per_chunk)
    edges = np.minimum(t0 + dt * np.arange(n_chunks * per_chunk + 1), t1)
    carry = fl.start_carry(controller, reference, x0, t0, memory)
    ys, us, infos, n_steps, n_done, status = [x0[None]], [], [], 0, 0, Status.successful
    for c in range(n_chunks):
        t_a = jnp.asarray(edges[c * per_chunk:(c + 1) * per_chunk])
        t_b = jnp.asarray(edges[c * per_chunk + 1:(c + 1) * per_chunk + 1])
        carry, out = _run_chunk(model, setup, controller, reference, u_fun, carry, t_a, t_b)
        if c == 0:
            us.append(np.asarray(out[1])[0, :1])
        k = _first_failure(out)
        if k is not None and throw:
            raise IntegrationError(_failure_message(out, k, t_a, t_b, setup))
        done = len(t_a) if k is None else k
        ys.append(np.asarray(out[0])[:done].reshape(-1, x0.shape[0]))
        us.append(np.asarray(out[1])[:done].reshape(-1, out[1].shape[-1]))
        infos.append(jax.tree.map(lambda a, d=done: np.asarray(a)[:d], out[2]))
        n_steps += int(np.sum(np.asarray(out[4])[:done]))
        n_done += done
        if k is not None:
            status = st.index(out[3], k)
            break
        if progress is not None:
            progress(float(edges[(c + 1) * per_chunk]) - t0, t1 - t0)
    edges = edges[:n_done + 1]
    real = edges[1:] > edges[:-1]
    keep = np.concatenate([[True], np.repeat(real, saves_per_interval)])
    info = jax.tree.map(lambda *a: np.concatenate(a)[real], *infos)
    names = tuple(getattr(model, "state_names", None) or
                  tuple(f"y{i}" for i in range(x0.shape[0])))
    return Trajectory(fl.save_times(edges, saves_per_interval)[keep],
                      np.concatenate(ys)[keep], np.concatenate(us)[keep], names, n_steps, status,
                      info)


def trim_state_vector(model, attitude_wb):
    """Rest at the origin with attitude ``attitude_wb`` as a full state vector of ``model``."""
    y = rb.rigid_state(quat_wb=rotmat_to_quat(np.asarray(attitude_wb)))
    n_z = getattr(model, "n_z", 0)
    return jnp.concatenate([y, jnp.zeros(n_z)])
