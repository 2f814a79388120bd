"""The traceable hover-trim solve: residual, scaling, Newton / Levenberg–Marquardt, status.

:func:`solve` never raises and never validates (that is
:func:`flapjax.analysis.trim.hover_trim`'s job); it runs under ``jit``,
``vmap`` and ``lax.map``, and its derivatives come from optimistix's implicit
adjoint.  Scales (:mod:`flapjax.analysis.scales`): inputs by their typical
magnitude, attitude angles by 25°, forces by the weight and moments by
weight × wing length.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from flapjax import status as st
from flapjax.analysis.averaging import averaged_wrench
from flapjax.analysis.effectiveness import WRENCH_NAMES
from flapjax.analysis.implicit import ImplicitAdjoint
from flapjax.analysis.periodic_map import JacobianNewton
from flapjax.analysis.scales import wrench_scale
from flapjax.analysis.trim_result import TrimResult
from flapjax.frames import euler_zyx_to_rotmat, rotmat_to_euler_zyx
from flapjax.status import Status


@dataclasses.dataclass(frozen=True)
class TrimProblem:
    """Static description of a trim problem (hashable: part of the compiled solve)."""

    free: tuple[str, ...]
    input_index: tuple[int, ...]  # control indices of the free inputs
    attitude: tuple[str, ...]  # free attitude angles, a subset of ATTITUDE_NAMES
    equations: tuple[int, ...]  # wrench components solved
    scale: tuple[float, ...]  # per free variable
    n_samples: int
    method: str
    tol: float
    max_steps: int

    @property
    def square(self) -> bool:
        return len(self.free) == len(self.equations)

    @property
    def solver_name(self) -> str:
        return "Newton" if self.square else "Levenberg-Marquardt"



def trimmed_attitude(vehicle, pitch, roll):
    """``R_wb`` with the ZYX pitch and roll of the hover attitude perturbed (rad)."""
    yaw0, pitch0, roll0 = rotmat_to_euler_zyx(vehicle.attitude_wb)
    return euler_zyx_to_rotmat(yaw0, pitch0 + pitch, roll0 + roll)


def gravity_wrench(vehicle, attitude_wb):
    """Weight as a wrench in B about the CoM, ``(m R_wbᵀ (0, 0, −g), 0)``."""
    g_w = jnp.stack([0.0 * vehicle.mass, 0.0 * vehicle.mass, -vehicle.gravity + 0.0 * vehicle.mass])
    return jnp.concatenate([vehicle.mass * (attitude_wb.T @ g_w), jnp.zeros(3)])


def unpack(problem: TrimProblem, vehicle, u_base, x):
    """Free variables ``x`` → ``(u, (pitch, roll))``."""
    k = len(problem.input_index)
    u = u_base.at[jnp.asarray(problem.input_index, dtype=int)].set(x[:k]) if k else u_base
    angles = {n: x[k + i] for i, n in enumerate(problem.attitude)}
    zero = 0.0 * jnp.sum(x)
    return u, jnp.stack([angles.get("pitch", zero), angles.get("roll", zero)])


def trim_residual(problem: TrimProblem, vehicle, u_base, x):
    """Full (6,) residual (N, N·m) at free variables ``x``."""
    u, att = unpack(problem, vehicle, u_base, x)
    r_wb = trimmed_attitude(vehicle, att[0], att[1])
    aero = averaged_wrench(vehicle, u, problem.n_samples, method=problem.method)
    return aero + gravity_wrench(vehicle, r_wb)


def _scaled_fn(problem: TrimProblem):
    scale = np.asarray(problem.scale)
    rows = np.asarray(problem.equations)

    def fn(z, args):  # (the solved rows, scaled; the full residual as aux)
        vehicle, u_base = args
        r = trim_residual(problem, vehicle, u_base, z * scale)
        return (r / wrench_scale(vehicle))[rows], r

    return fn


def _initial(problem, u_base):
    k = len(problem.input_index)
    x_in = u_base[jnp.asarray(problem.input_index, dtype=int)] if k else jnp.zeros(0)
    return jnp.concatenate([x_in, jnp.zeros(len(problem.attitude))])


def _bounds_flags(problem, vehicle, x):
    k = len(problem.input_index)
    idx = np.asarray(problem.input_index, dtype=int)
    rng, lim = vehicle.controls.ranges[idx], vehicle.controls.limits[idx]
    xi = x[:k]
    out_range = (xi <= rng[:, 0]) | (xi >= rng[:, 1])
    out_lim = ~((xi > lim[:, 0]) & (xi < lim[:, 1]))
    xa = x[k:]
    att_lim = ~(jnp.abs(xa) < 0.5 * jnp.pi)
    no = jnp.zeros(len(problem.attitude), dtype=bool)
    return jnp.concatenate([out_range, no]), jnp.concatenate([out_lim, att_lim])


def trim_status(problem: TrimProblem, solver_status, x, scaled, out_lim) -> Status:
    """Judge a trim on all six scaled residuals and the limits, whatever the solver said.

    Non-finite first, then a residual above ``tol`` (the solver's own failure
    if it reported one, else ``residual_too_large``), then ``outside_limits``.
    """
    finite = jnp.all(jnp.isfinite(x)) & jnp.all(jnp.isfinite(scaled))
    large = ~(jnp.all(jnp.abs(scaled) <= problem.tol))
    why = Status.where(st.ok(solver_status), Status.residual_too_large, solver_status)
    return st.first(Status.successful, (~finite, Status.nonfinite), (large, why),
                    (jnp.any(out_lim), Status.outside_limits))


def solve(problem: TrimProblem, vehicle, u_base, x0) -> TrimResult:
    """Traceable trim solve (no validation, never raises)."""
    scale = jnp.asarray(problem.scale)
    fn = _scaled_fn(problem)
    args = (vehicle, u_base)
    z0 = x0 / scale
    # A square problem is Newton's, which returns the iterate it evaluated last with the
    # full residual there (its aux): no further average to compile.  That residual is a
    # diagnostic (zero along the solved rows), not differentiated.  (With no step
    # allowed nothing is evaluated, and the residual is computed after.)
    evaluated = problem.square and problem.max_steps > 0
    solver = (JacobianNewton(rtol=problem.tol, atol=problem.tol, evaluated=evaluated)
              if problem.square else optx.LevenbergMarquardt(rtol=1e-13, atol=1e-30))
    sol = (optx.root_find if problem.square else optx.least_squares)(
        fn, solver, z0, args, has_aux=True, max_steps=problem.max_steps,
        adjoint=ImplicitAdjoint(), throw=False,
    )
    x = sol.value * scale
    u, att = unpack(problem, vehicle, u_base, x)
    residual = (jax.lax.stop_gradient(sol.aux) if evaluated else
                trim_residual(problem, vehicle, u_base, x))
    scaled = residual / wrench_scale(vehicle)
    out_range, out_lim = _bounds_flags(problem, vehicle, x)
    solver_status = st.from_solver(sol.result)
    status = trim_status(problem, solver_status, x, scaled, out_lim)
    return TrimResult(
        u=u, x=x, attitude=att, attitude_wb=trimmed_attitude(vehicle, att[0], att[1]),
        residual=residual, scaled_residual=scaled,
        iterations=jnp.asarray(sol.stats["num_steps"]), status=status,
        solver_status=solver_status,
        outside_range=out_range, outside_limits=out_lim, free=problem.free,
        equations=tuple(WRENCH_NAMES[i] for i in problem.equations),
        solver=problem.solver_name, vehicle_name=vehicle.name, tol=problem.tol,
        n_samples=problem.n_samples, method=problem.method,
    )

