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
    periodic counterpart of the averaged hover trim.  Newton's method whose
    Jacobian ``[(M − 1)_free columns, ∂Φ_T/∂u_free]`` comes, with the monodromy
    ``M``, from one ``jax.jacfwd`` through ``diffeqsolve``
    (``adjoint=diffrax.ForwardMode()``) per iteration.  The closure ``‖Φ_T(y₀) ⊖ y₀‖`` is
    checked on all components; a non-converged solve raises
    :class:`ShootingError` with that residual.

Floquet analysis
    The monodromy matrix ``M = ∂(Φ_T(y₀ ⊞ δ) ⊖ y₀)/∂δ`` at ``δ = 0`` by
    ``jax.jacfwd``; multipliers ``μ = eig M``, exponents ``λ = log μ / T``
    (1/s; principal branch).  Translations and yaw about the vertical leave the
    dynamics unchanged, so four multipliers are exactly 1.
    :func:`compare_averaging` puts the exponents beside the eigenvalues of the
    cycle-averaged model's ``A`` (:func:`flapjax.analysis.linearize.linearize`),
    with the wings' inertia on and off.

Wing states (:func:`periodic_steady_state`)
    For kinematics families whose wings carry ODE states (e.g.
    :class:`~flapjax.kinematics.passive_pitch.PassivePitchKinematics`), the
    periodic steady state of one wing with the body held still: ``z₀`` with
    ``φ_T(z₀; p) = z₀``, by Newton shooting.  ``optimistix.root_find``'s
    implicit adjoint differentiates it by the implicit function theorem,
    ``dz₀/dp = (1 − ∂φ_T/∂z)⁻¹ ∂φ_T/∂p``, so cycle averages, effectiveness and
    trims differentiate through it unchanged.
"""

from __future__ import annotations

import dataclasses

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.optimize

from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.vehicle import FlightDynamics, wing_state_size
from flapjax.frames import rotmat_to_quat

LONGITUDINAL_CHART = (0, 2, 4, 6, 8, 10)  # x, z, dtheta_y, u, w, q
LONGITUDINAL_RATES = (0, 2, 4)  # u, w, q within (v_b, omega_b)


class ShootingError(RuntimeError):
    """A periodic-orbit or steady-state shooting solve did not close; the message gives the residual."""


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

    Returns ``(y1, ok)``; ``ok`` is False if the solver failed (max steps).
    """
    if setup.steps is None:
        ctrl, dt0 = diffrax.PIDController(rtol=setup.rtol, atol=setup.atol), None
    else:
        ctrl, dt0 = diffrax.ConstantStepSize(), (t1 - t0) / setup.steps
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field), setup.solver, t0, t1, dt0, y0, args=args,
        stepsize_controller=ctrl, max_steps=setup.max_steps, throw=False,
        adjoint=diffrax.ForwardMode(), saveat=diffrax.SaveAt(t1=True),
    )
    return sol.ys[-1], sol.result == diffrax.RESULTS.successful


# --- hover periodic orbit ---------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class OrbitProblem:
    """Static part of a shooting problem (hashable)."""

    input_index: tuple[int, ...]
    rate_index: tuple[int, ...]  # unknown entries of (v_b, omega_b)
    equations: tuple[int, ...]  # chart residual components solved
    n_z: int
    input_scale: tuple[float, ...] = ()  # typical magnitude of each free input


class PeriodicOrbit(eqx.Module):
    """A periodic orbit and its Floquet analysis (SI; chart coordinates of ``rigid_body``).

    ``y0``: state at ``t = 0`` on the orbit; ``u``: controls; ``period`` (s);
    ``residual``: ``Φ_T(y₀) ⊖ y₀`` (all components); ``monodromy`` (n × n);
    ``multipliers``; ``exponents`` (1/s).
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

    @property
    def residual_norm(self) -> float:
        return float(np.linalg.norm(self.residual))

    @property
    def chart_names(self) -> tuple[str, ...]:
        n_z = self.y0.shape[0] - rb.RIGID_SIZE
        return rb.CHART_NAMES + tuple(f"z{i}" for i in range(n_z))


def chart_flow(dyn: FlightDynamics, y_ref, u, period, setup):
    """``δ ↦ Φ_T(y_ref ⊞ δ) ⊖ y_ref`` (chart coordinates, wing states appended)."""
    n_r = rb.RIGID_SIZE

    def g(delta):
        y0 = jnp.concatenate([rb.boxplus(y_ref[:n_r], delta[:12]), y_ref[n_r:] + delta[12:]])
        y1, _ = flow(dyn, y0, u, 0.0, period, setup)
        return jnp.concatenate([rb.boxminus(y1[:n_r], y_ref[:n_r]), y1[n_r:] - y_ref[n_r:]])

    return g


def _scales(dyn: FlightDynamics, u):
    """Typical magnitudes of the chart coordinates: R, 1 rad, R f, f (R wing length)."""
    f = float(1.0 / dyn.period(u))
    length = float(dyn.vehicle.wing.tip_radius)
    return np.array([length] * 3 + [1.0] * 3 + [length * f] * 3 + [f] * 3 + [1.0] * 2 * dyn.n_z)


@eqx.filter_jit
def _shoot(dyn, y_ref, u, input_index, setup):
    """Closure residual ``Φ_T(y_ref) ⊖ y_ref`` with its Jacobians in ``δ`` (monodromy) and free ``u``.

    Returns ``(residual, M, B, ok)``.
    """
    n = 12 + 2 * dyn.n_z
    idx = jnp.asarray(input_index, dtype=int)

    def g(delta, du):
        uu = u.at[idx].add(du)
        y1, ok = flow(dyn, _plus(y_ref, delta), uu, 0.0, dyn.period(uu), setup)
        return _minus(y1, y_ref), (_minus(y1, y_ref), ok)

    (m, b), (res, ok) = jax.jacfwd(g, argnums=(0, 1), has_aux=True)(
        jnp.zeros(n), jnp.zeros(len(input_index)))
    return res, m, b, ok


def _plus(y_ref, delta):
    n_r = rb.RIGID_SIZE
    return jnp.concatenate([rb.boxplus(y_ref[:n_r], delta[:12]), y_ref[n_r:] + delta[12:]])


def _minus(y, y_ref):
    n_r = rb.RIGID_SIZE
    return jnp.concatenate([rb.boxminus(y[:n_r], y_ref[:n_r]), y[n_r:] - y_ref[n_r:]])


def _newton(problem, dyn, y0, u, setup, tol, max_iter):
    """Newton iterations on the closure residual; Jacobian ``[(M − 1)_cols, B]`` per step.

    The unknowns are the free rate components (and wing states) of ``y0`` and
    the free inputs; position and attitude at ``t = 0`` stay fixed.
    """
    n = 12 + 2 * problem.n_z
    cols = np.array([6 + i for i in problem.rate_index] + list(range(12, n)), dtype=int)
    rows = np.array(problem.equations + tuple(range(12, n)), dtype=int)
    scale = _scales(dyn, u)
    in_scale = np.asarray(problem.input_scale)
    y0, u = jnp.asarray(y0), jnp.asarray(u)
    history = []
    for it in range(max_iter + 1):
        res, m, b, ok = (np.asarray(a) for a in _shoot(dyn, y0, u, problem.input_index, setup))
        if not bool(ok) or not np.all(np.isfinite(res)):
            return y0, u, res, m, bool(ok), it, history
        norm = float(np.linalg.norm(res))
        history.append(norm)
        stalled = len(history) > 1 and norm > 0.25 * history[-2]
        if (norm <= tol and (norm <= 1e-3 * tol or stalled)) or it == max_iter:
            return y0, u, res, m, True, it, history
        jac = np.concatenate([(m - np.eye(n))[np.ix_(rows, cols)], b[rows]], axis=1)
        jac_s = jac / scale[rows, None] * np.concatenate([scale[cols], in_scale])
        step = np.linalg.lstsq(jac_s, -res[rows] / scale[rows], rcond=None)[0]
        step = step * np.concatenate([scale[cols], in_scale])
        delta = np.zeros(n)
        delta[cols] = step[:len(cols)]
        y0 = _plus(y0, jnp.asarray(delta))
        u = u.at[jnp.asarray(problem.input_index)].add(jnp.asarray(step[len(cols):]))
    raise AssertionError("unreachable")


def floquet(monodromy, period):
    """Multipliers ``eig M`` and exponents ``log μ / T`` (1/s), sorted by decreasing real exponent."""
    mu = np.linalg.eigvals(np.asarray(monodromy))
    lam = np.log(mu.astype(complex)) / period
    order = np.argsort(-lam.real, kind="stable")
    return mu[order], lam[order]


def _orbit_problem(vehicle, free, u_base, n_z):
    c = vehicle.controls
    free = tuple(free)
    index = tuple(c.index(n) for n in free)
    scale = tuple(float(c.scale()[j]) for j in index)
    if len(free) == 6:
        return OrbitProblem(index, tuple(range(6)), tuple(range(12)), n_z, scale)
    if len(free) == 3:
        a_l, a_r = np.asarray(c.A_left), np.asarray(c.A_right)
        p_l, p_r = (np.asarray(p) for p in c.wing_params(jnp.asarray(u_base)))
        symmetric = (vehicle.pairing == "mirror" and vehicle.thrusters is None
                     and all(np.array_equal(a_l[:, j], a_r[:, j]) for j in index)
                     and np.allclose(p_l, p_r, rtol=0.0, atol=1e-15))
        if symmetric:
            return OrbitProblem(index, LONGITUDINAL_RATES, LONGITUDINAL_CHART, n_z, scale)
        raise ValueError(
            f"free={free}: three free inputs need symmetric inputs at a left-right symmetric "
            "operating point (then only the longitudinal equations are solved); give 6 inputs"
        )
    raise ValueError(f"free must name 6 inputs (or 3 symmetric ones), got {len(free)}: {free}")


def _default_free(vehicle):
    from flapjax.analysis.trim import default_free

    return default_free(vehicle)


def periodic_orbit(
    vehicle, u0=None, *, free=None, attitude_wb=None, z0=None, wing_inertia: bool = True,
    aerodynamics: bool = True, gravity: bool = True, solver=None, steps: int | None = 256,
    rtol: float = 1e-11, atol: float = 1e-13, tol: float = 1e-10, max_iter: int = 20,
    max_steps: int = 20000, throw: bool = True,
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
    ``monodromy`` at the last iterate) instead of raising :class:`ShootingError`.
    """
    from flapjax.analysis.averaging import checked_controls

    dyn = FlightDynamics(vehicle, bool(wing_inertia), bool(aerodynamics), bool(gravity))
    u_base = jnp.asarray(checked_controls(vehicle, u0))
    free = _default_free(vehicle) if free is None else ((free,) if isinstance(free, str)
                                                       else tuple(free))
    problem = _orbit_problem(vehicle, free, u_base, dyn.n_z)
    att = vehicle.attitude_wb if attitude_wb is None else attitude_wb
    y_start = rb.rigid_state(quat_wb=rotmat_to_quat(np.asarray(att)))
    z_start = jnp.zeros(2 * dyn.n_z) if z0 is None else jnp.asarray(z0, float)
    y_start = jnp.concatenate([y_start, z_start])
    setup = flow_setup(solver or diffrax.Tsit5(), rtol, atol, steps, max_steps)
    y0, u, res, mono, ok, iters, history = _newton(problem, dyn, y_start, u_base, setup, tol,
                                                   max_iter)
    period = float(dyn.period(u))
    closed = ok and np.all(np.isfinite(res)) and np.linalg.norm(res) <= tol
    if not closed and throw:
        raise ShootingError(_orbit_failure(res, ok, iters, tol, free, max_steps, history))
    mu, lam = floquet(mono, period) if np.all(np.isfinite(mono)) else (None, None)
    return PeriodicOrbit(np.asarray(y0), np.asarray(u), period, res, iters, mono, mu, lam,
                         free, bool(wing_inertia))


def _orbit_failure(full, ok, iters, tol, free, max_steps, history):
    names = rb.CHART_NAMES + tuple(f"z{i}" for i in range(full.shape[0] - 12))
    if not ok:
        why = f"the one-period integration hit max_steps={max_steps} or failed"
    elif not np.all(np.isfinite(full)):
        why = "the flow map returned non-finite values"
    else:
        trail = ", ".join(f"{h:.1e}" for h in history[-4:])
        why = f"Newton did not converge in {iters} iterations (residual history … {trail})"
    finite = np.where(np.isfinite(full), np.abs(full), np.inf)
    worst = int(np.argmax(finite))
    return (f"periodic orbit did not close: {why}; ‖x(T) − x(0)‖ = {np.linalg.norm(full):.3e} "
            f"> tol {tol:.1e} (largest component {names[worst]} = {full[worst]:.3e}); "
            f"free inputs: {', '.join(free)}")


# --- comparison with the averaged model ---------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class AveragingComparison:
    """Averaged-model eigenvalues beside Floquet exponents (1/s), matched one to one.

    ``relative_*``: ``|λ_F − λ_avg| / |λ_avg|`` (absolute difference where
    ``|λ_avg| < zero_tol``, the neutral modes).
    """

    eigenvalues: np.ndarray
    exponents_rigid: np.ndarray
    exponents_inertia: np.ndarray
    relative_rigid: np.ndarray
    relative_inertia: np.ndarray
    orbit_rigid: PeriodicOrbit
    orbit_inertia: PeriodicOrbit
    zero_tol: float

    def table(self) -> str:
        from flapjax import text as rp

        rows = []
        for k in range(len(self.eigenvalues)):
            rows.append((
                _c(self.eigenvalues[k]), _c(self.exponents_rigid[k]),
                f"{self.relative_rigid[k]:.2e}", _c(self.exponents_inertia[k]),
                f"{self.relative_inertia[k]:.2e}",
            ))
        return rp.table(["averaged λ (1/s)", "Floquet, wings lumped", "rel. diff",
                         "Floquet, wing inertia", "rel. diff"], rows)

    def to_dict(self) -> dict:
        def cl(z):
            return [[float(x.real), float(x.imag)] for x in z]

        return {
            "eigenvalues_averaged": cl(self.eigenvalues),
            "exponents_wings_lumped": cl(self.exponents_rigid),
            "exponents_wing_inertia": cl(self.exponents_inertia),
            "relative_difference_wings_lumped": self.relative_rigid.tolist(),
            "relative_difference_wing_inertia": self.relative_inertia.tolist(),
            "closure_residual": [self.orbit_rigid.residual_norm, self.orbit_inertia.residual_norm],
            "units": "1/s, [real, imag]",
        }


def _c(z) -> str:
    return f"{z.real:+.4g} {'+' if z.imag >= 0 else '-'} {abs(z.imag):.4g}j"


def match(reference, values):
    """Reorder ``values`` to pair one to one with ``reference`` (least total distance)."""
    cost = np.abs(np.asarray(reference)[:, None] - np.asarray(values)[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    out = np.empty_like(np.asarray(values))
    out[rows] = np.asarray(values)[cols]
    return out


def _relative(ref, val, zero_tol):
    d = np.abs(val - ref)
    return np.where(np.abs(ref) > zero_tol, d / np.maximum(np.abs(ref), zero_tol), d)


def compare_averaging(vehicle, trim=None, *, zero_tol: float = 1e-6, **orbit_options):
    """Floquet exponents (wing inertia off and on) beside the averaged model's eigenvalues.

    ``trim``: a hover trim of ``vehicle`` (default :func:`~flapjax.analysis.trim.hover_trim`);
    its inputs start the shooting and its free inputs are adjusted.
    """
    from flapjax.analysis.linearize import linearize
    from flapjax.analysis.trim import hover_trim

    trim = hover_trim(vehicle) if trim is None else trim
    eig = np.linalg.eigvals(linearize(vehicle, trim).A)
    eig = eig[np.argsort(-eig.real, kind="stable")]
    free = orbit_options.pop("free", None) or tuple(
        n for n in trim.free if n not in ("pitch", "roll"))
    orbits = [
        periodic_orbit(vehicle, trim.u, free=free, attitude_wb=trim.attitude_wb,
                       wing_inertia=wi, **orbit_options)
        for wi in (False, True)
    ]
    lam = [match(eig, o.exponents) for o in orbits]
    return AveragingComparison(eig, lam[0], lam[1], _relative(eig, lam[0], zero_tol),
                               _relative(eig, lam[1], zero_tol), orbits[0], orbits[1],
                               zero_tol)


# --- wing states: tethered periodic steady state -------------------------------------------------


class SteadyState(eqx.Module):
    """Tethered periodic steady state of both wings' ODE states at ``t = 0``.

    ``z0`` (2, n_z): first and second wing (each in its own first-wing formula);
    ``residual`` (2, n_z): ``φ_T(z₀) − z₀``; ``period`` (s).
    """

    z0: jnp.ndarray
    residual: jnp.ndarray
    period: jnp.ndarray

    @property
    def flat(self):
        """Both wings' states in the order of the free-flight state vector."""
        return self.z0.reshape(-1)


STEADY_TOL = 1e-9  # on the closure residual of each wing's states (SI)


def periodic_steady_state(vehicle, u=None, *, tol: float = STEADY_TOL) -> SteadyState:
    """Periodic steady state of the wings' ODE states with the body held still.

    Newton shooting on one period per wing
    (``vehicle.kinematics.steady_state``), differentiable in ``u`` and in the
    vehicle's arrays by the implicit function theorem (optimistix's implicit
    adjoint), so ``jax.jacfwd`` of anything built on it — cycle averages,
    :func:`~flapjax.control_effectiveness`, :func:`~flapjax.hover_trim` — works
    unchanged.  A residual above ``tol`` or a non-finite state raises
    :class:`ShootingError` (an ``EquinoxRuntimeError`` with the same message
    under ``jit``) naming the residual.
    """
    from flapjax.analysis.averaging import checked_controls

    kin = vehicle.kinematics
    if wing_state_size(kin) == 0:
        raise ValueError(f"{vehicle.name}: kinematics {type(kin).__name__} has no wing states")
    u = checked_controls(vehicle, u)
    p1, p2 = vehicle.controls.wing_params(u)
    z1, r1 = kin.steady_state(p1)
    z2, r2 = kin.steady_state(p2)
    from flapjax.frames import PAIR_PHASE

    lag = PAIR_PHASE[vehicle.pairing]
    if lag:
        z2 = kin.states_at(jnp.asarray(lag), p2).reshape(-1)
    z, res = jnp.stack([z1, z2]), jnp.stack([r1, r2])
    bad = ~jnp.all(jnp.isfinite(z)) | (jnp.max(jnp.abs(res)) > tol)
    if not isinstance(bad, jax.core.Tracer):
        if bool(bad):
            raise ShootingError(
                f"{vehicle.name}: wing steady state did not close: max |z(T) − z(0)| = "
                f"{float(jnp.max(jnp.abs(res))):.3e} > tol {tol:.1e} (states "
                f"{getattr(kin, 'state_names', '')}, z0 = {np.asarray(z).tolist()})")
    else:
        z = eqx.error_if(z, bad, "wing steady state did not close (residual above tol or "
                                 "non-finite): periodic_steady_state")
    return SteadyState(z, res, kin.period(p1))
