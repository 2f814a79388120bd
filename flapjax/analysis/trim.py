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

The solver works on scaled variables (:mod:`flapjax.analysis.scales`): each
input divided by its typical magnitude, attitude angles by 25°, forces divided
by the weight and moments by weight × wing length.  A
square system (as many free variables as equations) is solved by Newton's
method; any other by Levenberg–Marquardt (optimistix, Jacobians by forward
mode), which for an under-determined system stays near the starting point.
For a mirror-paired vehicle with symmetric free inputs at a symmetric
operating point, the lateral equations (Fy, Mx, Mz) hold identically by
symmetry and only Fx, Fz, My are solved; a vehicle may name its own
``info.trim_equations``.  Whatever was solved, convergence is judged on all six
components of the residual and on the free inputs staying inside their
physical limits — a least-squares solver also "succeeds" at a non-zero
minimum of an unsolvable system.

``throw=True`` raises :class:`TrimError` naming the status, the largest residual
component and the inputs at or beyond their range bounds; ``throw=False``
returns :class:`TrimResult` with its ``status`` (a :class:`flapjax.status.Status`;
``converged`` is its success), traceable, so ``jax.vmap`` trims a batch.
The solve uses optimistix's implicit adjoint, so derivatives of the trim
with respect to any vehicle parameter (``jax.jacfwd`` over ``mass``, …) come
from the implicit function theorem, not from differentiating the iterations.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.analysis import dispatch
from flapjax.analysis.averaging import DEFAULT_SAMPLES, checked_controls, resolved_method
from flapjax.analysis.effectiveness import WRENCH_NAMES
from flapjax.analysis.scales import ATTITUDE_SCALE, input_scale, wrench_scale
from flapjax.analysis.trim_result import (  # noqa: F401  (re-exported)
    ATTITUDE_NAMES,
    TrimResult,
    check,
    failure_message,
    within_ranges,
)
from flapjax.analysis.trim_solve import (  # noqa: F401  (re-exported)
    TrimProblem,
    _bounds_flags,
    _initial,
    _scaled_fn,
    gravity_wrench,
    solve,
    trim_residual,
    trim_status,
    trimmed_attitude,
    unpack,
)
from flapjax.frames import rotmat_to_euler_zyx
from flapjax.status import TrimError  # noqa: F401  (re-exported)

TRIM_SAMPLES = DEFAULT_SAMPLES  # = averaged_wrench default, so re-evaluation reproduces the balance
DEFAULT_TOL = 1e-10  # on the scaled residual (force / weight, moment / (weight × R))
LONGITUDINAL = ("Fx", "Fz", "My")
residual_scale = wrench_scale  # (6,) weight (N) and weight × wing length (N·m)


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
    if not vehicle.mirrored or "roll" in attitude:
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
                 method="auto", tol=DEFAULT_TOL, max_steps=64, scale=None) -> TrimProblem:
    """Validate the options of :func:`hover_trim` into a :class:`TrimProblem`.

    ``scale``: the free variables' scales (default: the inputs' typical magnitudes,
    :func:`flapjax.analysis.scales.input_scale`, which need a concrete vehicle).
    """
    free, index, attitude = _parse_free(vehicle, free)
    u_base = vehicle.controls.nominal if u_base is None else u_base
    if not (tol > 0 and np.isfinite(tol)):
        raise ValueError(f"tol must be positive, got {tol!r}")
    if int(max_steps) < 1:
        raise ValueError(f"max_steps must be ≥ 1, got {max_steps!r}")
    if scale is None:
        scale = tuple(float(s) for s in input_scale(vehicle, index)) + (ATTITUDE_SCALE,) * len(attitude)
    scale = tuple(float(s) for s in scale)
    if len(scale) != len(free):
        raise ValueError(f"scale has {len(scale)} values for {len(free)} free variables {free}")
    return TrimProblem(
        free=free, input_index=index, attitude=attitude,
        equations=_parse_equations(vehicle, equations, free, index, attitude, u_base),
        scale=scale, n_samples=int(n_samples), method=resolved_method(vehicle, method),
        tol=float(tol),
        max_steps=int(max_steps),
    )



# --- public ------------------------------------------------------------------------------------


def hover_trim(
    vehicle, free=None, u0=None, *, throw: bool = True, mass=None, equations=None,
    n_samples: int = TRIM_SAMPLES, method: str = "auto", tol: float = DEFAULT_TOL,
    max_steps: int = 64, bounds: str = "limits",
) -> TrimResult:
    """Hover trim: free inputs (and attitude angles) balancing weight with zero moments.

    ``free``: names of control inputs and/or ``"pitch"``, ``"roll"`` (default:
    ``vehicle.info.trim_inputs``); other inputs stay at ``u0`` (default nominal),
    which is also the starting point.  ``mass`` (kg) replaces the vehicle's
    mass (may be traced, e.g. under ``vmap`` or ``jacfwd``).  ``equations``:
    wrench components to solve (default: see module docstring); convergence is
    judged on all six against ``tol`` on the scaled residual (force / weight,
    moment / (weight × wing length)).  ``bounds="ranges"`` also rejects trims
    outside the inputs' published ranges (default: only the physical limits).
    With ``throw=True`` a failed trim raises :class:`TrimError`; with
    ``throw=False`` the result carries ``status`` and ``converged`` (use this under ``vmap``).
    """
    if bounds not in ("limits", "ranges"):
        raise ValueError(f"bounds must be 'limits' or 'ranges', got {bounds!r}")
    if mass is not None:
        vehicle = vehicle.replace(mass=jnp.asarray(mass, dtype=float))
    u_base = checked_controls(vehicle, u0)
    if throw and not _is_concrete((vehicle, u_base)):
        raise ValueError(
            "hover_trim(throw=True) needs concrete values; under jax.vmap/jit pass "
            "throw=False and check .status (or .converged)"
        )
    problem = make_problem(
        vehicle, free, u_base, equations=equations, n_samples=n_samples, method=method,
        tol=tol, max_steps=max_steps,
    )
    result = dispatch.call(_solve, vehicle, jnp.asarray(u_base), _initial(problem, u_base),
                           static=(problem,))
    if bounds == "ranges":
        result = within_ranges(result)
    return check(result, vehicle) if throw else result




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
    ``.status`` / ``.converged`` (shape ``(n,)``).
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
    result = dispatch.call(_batch, vehicle, jnp.asarray(u_base), masses,
                           static=(problem, int(chunk)))
    return within_ranges(result) if bounds == "ranges" else result


def _solve(vehicle, u_base, x0, problem):
    return solve(problem, vehicle, u_base, x0)


def _batch(vehicle, u_base, masses, problem, chunk):
    x0 = _initial(problem, u_base)
    one = lambda m: solve(problem, vehicle.replace(mass=m), u_base, x0)
    return jax.lax.map(one, masses, batch_size=min(chunk, masses.shape[0]))
