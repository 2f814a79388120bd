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
phases, ``"trapezoid"`` otherwise.  Where the reversals move with the
parameters (``warps_phase``: the split cycle) the rule is built in the
family's reference phase and each member maps it to its own wingbeat phases
and weights (:func:`member_rule`), so the split stays at the moving joins and
the average stays differentiable in the parameters that move them.
"""

from __future__ import annotations

import contextlib
import functools

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.aero.wrench import both_members, stroke_wrench, to_body, wrench_history
from flapjax.analysis import dispatch
from flapjax.analysis.steady_state import actuated_average, actuated_history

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


def reversal_phases(vehicle):
    """Phases in [0, 1) where the surfaces' strokes reverse, or ``None`` where not known.

    Not known when a surface's kinematics family declares none or an actuator
    drives a stroke (its reversals move with the actuator's phase lag).  With
    actuators the rule is used on the wingbeat phase as it stands (the actuator
    states are sampled there), so a family whose breaks are given in a
    reference phase (``warps_phase``) gets none either: the uniform rule.
    """
    phases = set()
    for k, surface in enumerate(vehicle.surfaces):
        driven = any(a.surface == k and a.coordinate == "stroke" for a in vehicle.actuators)
        warped = bool(vehicle.actuators) and surface.kinematics.warps_phase
        if driven or warped or not surface.kinematics.reversal_phases:
            return None
        phases.update(surface.kinematics.reversal_phases)
    return tuple(sorted(phases))


def rule_for(vehicle, n: int, method: str = "auto"):
    breaks = reversal_phases(vehicle)
    if method == "auto":
        method = "gauss" if breaks else "trapezoid"
    return quadrature(int(n), method, breaks)


def resolved_method(vehicle, method: str) -> str:
    """The rule ``"auto"`` stands for on ``vehicle`` (the same phases and weights as
    :func:`rule_for`), so that one compiled program serves both spellings."""
    if method != "auto":
        return method
    return "gauss" if reversal_phases(vehicle) else "trapezoid"


def cycle_average(g, period, n: int = DEFAULT_SAMPLES, method: str = "trapezoid", breaks=None):
    """Average of ``g(t)`` (any pytree of arrays) over ``[0, period)``."""
    phase, weight = quadrature(int(n), method, breaks)
    values = jax.vmap(g)(period * jnp.asarray(phase))
    w = jnp.asarray(weight)
    return jax.tree.map(lambda v: jnp.tensordot(w, v, axes=1), values)


def wing_motions(surface, params, phase):
    """:class:`WingMotion` of one member on a concrete phase grid (trailing sample axis).

    Functions of the phase alone are folded into constant tables when the
    kinematics family allows it (``tabulate_phase``).
    """
    kin = surface.kinematics
    if isinstance(phase, jax.core.Tracer):  # a parameter-dependent grid (warps_phase)
        return jax.lax.optimization_barrier(kin.motion(phase, params))
    tables = jax.ensure_compile_time_eval() if kin.tabulate_phase else contextlib.nullcontext()
    with tables:
        motion = kin.motion(np.asarray(phase), params)
    return jax.lax.optimization_barrier(motion)


def member_rule(surface, params, phase, weight):
    """The rule ``(phase, weight)`` as one member samples it.

    For a family that ``warps_phase`` the rule is given in its reference phase
    and mapped to wingbeat phases, the weights scaled by ``ds/du``; the map
    depends on ``params`` (traced), so the split follows moving reversals.
    """
    kin = surface.kinematics
    if not kin.warps_phase:
        return phase, weight
    s, ds = kin.sample_phases(jnp.asarray(phase), params)
    return s, jnp.asarray(weight) * ds


def _average(vehicle, u, v_b, w_b, n_samples, method):
    """Cycle-averaged wrench (6,) of surfaces and thrusters (the body of :func:`averaged_wrench`)."""
    phase, weight = rule_for(vehicle, n_samples, method)
    if vehicle.has_states:
        total = actuated_average(vehicle, u, phase, weight, v_b, w_b)
    else:
        p_left, p_right = vehicle.controls.wing_params(u)
        total = averaged_wing_wrench(vehicle, p_left, p_right, phase, weight, v_b, w_b)
    if vehicle.thrusters is not None:
        total = total + vehicle.thrusters.averaged_wrench(vehicle, u, v_b, w_b)
    return total


def side_average(surface, params, phase, weight, v_b=None, w_b=None):
    """Cycle-averaged wrench (B, about the CoM) of the first-member formula for one member."""
    phase, weight = member_rule(surface, params, phase, weight)
    per_sample = jax.vmap(lambda m: stroke_wrench(surface, m, v_b, w_b), in_axes=-1)
    return to_body(surface, jnp.asarray(weight) @ per_sample(wing_motions(surface, params, phase)))


def averaged_surface_wrench(surface, params, phase, weight, v_b=None, w_b=None):
    """Cycle average of one surface's two members; ``params`` = (first, second) parameters."""

    def side(member, lag, vb, wb):
        return side_average(surface, params[member], np.asarray(phase) + lag, weight, vb, wb)

    return both_members(surface, side, v_b, w_b)


def averaged_wing_wrench(vehicle, p_left, p_right, phase, weight, v_b=None, w_b=None):
    """Cycle average of every surface's wrench for per-side parameters on a given rule."""
    return sum(averaged_surface_wrench(s, (s.take(p_left), s.take(p_right)), phase, weight,
                                       v_b, w_b) for s in vehicle.surfaces)


def concrete_controls(vehicle, u):
    """Nominal controls for ``None``; otherwise validated (a NumPy array) or as is (traced
    controls, or a vehicle whose limits are traced: one built from traced parameters)."""
    if u is None:
        return vehicle.controls.nominal
    if isinstance(u, jax.core.Tracer) or isinstance(vehicle.controls.limits, jax.core.Tracer):
        return u
    # through the class: an equinox Module builds a bound-method module on every method access
    # (tens of µs, as much as the check itself on this per-call path)
    return type(vehicle).check_controls(vehicle, u)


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
    body motion (default: at rest, tethered).  Traceable: called inside ``jit``,
    ``jacfwd`` or ``vmap`` (traced ``u``, body motion or vehicle) it is part of
    the caller's computation; called with concrete inputs it validates them and
    runs the cached compiled function (:func:`flapjax.analysis.dispatch.call`).
    """
    u = concrete_controls(vehicle, u)
    return dispatch.call(
        _average, vehicle, u, _opt(velocity_b), _opt(omega_b),
        static=(int(n_samples), resolved_method(vehicle, method)), recheck=True,
    )


def _opt(x):
    """A body velocity or rate as an analysis takes it: ``None`` for none, and for a concrete
    all-zero vector too (the body at rest: the planform-moment path, and the program a call
    without it compiled)."""
    if x is None:
        return None
    if isinstance(x, jax.core.Tracer):
        return jnp.asarray(x, dtype=float)
    x = np.asarray(x, dtype=float)
    return jnp.asarray(x) if x.any() else None


def _history(vehicle, u, v_b, w_b, phase):
    ts = jnp.asarray(phase) * vehicle.period(u)
    if not vehicle.has_states:
        return wrench_history(vehicle, ts, u, v_b, w_b)
    total = actuated_history(vehicle, u, phase, v_b, w_b)
    if vehicle.thrusters is not None:
        total = total + jax.vmap(lambda t: vehicle.thrusters.wrench(vehicle, t, u, v_b, w_b))(ts)
    return total


def tethered_wrench_series(vehicle, u=None, phase=None, *, velocity_b=None, omega_b=None):
    """Instantaneous wrench ``(len(phase), 6)`` (N, N·m; body axes about the CoM) over the
    wingbeat, at the wingbeat ``phase`` grid (cycles from the start of the stroke; default
    :data:`DEFAULT_SAMPLES` uniform phases), the body held still (or in steady motion).

    What a force sensor under a tethered vehicle records once its transients have died:
    for a vehicle with states (actuators, hinges, unsteady strips) on their periodic
    steady state.  Its mean over a uniform grid is :func:`averaged_wrench` with the
    trapezoid rule.  ``phase`` is a concrete grid (it keys the compiled program); the
    rest is traceable like :func:`averaged_wrench`.
    """
    u = concrete_controls(vehicle, u)
    phase = (np.arange(DEFAULT_SAMPLES) / DEFAULT_SAMPLES if phase is None
             else np.asarray(phase, dtype=float).ravel())
    if phase.size == 0 or not np.all(np.isfinite(phase)):
        raise ValueError(f"phase must be a non-empty grid of finite wingbeat phases, got {phase}")
    return dispatch.call(_history, vehicle, u, _opt(velocity_b), _opt(omega_b),
                         static=(tuple(phase.tolist()),), recheck=True)
