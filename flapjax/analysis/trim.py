"""Hover trim: controls (and optionally body attitude) that balance weight with zero moments.

The trim residual is the cycle-averaged wrench plus gravity, in the body frame B
about the CoM (N and N·m)::

    r(x) = ⟨W_aero⟩(u) + (m g_b, 0),      g_b = R_wbᵀ (0, 0, −g),

where ``x`` collects the *free* variables: named control inputs (SI) and,
optionally, the body attitude angles ``"pitch"`` and ``"roll"`` (rad), as
perturbations of the ZYX Euler angles of the vehicle's hover attitude
``attitude_wb`` (positive pitch is nose-down, :mod:`flapjax.frames`).
The stroke plane is fixed to the body, so tilting the body tilts the
aerodynamic force with it and only gravity changes in B.

The solver works on scaled variables: each input divided by its typical
magnitude (:meth:`~flapjax.controls.ControlSpace.scale`), attitude angles by
25°, forces divided by the weight and moments by weight × wing length.  A
square system (as many free variables as equations) is solved by Newton's
method; any other by Levenberg–Marquardt (optimistix, Jacobians by forward
mode), which for an under-determined system stays near the starting point.
For a mirror-paired vehicle with symmetric free inputs at a symmetric
operating point, the lateral equations (Fy, Mx, Mz) hold identically by
symmetry and only Fx, Fz, My are solved; a vehicle may name its own
(``vehicle.info.trim_equations``).  Whatever was solved, convergence is judged on all six
components of the residual and on the free inputs staying inside their
physical limits — a least-squares solver also "succeeds" at a non-zero
minimum of an unsolvable system.

``throw=True`` raises :class:`TrimError` naming the largest residual component
and the inputs at or beyond their range bounds; ``throw=False`` returns the
status in :class:`TrimResult` (traceable, so ``jax.vmap`` trims a batch).
The solve uses optimistix's implicit adjoint, so derivatives of the trim
with respect to any vehicle parameter (``jax.jacfwd`` over ``mass``, …) come
from the implicit function theorem, not from differentiating the iterations.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from flapjax.analysis import dispatch
from flapjax.analysis.averaging import DEFAULT_SAMPLES, averaged_wrench_traced, checked_controls
from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS
from flapjax.controls import display_unit
from flapjax.frames import euler_zyx_to_rotmat, rotmat_to_euler_zyx

ATTITUDE_NAMES = ("pitch", "roll")
ATTITUDE_SCALE = 25.0 * np.pi / 180.0  # rad
TRIM_SAMPLES = DEFAULT_SAMPLES  # = averaged_wrench default, so re-evaluation reproduces the balance
DEFAULT_TOL = 1e-10  # on the scaled residual (force / weight, moment / (weight × R))
LONGITUDINAL = ("Fx", "Fz", "My")


class TrimError(RuntimeError):
    """No hover trim was found; ``.result`` holds the :class:`TrimResult`."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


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


class TrimResult(eqx.Module):
    """A hover trim.  Arrays gain a leading axis when trims are vmapped.

    ``u``: full control vector (SI); ``x``: free variables in the order of
    ``free`` (SI inputs, rad angles); ``attitude``: (pitch, roll) perturbations
    of the hover attitude (rad, zero unless free); ``attitude_wb``: trimmed
    ``R_wb``; ``residual``: (6,) in N and N·m, B about the CoM; ``iterations``;
    ``converged``; ``outside_range`` / ``outside_limits`` per free variable.
    """

    u: jnp.ndarray
    x: jnp.ndarray
    attitude: jnp.ndarray
    attitude_wb: jnp.ndarray
    residual: jnp.ndarray
    scaled_residual: jnp.ndarray
    iterations: jnp.ndarray
    converged: jnp.ndarray
    solver_success: jnp.ndarray
    outside_range: jnp.ndarray
    outside_limits: jnp.ndarray
    free: tuple[str, ...] = eqx.field(static=True)
    equations: tuple[str, ...] = eqx.field(static=True)
    solver: str = eqx.field(static=True)
    vehicle_name: str = eqx.field(static=True)
    tol: float = eqx.field(static=True)  # on the scaled residual
    n_samples: int = eqx.field(static=True)  # quadrature samples per wingbeat
    method: str = eqx.field(static=True)

    def value(self, name: str):
        """Trimmed value of one free variable (SI / rad)."""
        return self.x[..., self.free.index(name)]

    def to_dict(self) -> dict:
        """SI document of a single (not batched) trim."""
        return {
            "vehicle": self.vehicle_name,
            "converged": bool(self.converged),
            "solver": self.solver,
            "iterations": int(self.iterations),
            "free": list(self.free),
            "free_values": [float(v) for v in np.asarray(self.x)],
            "equations_solved": list(self.equations),
            "u": np.asarray(self.u).tolist(),
            "attitude_pitch_roll_rad": np.asarray(self.attitude).tolist(),
            "attitude_wb": np.asarray(self.attitude_wb).tolist(),
            "residual": np.asarray(self.residual).tolist(),
            "residual_names": list(WRENCH_NAMES),
            "residual_units": list(WRENCH_UNITS),
            "outside_range": [n for n, b in zip(self.free, np.asarray(self.outside_range),
                                                strict=True) if b],
            "outside_limits": [n for n, b in zip(self.free, np.asarray(self.outside_limits),
                                                 strict=True) if b],
        }


# --- problem set-up (trace time, concrete) -----------------------------------------------------


def default_free(vehicle) -> tuple[str, ...]:
    """The vehicle's default trim inputs, ``vehicle.info.trim_inputs``."""
    free = vehicle.info.trim_inputs
    if free is None:
        raise ValueError(
            f"vehicle {vehicle.name!r} declares no default trim inputs (info.trim_inputs); "
            f"pass free=(...) from: {', '.join(vehicle.controls.names + ATTITUDE_NAMES)}"
        )
    return tuple(free)


def _parse_free(vehicle, free):
    free = default_free(vehicle) if free is None else ((free,) if isinstance(free, str) else tuple(free))
    if not free:
        raise ValueError("free must name at least one input or attitude angle")
    if len(set(free)) != len(free):
        raise ValueError(f"free names a variable twice: {free}")
    inputs = tuple(n for n in free if n not in ATTITUDE_NAMES)
    attitude = tuple(n for n in ATTITUDE_NAMES if n in free)
    index = tuple(vehicle.controls.index(n) for n in inputs)
    # inputs first, then attitude angles in ATTITUDE_NAMES order
    return inputs + attitude, index, attitude


def _is_concrete(x) -> bool:
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree.leaves(x))


def _lateral_symmetric(vehicle, index, attitude, u_base) -> bool:
    """Do Fy, Mx, Mz vanish identically for these free variables?"""
    if vehicle.pairing != "mirror" or vehicle.thrusters is not None or "roll" in attitude:
        return False
    if not _is_concrete((vehicle.controls, vehicle.attitude_wb, u_base)):
        return False
    c = vehicle.controls
    a_l, a_r = np.asarray(c.A_left), np.asarray(c.A_right)
    if any(not np.array_equal(a_l[:, j], a_r[:, j]) for j in index):
        return False
    p_l, p_r = (np.asarray(p) for p in c.wing_params(jnp.asarray(u_base)))
    if not np.allclose(p_l, p_r, rtol=0.0, atol=1e-15):
        return False
    _, _, roll0 = np.asarray(rotmat_to_euler_zyx(vehicle.attitude_wb))
    return abs(roll0) < 1e-15


def _parse_equations(vehicle, equations, free, index, attitude, u_base):
    if equations is None:
        equations = vehicle.info.trim_equations
    if equations is None:
        if len(free) <= 3 and _lateral_symmetric(vehicle, index, attitude, u_base):
            equations = LONGITUDINAL
        else:
            equations = WRENCH_NAMES
    out = []
    for e in equations:
        if e not in WRENCH_NAMES:
            raise ValueError(f"unknown trim equation {e!r}; valid: {', '.join(WRENCH_NAMES)}")
        out.append(WRENCH_NAMES.index(e))
    if len(set(out)) != len(out):
        raise ValueError(f"equations names a component twice: {tuple(equations)}")
    return tuple(out)


def make_problem(vehicle, free=None, u_base=None, *, equations=None, n_samples=TRIM_SAMPLES,
                 method="auto", tol=DEFAULT_TOL, max_steps=64) -> TrimProblem:
    """Validate the options of :func:`hover_trim` into a :class:`TrimProblem`."""
    free, index, attitude = _parse_free(vehicle, free)
    u_base = vehicle.controls.nominal if u_base is None else u_base
    if not (tol > 0 and np.isfinite(tol)):
        raise ValueError(f"tol must be positive, got {tol!r}")
    if int(max_steps) < 1:
        raise ValueError(f"max_steps must be ≥ 1, got {max_steps!r}")
    s = vehicle.controls.scale()
    scale = tuple(float(s[j]) for j in index) + (ATTITUDE_SCALE,) * len(attitude)
    return TrimProblem(
        free=free, input_index=index, attitude=attitude,
        equations=_parse_equations(vehicle, equations, free, index, attitude, u_base),
        scale=scale, n_samples=int(n_samples), method=method, tol=float(tol),
        max_steps=int(max_steps),
    )


# --- traceable pieces --------------------------------------------------------------------------


def trimmed_attitude(vehicle, pitch, roll):
    """``R_wb`` with the ZYX pitch and roll of the hover attitude perturbed (rad)."""
    yaw0, pitch0, roll0 = rotmat_to_euler_zyx(vehicle.attitude_wb)
    return euler_zyx_to_rotmat(yaw0, pitch0 + pitch, roll0 + roll)


def gravity_wrench(vehicle, attitude_wb):
    """Weight as a wrench in B about the CoM, ``(m R_wbᵀ (0, 0, −g), 0)``."""
    g_w = jnp.stack([0.0 * vehicle.mass, 0.0 * vehicle.mass, -vehicle.gravity + 0.0 * vehicle.mass])
    return jnp.concatenate([vehicle.mass * (attitude_wb.T @ g_w), jnp.zeros(3)])


def residual_scale(vehicle):
    """(6,) scale of the residual: weight (N) and weight × wing length (N·m)."""
    w = vehicle.mass * vehicle.gravity
    length = vehicle.wing.tip_radius
    return jnp.stack([w, w, w, w * length, w * length, w * length])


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
    aero = averaged_wrench_traced(vehicle, u, n_samples=problem.n_samples, method=problem.method)
    return aero + gravity_wrench(vehicle, r_wb)


def _scaled_fn(problem: TrimProblem):
    scale = np.asarray(problem.scale)
    rows = np.asarray(problem.equations)

    def fn(z, args):
        vehicle, u_base = args
        r = trim_residual(problem, vehicle, u_base, z * scale)
        return (r / residual_scale(vehicle))[rows]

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


def solve(problem: TrimProblem, vehicle, u_base, x0) -> TrimResult:
    """Traceable trim solve (no validation, never raises)."""
    scale = jnp.asarray(problem.scale)
    fn = _scaled_fn(problem)
    args = (vehicle, u_base)
    z0 = x0 / scale
    if problem.square:
        sol = optx.root_find(
            fn, optx.Newton(rtol=problem.tol, atol=problem.tol), z0, args,
            max_steps=problem.max_steps, adjoint=optx.ImplicitAdjoint(), throw=False,
        )
    else:
        sol = optx.least_squares(
            fn, optx.LevenbergMarquardt(rtol=1e-13, atol=1e-30), z0, args,
            max_steps=problem.max_steps, adjoint=optx.ImplicitAdjoint(), throw=False,
        )
    x = sol.value * scale
    u, att = unpack(problem, vehicle, u_base, x)
    residual = trim_residual(problem, vehicle, u_base, x)
    scaled = residual / residual_scale(vehicle)
    out_range, out_lim = _bounds_flags(problem, vehicle, x)
    small = jnp.all(jnp.abs(scaled) <= problem.tol) & jnp.all(jnp.isfinite(x))
    ok = small & ~jnp.any(out_lim)
    return TrimResult(
        u=u, x=x, attitude=att, attitude_wb=trimmed_attitude(vehicle, att[0], att[1]),
        residual=residual, scaled_residual=scaled,
        iterations=jnp.asarray(sol.stats["num_steps"]), converged=ok,
        solver_success=sol.result == optx.RESULTS.successful,
        outside_range=out_range, outside_limits=out_lim, free=problem.free,
        equations=tuple(WRENCH_NAMES[i] for i in problem.equations),
        solver=problem.solver_name, vehicle_name=vehicle.name, tol=problem.tol,
        n_samples=problem.n_samples, method=problem.method,
    )


_solve_jit = eqx.filter_jit(solve)


# --- public ------------------------------------------------------------------------------------


def hover_trim(
    vehicle, free=None, u0=None, *, throw: bool = True, mass=None, equations=None,
    n_samples: int = TRIM_SAMPLES, method: str = "auto", tol: float = DEFAULT_TOL,
    max_steps: int = 64, bounds: str = "limits",
) -> TrimResult:
    """Hover trim: free inputs (and attitude angles) balancing weight with zero moments.

    ``free``: names of control inputs and/or ``"pitch"``, ``"roll"`` (default:
    the vehicle's ``info.trim_inputs``); other inputs stay at ``u0`` (default nominal),
    which is also the starting point.  ``mass`` (kg) replaces the vehicle's
    mass (may be traced, e.g. under ``vmap`` or ``jacfwd``).  ``equations``:
    wrench components to solve (default: see module docstring); convergence is
    judged on all six against ``tol`` on the scaled residual (force / weight,
    moment / (weight × wing length)).  ``bounds="ranges"`` also rejects trims
    outside the inputs' published ranges (default: only the physical limits).
    With ``throw=True`` a failed trim raises :class:`TrimError`; with
    ``throw=False`` the result carries ``converged`` (use this under ``vmap``).
    """
    if bounds not in ("limits", "ranges"):
        raise ValueError(f"bounds must be 'limits' or 'ranges', got {bounds!r}")
    if mass is not None:
        vehicle = vehicle.replace(mass=jnp.asarray(mass, dtype=float))
    u_base = checked_controls(vehicle, u0)
    if throw and not _is_concrete((vehicle, u_base)):
        raise ValueError(
            "hover_trim(throw=True) needs concrete values; under jax.vmap/jit pass "
            "throw=False and check .converged"
        )
    problem = make_problem(
        vehicle, free, u_base, equations=equations, n_samples=n_samples, method=method,
        tol=tol, max_steps=max_steps,
    )
    result = _solve_jit(problem, vehicle, u_base, _initial(problem, u_base))
    if bounds == "ranges":
        result = within_ranges(result)
    return check(result, vehicle) if throw else result


def within_ranges(result: TrimResult) -> TrimResult:
    """The result with ``converged`` also requiring the free inputs inside their ranges."""
    ok = result.converged & ~jnp.any(result.outside_range, axis=-1)
    return eqx.tree_at(lambda r: r.converged, result, ok)


def _fmt_value(vehicle, name, value):
    if name in ATTITUDE_NAMES:
        return f"{np.degrees(value):.4g} deg"
    unit, k = display_unit(vehicle.controls.units[vehicle.controls.index(name)])
    return f"{value * k:.4g} {unit}"


def _fmt_range(vehicle, name, which):
    j = vehicle.controls.index(name)
    unit, k = display_unit(vehicle.controls.units[j])
    lo, hi = np.asarray(getattr(vehicle.controls, which))[j] * k
    return f"{lo:.4g} to {hi:.4g} {unit}"


def failure_message(result: TrimResult, vehicle) -> str:
    """A one-paragraph account of why a (concrete, single) trim failed."""
    scaled = np.asarray(result.scaled_residual)
    res = np.asarray(result.residual)
    i = int(np.argmax(np.abs(scaled)))
    unit = WRENCH_UNITS[i]
    parts = [
        f"hover trim of {vehicle.name} failed ({result.solver}, {int(result.iterations)} "
        f"iterations, free: {', '.join(result.free)}): largest residual {WRENCH_NAMES[i]} = "
        f"{res[i]:.4g} {unit} ({abs(scaled[i]):.2g} of weight{'' if i < 3 else ' x wing length'}, "
        f"tolerance {result.tol:.0e})"
    ]
    x = np.asarray(result.x)
    over_lim = [n for n, b in zip(result.free, np.asarray(result.outside_limits), strict=True) if b]
    over_rng = [n for n, b in zip(result.free, np.asarray(result.outside_range), strict=True) if b]
    if over_lim:
        parts.append("beyond physical limits: " + "; ".join(
            f"{n} = {_fmt_value(vehicle, n, x[result.free.index(n)])}"
            + (f" (limits {_fmt_range(vehicle, n, 'limits')})" if n not in ATTITUDE_NAMES
               else " (|angle| < 90 deg)")
            for n in over_lim))
    if over_rng:
        parts.append("at or beyond range bounds: " + "; ".join(
            f"{n} = {_fmt_value(vehicle, n, x[result.free.index(n)])} "
            f"(range {_fmt_range(vehicle, n, 'ranges')})" for n in over_rng))
    if not over_lim and not over_rng:
        parts.append("no free input reached its range bounds")
    parts.append("free more inputs (or the attitude), lighten the vehicle, or start from another u0")
    return "; ".join(parts)


def check(result: TrimResult, vehicle) -> TrimResult:
    """Raise :class:`TrimError` unless a concrete, single trim converged."""
    if np.ndim(result.converged) != 0:
        raise ValueError("check() takes a single trim; index the batch first")
    if not bool(result.converged):
        raise TrimError(failure_message(result, vehicle), result)
    return result


def trim_batch(vehicle, masses=None, *, free=None, u0=None, chunk: int | None = None,
               bounds="limits", **options) -> TrimResult:
    """Trims of ``vehicle`` for each of ``masses`` (kg) in one jitted solve, ``throw=False``.

    The batch runs as ``jax.lax.map`` over chunks of ``chunk`` members, each
    chunk vmapped (a vmapped Newton loop runs until its slowest member is
    done, and one huge vmap keeps every member's intermediates alive).
    Default ``chunk``: :func:`flapjax.analysis.dispatch.default_chunk` (1 on
    CPU, measured fastest there: 6 ms per trim against 10 ms in chunks of 64).  The
    same results as ``jax.vmap`` of :func:`hover_trim`.  Options as for
    :func:`hover_trim`; never raises for a failed member: check
    ``.converged`` (shape ``(n,)``).
    """
    masses = jnp.asarray(vehicle.mass if masses is None else masses, dtype=float)
    if masses.ndim != 1:
        raise ValueError(f"masses must be a 1-D array (kg), got shape {masses.shape}")
    if chunk is None:
        chunk = dispatch.default_chunk()
    if int(chunk) < 1:
        raise ValueError(f"chunk must be ≥ 1, got {chunk!r}")
    u_base = checked_controls(vehicle, u0)
    problem = make_problem(vehicle, free, u_base, **options)
    result = _batch_jit(problem, vehicle, u_base, masses, int(chunk))
    return within_ranges(result) if bounds == "ranges" else result


@eqx.filter_jit
def _batch_jit(problem, vehicle, u_base, masses, chunk):
    x0 = _initial(problem, u_base)
    one = lambda m: solve(problem, vehicle.replace(mass=m), u_base, x0)
    return jax.lax.map(one, masses, batch_size=min(chunk, masses.shape[0]))
