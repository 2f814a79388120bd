"""Cycle averages ``⟨g⟩ = (1/T) ∫₀ᵀ g(t) dt`` over one wingbeat.

A quadrature rule is a pair of NumPy arrays ``(phase, weight)`` on ``[0, 1)``
with weights summing to 1, built once at trace time (constant tables stay out
of the traced function).  Two rules:

``"trapezoid"``
    uniform phases ``k/n``; spectrally accurate for smooth periodic integrands.
``"gauss"``
    Gauss–Legendre on each interval between the stroke reversals of the
    kinematics family.  Quasi-steady forces go as ``|U| U`` and ``|U|``, which
    are not smooth where the stroke reverses (``U = 0``); splitting there makes
    every piece analytic, so the error again falls spectrally.

``method="auto"`` picks ``"gauss"`` where the family declares its reversal
phases, ``"trapezoid"`` otherwise.
"""

from __future__ import annotations

import contextlib
import functools

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.aero.wrench import paired_state, stroke_wrench, to_body
from flapjax.controls import check_controls
from flapjax.frames import PAIR_PHASE, pair_wrench

DEFAULT_SAMPLES = 128


@functools.lru_cache(maxsize=64)
def quadrature(n: int, method: str = "trapezoid", breaks: tuple[float, ...] | None = None):
    """``(phase, weight)`` arrays of an ``n``-point rule on one period."""
    if n < 2:
        raise ValueError(f"n_samples must be ≥ 2, got {n}")
    if method == "trapezoid" or (method == "gauss" and not breaks):
        return np.arange(n) / n, np.full(n, 1.0 / n)
    if method != "gauss":
        raise ValueError(f"unknown averaging method {method!r}; use 'trapezoid' or 'gauss'")
    edges = np.sort(np.mod(np.asarray(breaks, dtype=float), 1.0))
    edges = np.concatenate([edges, [edges[0] + 1.0]])
    pieces = len(edges) - 1
    if n % pieces:
        raise ValueError(f"n_samples={n} must be a multiple of {pieces} for method 'gauss'")
    x, w = np.polynomial.legendre.leggauss(n // pieces)
    phase, weight = [], []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        phase.append(a + 0.5 * (b - a) * (x + 1.0))
        weight.append(0.5 * (b - a) * w)
    return np.mod(np.concatenate(phase), 1.0), np.concatenate(weight)


def rule_for(vehicle, n: int, method: str = "auto"):
    if method == "auto":
        method = "gauss" if vehicle.kinematics.reversal_phases else "trapezoid"
    return quadrature(int(n), method, vehicle.kinematics.reversal_phases)


def cycle_average(g, period, n: int = DEFAULT_SAMPLES, method: str = "trapezoid", breaks=None):
    """Average of ``g(t)`` (any pytree of arrays) over ``[0, period)``."""
    phase, weight = quadrature(int(n), method, breaks)
    values = jax.vmap(g)(period * jnp.asarray(phase))
    w = jnp.asarray(weight)
    return jax.tree.map(lambda v: jnp.tensordot(w, v, axes=1), values)


def period_of(vehicle, u):
    """Wingbeat period (s) at controls ``u`` (both wings share the frequency)."""
    p_left, _ = vehicle.controls.wing_params(u)
    return vehicle.kinematics.period(p_left)


def wing_motions(vehicle, params, phase):
    """:class:`WingMotion` of one wing on a concrete phase grid (trailing sample axis).

    Functions of the phase alone are folded into constant tables when the
    kinematics family allows it (``tabulate_phase``).
    """
    kin = vehicle.kinematics
    tables = jax.ensure_compile_time_eval() if kin.tabulate_phase else contextlib.nullcontext()
    with tables:
        motion = kin.motion(np.asarray(phase), params)
    return jax.lax.optimization_barrier(motion)


def averaged_wrench_traced(vehicle, u, v_b=None, w_b=None, *, n_samples, method="auto"):
    """Traceable cycle-averaged wrench (6,) of wings and thrusters — the analyses' building block."""
    phase, weight = rule_for(vehicle, n_samples, method)
    p_left, p_right = vehicle.controls.wing_params(u)
    total = averaged_wing_wrench(vehicle, p_left, p_right, phase, weight, v_b, w_b)
    if vehicle.thrusters is not None:
        total = total + vehicle.thrusters.averaged_wrench(vehicle, u, v_b, w_b)
    return total


def side_average(vehicle, params, phase, weight, v_b=None, w_b=None):
    """Cycle-averaged wrench (B, about the CoM) of the left-wing formula for one wing."""
    per_sample = jax.vmap(lambda m: stroke_wrench(vehicle, m, v_b, w_b), in_axes=-1)
    return to_body(vehicle, jnp.asarray(weight) @ per_sample(wing_motions(vehicle, params, phase)))


def second_wing_phase(vehicle, phase):
    """Quadrature phases as the second wing sees them (lagged by ``PAIR_PHASE``)."""
    return np.asarray(phase) + PAIR_PHASE[vehicle.pairing]


def averaged_wing_wrench(vehicle, p_left, p_right, phase, weight, v_b=None, w_b=None):
    """Cycle average of both wings' wrench for per-wing parameters on a given rule."""
    left = side_average(vehicle, p_left, phase, weight, v_b, w_b)
    right = side_average(
        vehicle, p_right, second_wing_phase(vehicle, phase), weight,
        *paired_state(vehicle, v_b, w_b),
    )
    return left + pair_wrench(vehicle.pairing, right)


def _averaged_wrench(vehicle, u, v_b, w_b, n_samples, method):
    return averaged_wrench_traced(vehicle, u, v_b, w_b, n_samples=n_samples, method=method)


def concrete_controls(vehicle, u):
    """Nominal controls for ``None``; otherwise validated (a NumPy array) or as is (traced)."""
    if u is None:
        return vehicle.controls.nominal
    if isinstance(u, jax.core.Tracer):
        return u
    return check_controls(vehicle.controls, u)


def checked_controls(vehicle, u):
    """:func:`concrete_controls` as a JAX array."""
    return jnp.asarray(concrete_controls(vehicle, u))


def averaged_wrench(
    vehicle, u=None, n_samples: int = DEFAULT_SAMPLES, *, velocity_b=None, omega_b=None,
    method: str = "auto",
):
    """Cycle-averaged aerodynamic wrench ``(Fx, Fy, Fz, Mx, My, Mz)`` in N and N·m.

    Body frame (x forward, y left, z up), about the CoM.  ``u`` defaults to the
    nominal controls; ``velocity_b`` (m/s) and ``omega_b`` (rad/s) give a steady
    body motion (default: at rest, tethered).
    """
    u = concrete_controls(vehicle, u)
    from flapjax.analysis import dispatch

    return dispatch.call(
        _averaged_wrench, vehicle, u, _opt(velocity_b), _opt(omega_b),
        static=(int(n_samples), method),
    )


def _opt(x):
    return None if x is None else jnp.asarray(x, dtype=float)
