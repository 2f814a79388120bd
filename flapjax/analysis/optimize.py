"""Optimal hover kinematics: minimise an objective subject to the hover-trim constraints.

Default objective: the mean aerodynamic power of both wings, body at rest,

    P = ⟨ −Σ_strips f · U ⟩ = ⟨ −M_hinge · Ω ⟩   (W),

where ``f`` is a strip's aerodynamic force, ``U`` its velocity, ``M_hinge`` the
moment of the wing's aerodynamic forces about its hinge and ``Ω`` the wing's
angular velocity (both in the wing frame G): for a rigid wing turning about
its hinge the two forms are the same sum.  This is the power the wings must
deliver to the air (aerodynamic power; inertial power averages to zero over
a periodic wingbeat and elastic storage is not modelled).

The problem ``min J(x)  s.t.  c(x) = 0`` (``c``: the scaled trim residual of
:mod:`flapjax.analysis.trim` over the free inputs ``x``) is solved by an
augmented Lagrangian (Nocedal & Wright, ch. 17),

    L(z, λ) = J/J₀ + λ·c + (μ/2)|c|² + (μ_b/2)|range violation|²,

on scaled variables ``z`` (inputs over their typical magnitude), the inner
minimisations by optax's Adam (step size on a cosine decay) and the multiplier update ``λ ← λ + μ c``
after each.  The result is then polished by a Newton hover trim of the
vehicle's trim inputs with the others held at the optimum, so the reported
optimum satisfies the trim to round-off.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

from flapjax.aero.blade_element import factorised_forces
from flapjax.analysis import dispatch
from flapjax.analysis.averaging import (
    concrete_controls,
    member_rule,
    resolved_method,
    rule_for,
    wing_motions,
)
from flapjax.analysis.trim import (
    DEFAULT_TOL,
    TRIM_SAMPLES,
    _initial,
    _scaled_fn,
    default_free,
    hover_trim,
    make_problem,
)
from flapjax.frames import PAIR_PHASE


def _wing_power(surface, params, phase, weight):
    """Cycle-averaged aerodynamic power (W) of one member, body at rest."""
    phase, weight = member_rule(surface, params, phase, weight)
    motion = wing_motions(surface, params, phase)

    def one(m):
        _, m_g = factorised_forces(surface.planform, surface.aero, m)
        return -jnp.dot(m_g, m.omega_g)

    return jnp.asarray(weight) @ jax.vmap(one, in_axes=-1)(motion)


def _power(vehicle, u, n_samples, method):
    """Mean aerodynamic power (W) of every surface at controls ``u``, body at rest."""
    phase, weight = rule_for(vehicle, n_samples, method)
    p_left, p_right = vehicle.controls.wing_params(u)
    total = 0.0
    for s in vehicle.surfaces:
        total = total + _wing_power(s, s.take(p_left), phase, weight)
        if s.paired:
            lagged = np.asarray(phase) + PAIR_PHASE[s.pairing]
            total = total + _wing_power(s, s.take(p_right), lagged, weight)
    return total


def aerodynamic_power(vehicle, u=None, n_samples: int = TRIM_SAMPLES, *, method: str = "auto"):
    """Mean aerodynamic power (W) of every surface at ``u`` (default nominal), body at rest.

    Traceable like :func:`~flapjax.averaged_wrench`; a float for concrete inputs.
    """
    p = dispatch.call(_power, vehicle, concrete_controls(vehicle, u),
                      static=(int(n_samples), resolved_method(vehicle, method)), recheck=True)
    return p if isinstance(p, jax.core.Tracer) else float(p)


def default_design_inputs(vehicle) -> tuple[str, ...]:
    """``vehicle.info.design_inputs``, else every symmetric input (same effect on both wings)."""
    names = vehicle.info.design_inputs
    if names is not None:
        return tuple(names)
    c = vehicle.controls
    a_l, a_r = np.asarray(c.A_left), np.asarray(c.A_right)
    return tuple(n for j, n in enumerate(c.names)
                 if np.any(a_l[:, j]) and np.array_equal(a_l[:, j], a_r[:, j]))


@dataclasses.dataclass(frozen=True)
class OptimizationResult:
    """Start (trimmed) and optimum of :func:`optimize_kinematics`, SI units."""

    u_start: np.ndarray
    u: np.ndarray
    free: tuple[str, ...]
    objective_start: float
    objective: float
    residual: np.ndarray  # (6,) final trim residual, N and N·m
    trim: object  # polishing TrimResult
    history: np.ndarray  # (outer, 2): objective and max |scaled constraint| per outer step
    objective_name: str

    @property
    def improvement(self) -> float:
        """Relative reduction of the objective, ``1 − J/J_start``."""
        return 1.0 - self.objective / self.objective_start

    def to_dict(self) -> dict:
        return {
            "objective": self.objective_name, "free": list(self.free),
            "objective_start": self.objective_start, "objective_optimum": self.objective,
            "improvement": self.improvement, "u_start": self.u_start.tolist(),
            "u": self.u.tolist(), "residual": self.residual.tolist(),
            "converged": bool(self.trim.converged),
        }


def _lagrangian_fn(objective, problem, vehicle, u_base, j0, lo, hi):
    scale = jnp.asarray(problem.scale)
    constraint = _scaled_fn(problem)
    idx = jnp.asarray(problem.input_index, dtype=int)

    def parts(z):
        x = z * scale
        u = u_base.at[idx].set(x)
        violation = (jnp.maximum(lo - x, 0.0) + jnp.maximum(x - hi, 0.0)) / scale
        return objective(vehicle, u) / j0, constraint(z, (vehicle, u_base))[0], violation

    def lagrangian(z, lam, mu):
        j, c, viol = parts(z)
        return j + lam @ c + 0.5 * mu * (c @ c) + 0.5 * mu * 1e2 * (viol @ viol)

    return parts, lagrangian


@eqx.filter_jit
def _augmented_lagrangian(objective, problem, vehicle, u_base, z0, j0, lo, hi, outer, inner,
                          learning_rate, mu):
    parts, lagrangian = _lagrangian_fn(objective, problem, vehicle, u_base, j0, lo, hi)
    opt = optax.adam(optax.cosine_decay_schedule(learning_rate, outer * inner, alpha=0.02))
    grad = jax.grad(lagrangian)

    def inner_step(carry, _):
        z, state, lam = carry
        updates, state = opt.update(grad(z, lam, mu), state)
        return (optax.apply_updates(z, updates), state, lam), None

    def outer_step(carry, _):
        z, state, lam = carry
        (z, state, _), _ = jax.lax.scan(inner_step, (z, state, lam), None, length=inner)
        j, c, _ = parts(z)
        return (z, state, lam + mu * c), jnp.stack([j * j0, jnp.max(jnp.abs(c))])

    lam0 = jnp.zeros(len(problem.equations))
    (z, _, _), history = jax.lax.scan(outer_step, (z0, opt.init(z0), lam0), None, length=outer)
    return z, history


class PowerObjective(eqx.Module):
    """The default objective: mean aerodynamic power (W) of both wings, body at rest."""

    n_samples: int = eqx.field(static=True, default=TRIM_SAMPLES)
    method: str = eqx.field(static=True, default="auto")
    __name__ = "mean aerodynamic power [W]"

    def __call__(self, vehicle, u):
        return aerodynamic_power(vehicle, u, self.n_samples, method=self.method)


def optimize_kinematics(
    vehicle, objective=None, free=None, u0=None, *, trim_free=None, outer: int = 12,
    inner: int = 150, learning_rate: float = 0.02, penalty: float = 100.0,
    n_samples: int = TRIM_SAMPLES, method: str = "auto", tol: float | None = None,
) -> OptimizationResult:
    """Minimise ``objective(vehicle, u)`` (default mean aerodynamic power) over ``free`` inputs in hover trim.

    ``free`` defaults to :func:`default_design_inputs`; ``trim_free`` (default
    the vehicle's ``info.trim_inputs``) are re-solved by Newton at the start (to get a
    trimmed starting point) and at the end (polish).  The free inputs are kept
    inside their published ranges by a penalty.  ``outer`` × ``inner`` Adam
    steps with step ``learning_rate`` on the scaled variables; ``penalty`` is
    the augmented-Lagrangian weight ``μ``.  Raises ``TrimError`` if either trim
    fails.
    """
    tol = DEFAULT_TOL if tol is None else tol
    objective = PowerObjective(int(n_samples), method) if objective is None else objective
    objective_name = getattr(objective, "__name__", type(objective).__name__)
    free = default_design_inputs(vehicle) if free is None else tuple(free)
    trim_free = default_free(vehicle) if trim_free is None else tuple(trim_free)
    missing = [n for n in trim_free if n not in free]
    if missing:
        raise ValueError(f"trim inputs {missing} must be among the design inputs free={free}")
    opts = dict(n_samples=n_samples, method=method, tol=tol)
    start = hover_trim(vehicle, trim_free, u0, **opts)
    u_start = start.u
    problem = make_problem(vehicle, free, u_start, **opts)
    if problem.attitude:
        raise ValueError("optimize_kinematics designs control inputs only; drop pitch/roll from free")
    idx = np.asarray(problem.input_index)
    rng = np.asarray(vehicle.controls.ranges)[idx]
    j0 = objective(vehicle, u_start)
    z0 = _initial(problem, u_start) / jnp.asarray(problem.scale)
    z, history = _augmented_lagrangian(
        objective, problem, vehicle, u_start, z0, j0, jnp.asarray(rng[:, 0]),
        jnp.asarray(rng[:, 1]), int(outer), int(inner), float(learning_rate), float(penalty),
    )
    u_opt = jnp.asarray(u_start).at[jnp.asarray(idx)].set(z * jnp.asarray(problem.scale))
    polished = hover_trim(vehicle, trim_free, u_opt, **opts)
    return OptimizationResult(
        u_start=np.asarray(u_start), u=np.asarray(polished.u), free=free,
        objective_start=float(j0), objective=float(objective(vehicle, polished.u)),
        residual=np.asarray(polished.residual), trim=polished, history=np.asarray(history),
        objective_name=objective_name,
    )
