"""Periodic orbits of the time-periodic flight model, Floquet stability, wing steady states.

Hover limit cycle (:func:`periodic_orbit`)
    Shooting on the one-period flow map ``Φ_T`` of
    :class:`~flapjax.dynamics.FlightDynamics`.  The orbit starts at the world
    origin in a given attitude (default the vehicle's hover attitude) at wingbeat
    phase 0; the unknowns are the initial body velocity and rate and the free
    control inputs, the residual is ``Φ_T(y₀) ⊖ y₀`` in the 12 chart coordinates
    of :mod:`flapjax.dynamics.rigid_body` (plus the wing states' ``z(T) − z(0)``).
    With 6 free inputs all 12 equations are solved; with 3 free *symmetric*
    inputs at a left–right symmetric operating point of a mirror-paired vehicle,
    the lateral equations hold by symmetry and the longitudinal ones
    ``(x, z, θ_y, u, w, q)`` are solved with unknowns ``(u, w, q)`` — the
    periodic counterpart of the averaged hover trim.  The fixed point and the
    monodromy ``M`` come from :mod:`flapjax.analysis.periodic_map` (Newton on the
    scaled unknowns and equations, iterated from the host one jitted step per
    iterate, ``fixed_point_stepped``; Jacobians by forward mode through
    ``diffeqsolve``, ``adjoint=diffrax.ForwardMode()``).  The closure
    ``‖Φ_T(y₀) ⊖ y₀‖`` is checked on all components; a non-converged solve
    raises :class:`ShootingError` with that residual (``throw=False``: the
    orbit's ``status`` says why).

Floquet analysis and the comparison with the averaged model are in
:mod:`flapjax.analysis.floquet`; the tethered steady state of the wings' own
actuator states in :mod:`flapjax.analysis.steady_state` (both re-exported here).
"""

from __future__ import annotations

import dataclasses

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.analysis import periodic_map as pm
from flapjax.analysis.averaging import checked_controls
from flapjax.analysis.floquet import (  # noqa: F401  (re-exported)
    AveragingComparison,
    _c,
    _relative,
    exponents,
    floquet,
    match,
)
from flapjax.analysis.linearize import linearize
from flapjax.analysis.scales import input_scale, state_scale
from flapjax.analysis.steady_state import (  # noqa: F401  (re-exported)
    STEADY_TOL,
    SteadyState,
    periodic_steady_state,
)
from flapjax.analysis.trim import default_free, hover_trim
from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.stepping import unit_interval
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.frames import rotmat_to_quat
from flapjax.status import ShootingError, Status  # noqa: F401  (re-exported)

LONGITUDINAL_CHART = (0, 2, 4, 6, 8, 10)  # x, z, dtheta_y, u, w, q
LONGITUDINAL_RATES = (0, 2, 4)  # u, w, q within (v_b, omega_b)

class FlowSetup(eqx.Module):
    """ODE solver settings of a flow map: adaptive (``steps=None``) or ``steps`` equal steps."""

    solver: diffrax.AbstractSolver
    rtol: float
    atol: float
    steps: int | None = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)


def flow_setup(solver=None, rtol=1e-11, atol=1e-13, steps=None, max_steps=20000) -> FlowSetup:
    return FlowSetup(solver or diffrax.Dopri8(), float(rtol), float(atol),
                     None if steps is None else int(steps), int(max_steps))


def flow(field, y0, args, t0, t1, setup: FlowSetup):
    """``y(t1)`` from ``y(t0) = y0`` under ``field(t, y, args)``; forward-mode differentiable.

    Returns ``(y1, status)``: diffrax's result as a :class:`~flapjax.status.Status`.
    """
    if setup.steps is None:
        ctrl, dt0 = diffrax.PIDController(rtol=setup.rtol, atol=setup.atol), None
    else:
        ctrl, dt0 = diffrax.ConstantStepSize(), 1.0 / setup.steps
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(unit_interval(field, t0, t1 - t0)), setup.solver, 0.0, 1.0, dt0, y0,
        args=args,
        stepsize_controller=ctrl, max_steps=setup.max_steps, throw=False,
        adjoint=diffrax.ForwardMode(), saveat=diffrax.SaveAt(t1=True),
    )
    return sol.ys[-1], st.from_solver(sol.result)


# --- hover periodic orbit ---------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class OrbitProblem:
    """Static part of a shooting problem (hashable)."""

    input_index: tuple[int, ...]
    rate_index: tuple[int, ...]  # unknown entries of (v_b, omega_b)
    equations: tuple[int, ...]  # chart residual components solved
    n_z: int
    input_scale: tuple[float, ...] = ()  # typical magnitude of each free input

    @property
    def columns(self) -> np.ndarray:
        """Chart components of ``y₀`` that are unknowns: free rates, then every wing state."""
        return np.array([6 + i for i in self.rate_index] + list(range(12, 12 + self.n_z)), int)

    @property
    def rows(self) -> np.ndarray:
        """Chart components of the closure residual solved: the equations, every wing state."""
        return np.array(self.equations + tuple(range(12, 12 + self.n_z)), dtype=int)


class PeriodicOrbit(eqx.Module):
    """A periodic orbit and its Floquet analysis (SI; chart coordinates of ``rigid_body``).

    ``y0``: state at ``t = 0`` on the orbit; ``u``: controls; ``period`` (s);
    ``residual``: ``Φ_T(y₀) ⊖ y₀`` (all components); ``monodromy`` (n × n);
    ``multipliers``; ``exponents`` (1/s); ``status``
    (:class:`~flapjax.status.Status`): ``successful``, the flow map's diffrax
    failure (e.g. ``max_steps_reached``), ``nonfinite``, or above ``tol``
    Newton's failure (``nonlinear_max_steps_reached``: out of iterations) or
    ``residual_too_large``.
    """

    y0: np.ndarray
    u: np.ndarray
    period: float
    residual: np.ndarray
    iterations: int
    monodromy: np.ndarray
    multipliers: np.ndarray | None
    exponents: np.ndarray | None
    free: tuple[str, ...] = eqx.field(static=True)
    wing_inertia: bool = eqx.field(static=True)
    status: Status

    @property
    def converged(self) -> bool:
        return bool(st.ok(self.status))

    @property
    def residual_norm(self) -> float:
        return float(np.linalg.norm(self.residual))

    @property
    def chart_names(self) -> tuple[str, ...]:
        n_z = self.y0.shape[0] - rb.RIGID_SIZE
        return rb.CHART_NAMES + tuple(f"z{i}" for i in range(n_z))


def _plus(y_ref, delta):
    n_r = rb.RIGID_SIZE
    return jnp.concatenate([rb.boxplus(y_ref[:n_r], delta[:12]), y_ref[n_r:] + delta[12:]])


def _minus(y, y_ref):
    n_r = rb.RIGID_SIZE
    return jnp.concatenate([rb.boxminus(y[:n_r], y_ref[:n_r]), y[n_r:] - y_ref[n_r:]])


def newton_fraction(history, tol) -> float:
    """How far Newton has come, in [0, 1): decades of residual removed over decades to go."""
    first, last = history[0], history[-1]
    if not (first > tol and np.isfinite(last)):
        return 0.0 if not np.isfinite(last) else 0.99
    done = np.log10(first / max(last, tol)) / np.log10(first / tol)
    return float(np.clip(done, 0.0, 0.99))


class _OrbitMap(eqx.Module):
    """The one-period map ``(y₀, u) ↦ Φ_T(y₀)`` (``T`` the period at ``u``)."""

    dyn: FlightDynamics
    setup: FlowSetup

    def __call__(self, y, u):
        y1, _ = flow(self.dyn, y, u, 0.0, self.dyn.period(u), self.setup)
        return y1


def _embed(problem, y_start, u_start, theta, scale, in_scale):
    """Start ``(y₀, u)`` of the scaled unknowns ``θ`` (free rates and wing states, free inputs)."""
    n = 12 + problem.n_z
    cols = problem.columns
    delta = jnp.zeros(n).at[cols].set(theta[:len(cols)] * scale[cols])
    u = u_start.at[jnp.asarray(problem.input_index, dtype=int)].add(theta[len(cols):] * in_scale)
    return _plus(y_start, delta), u


def _orbit_residual(P, theta, args):
    """The solved chart components of ``Φ_T(y₀) ⊖ y₀``, scaled, at the scaled unknowns ``θ``."""
    problem, y_start, u_start, scale, in_scale = args
    y, u = _embed(problem, y_start, u_start, theta, scale, in_scale)
    return _minus(P(y, u), y)[problem.rows] / scale[problem.rows]


@eqx.filter_jit
def _orbit_end(problem, dyn, setup, y_start, u_start, scale, in_scale, theta):
    """``(y₀, u, Floquet analysis, flow status)`` at the solved unknowns ``θ``: the Floquet
    analysis of the chart map ``δ ↦ Φ_T(y₀ ⊞ δ) ⊖ y₀`` at ``δ = 0`` gives the full residual
    (its image) and the monodromy in one forward-mode pass."""
    P = _OrbitMap(dyn, setup)
    y0, u = _embed(problem, y_start, u_start, theta, scale, in_scale)
    mult = pm.floquet_multipliers(lambda delta, _: _minus(P(_plus(y0, delta), u), y0),
                                  jnp.zeros(12 + problem.n_z))
    _, flow_status = flow(dyn, y0, u, 0.0, dyn.period(u), setup)
    return y0, u, mult, flow_status


def _newton(problem, dyn, y0, u, setup, tol, max_iter, progress=None):
    """Newton on the closure residual, then the monodromy at the orbit, with the status and
    the residual history (2-norms, SI, per iterate).

    Unknowns: the free rate components (and wing states) of ``y₀`` and the free inputs,
    scaled; position and attitude at ``t = 0`` stay fixed.  Equations: the solved chart
    components of ``Φ_T(y₀) ⊖ y₀``, scaled.  Newton from the host, one jitted step per
    iterate (``periodic_map.fixed_point_stepped``: no host callback compiled in).
    Returns ``(y0, u, residual, Floquet analysis, status, iterations, history, flow failed)``.
    """
    scale = state_scale(dyn.vehicle, u, dyn.n_z)
    in_scale = jnp.asarray(np.asarray(problem.input_scale))
    history = []

    def note(norm):  # after each Newton iterate, and at the orbit
        history.append(float(norm))
        if progress is not None:
            progress(newton_fraction(history, tol))

    y_start, u_start = jnp.asarray(y0), jnp.asarray(u)
    n_theta = len(problem.columns) + len(problem.input_index)
    fp = pm.fixed_point_stepped(
        _OrbitMap(dyn, setup), jnp.zeros(n_theta), (problem, y_start, u_start, scale, in_scale),
        residual=_orbit_residual, rtol=float(tol), atol=float(tol), max_steps=int(max_iter),
        progress=lambda r: note(np.linalg.norm(r * np.asarray(scale)[problem.rows])))
    y0, u, mult, flow_status = _orbit_end(problem, dyn, setup, y_start, u_start, scale, in_scale,
                                          fp.value)
    res = np.asarray(mult.image)
    flowed = st.ok(flow_status)
    status = st.first(pm.solve_status(fp.status, res, tol, norm=np.linalg.norm),
                      (~flowed, flow_status))
    note(np.linalg.norm(res))
    return y0, u, res, mult, status, int(fp.iterations), history, not bool(flowed)


def _orbit_problem(vehicle, free, u_base, n_z):
    c = vehicle.controls
    free = tuple(free)
    index = tuple(c.index(n) for n in free)
    scale = tuple(float(s) for s in input_scale(vehicle, index))
    if len(free) == 6:
        return OrbitProblem(index, tuple(range(6)), tuple(range(12)), n_z, scale)
    if len(free) == 3:
        a_l, a_r = np.asarray(c.A_left), np.asarray(c.A_right)
        p_l, p_r = (np.asarray(p) for p in c.wing_params(jnp.asarray(u_base)))
        symmetric = (vehicle.mirrored
                     and all(np.array_equal(a_l[:, j], a_r[:, j]) for j in index)
                     and np.allclose(p_l, p_r, rtol=0.0, atol=1e-15))
        if symmetric:
            return OrbitProblem(index, LONGITUDINAL_RATES, LONGITUDINAL_CHART, n_z, scale)
        raise ValueError(
            f"free={free}: three free inputs need symmetric inputs at a left-right symmetric "
            "operating point (then only the longitudinal equations are solved); give 6 inputs"
        )
    raise ValueError(f"free must name 6 inputs (or 3 symmetric ones), got {len(free)}: {free}")


def check_attitude(attitude_wb, name: str = "attitude_wb") -> np.ndarray:
    """A concrete attitude ``R_wb``: a finite (3, 3) proper rotation matrix (NumPy check)."""
    try:
        r = np.asarray(attitude_wb, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (3, 3) rotation matrix, got {attitude_wb!r}") from None
    if r.shape != (3, 3):
        raise ValueError(f"{name} must be a (3, 3) rotation matrix, got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError(f"{name} must be finite, got {r.tolist()}")
    if not (np.allclose(r @ r.T, np.eye(3), atol=1e-9) and np.linalg.det(r) > 0):
        raise ValueError(f"{name} must be a proper rotation matrix (R Rᵀ = 1, det R = +1), "
                         f"got {r.tolist()}")
    return r


def check_wing_states(dyn: FlightDynamics, z0, name: str = "z0") -> np.ndarray:
    """Concrete starting actuator states (all actuators, all members): shape and finite."""
    try:
        z = np.asarray(z0, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {z0!r}") from None
    n_z = dyn.n_z
    if z.shape != (n_z,):
        what = (f"actuator states {', '.join(dyn.state_names[rb.RIGID_SIZE:])}" if n_z
                else f"{dyn.vehicle.name} has no actuator states")
        raise ValueError(f"{name} must have shape ({n_z},) ({what}), got shape {z.shape}")
    bad = np.flatnonzero(~np.isfinite(z))
    if bad.size:
        raise ValueError(f"{name} must be finite, got {name}[{bad[0]}] = {z[bad[0]]}")
    return z


def periodic_orbit(
    vehicle, u0=None, *, free=None, attitude_wb=None, z0=None, wing_inertia: bool = True,
    aerodynamics: bool = True, gravity: bool = True, solver=None, steps: int | None = 256,
    rtol: float = 1e-11, atol: float = 1e-13, tol: float = 1e-10, max_iter: int = 20,
    max_steps: int = 20000, throw: bool = True, progress=None,
) -> PeriodicOrbit:
    """Hover periodic orbit by shooting, and its Floquet analysis (module docstring).

    ``u0``: starting controls (default nominal; a hover trim's ``.u`` is a good
    start); ``free``: inputs adjusted (default the preset's trim inputs);
    ``attitude_wb``: attitude at ``t = 0`` (default ``vehicle.attitude_wb``);
    ``z0``: starting wing states (both wings) for families that have them.
    ``tol``: bound on ``‖Φ_T(y₀) ⊖ y₀‖`` (SI chart units).  The flow map uses
    ``steps`` equal steps per period of ``solver`` (default ``Tsit5``), a
    smooth map on which Newton converges to round-off; ``steps=None`` selects
    adaptive steps (``rtol``, ``atol``; closure then limited by the solver's
    step selection).  ``throw=False`` returns a non-closing orbit (with
    ``monodromy`` at the last iterate) and its ``status`` instead of raising
    :class:`ShootingError`.  ``progress(fraction)`` is called after each Newton
    step (:func:`newton_fraction`: decades of residual removed so far).
    """

    dyn = FlightDynamics(vehicle, bool(wing_inertia), bool(aerodynamics), bool(gravity))
    u_base = jnp.asarray(checked_controls(vehicle, u0))
    free = default_free(vehicle) if free is None else ((free,) if isinstance(free, str)
                                                       else tuple(free))
    problem = _orbit_problem(vehicle, free, u_base, dyn.n_z)
    att = vehicle.attitude_wb if attitude_wb is None else check_attitude(attitude_wb)
    y_start = rb.rigid_state(quat_wb=rotmat_to_quat(np.asarray(att)))
    z_start = jnp.zeros(dyn.n_z) if z0 is None else jnp.asarray(check_wing_states(dyn, z0))
    y_start = jnp.concatenate([y_start, z_start])
    setup = flow_setup(solver or diffrax.Tsit5(), rtol, atol, steps, max_steps)
    y0, u, res, mult, status, iters, history, flow_failed = _newton(
        problem, dyn, y_start, u_base, setup, tol, max_iter, progress)
    period = float(dyn.period(u))
    mono = np.asarray(mult.monodromy)
    mu, lam = (exponents(mult.multipliers, period) if np.all(np.isfinite(mono))
               else (None, None))
    orbit = PeriodicOrbit(np.asarray(y0), np.asarray(u), period, res, iters, mono, mu, lam,
                          free, bool(wing_inertia), status)
    if throw and not orbit.converged:
        raise ShootingError(_orbit_failure(res, status, iters, tol, free, max_steps, history,
                                           flow_failed), orbit)
    return orbit


def _orbit_failure(full, status, iters, tol, free, max_steps, history, flow_failed):
    names = rb.CHART_NAMES + tuple(f"z{i}" for i in range(full.shape[0] - 12))
    if flow_failed:
        why = (f"the one-period integration failed ({st.name(status)}; max_steps={max_steps}): "
               "raise max_steps, or use fixed steps (steps=256)")
    elif not np.all(np.isfinite(full)):
        why = "the flow map returned non-finite values"
    else:
        trail = ", ".join(f"{h:.1e}" for h in history[-4:])
        why = (f"Newton did not converge in {iters} iterations (residual history … {trail}); "
               "raise max_iter or start from a hover trim's u")
    finite = np.where(np.isfinite(full), np.abs(full), np.inf)
    worst = int(np.argmax(finite))
    return (f"periodic orbit did not close (status {st.name(status)}): {why}; "
            f"‖x(T) − x(0)‖ = {np.linalg.norm(full):.3e} "
            f"> tol {tol:.1e} (largest component {names[worst]} = {full[worst]:.3e}); "
            f"free inputs: {', '.join(free)}")


def compare_averaging(vehicle, trim=None, *, zero_tol: float = 1e-6, progress=None,
                      **orbit_options):
    """Floquet exponents (wing inertia off and on) beside the averaged model's eigenvalues.

    ``trim``: a hover trim of ``vehicle`` (default :func:`~flapjax.analysis.trim.hover_trim`);
    its inputs start the shooting and its free inputs are adjusted.  ``progress(fraction)``
    (0 … 1 over both orbits) after each Newton step.
    """
    trim = hover_trim(vehicle) if trim is None else trim
    eig = np.linalg.eigvals(linearize(vehicle, trim).A)
    eig = eig[np.argsort(-eig.real, kind="stable")]
    free = orbit_options.pop("free", None) or tuple(
        n for n in trim.free if n not in ("pitch", "roll"))
    def part(k):
        return None if progress is None else (lambda f: progress((k + f) / 2))

    orbits = [
        periodic_orbit(vehicle, trim.u, free=free, attitude_wb=trim.attitude_wb,
                       wing_inertia=wi, progress=part(k), **orbit_options)
        for k, wi in enumerate((False, True))
    ]
    if progress is not None:
        progress(1.0)
    lam = [match(eig, o.exponents) for o in orbits]
    return AveragingComparison(eig, lam[0], lam[1], _relative(eig, lam[0], zero_tol),
                               _relative(eig, lam[1], zero_tol), orbits[0], orbits[1],
                               zero_tol)
