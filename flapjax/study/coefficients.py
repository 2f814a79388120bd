"""``fit_coefficients``: refit a force-coefficient model to measured ``C_L(α)``, ``C_D(α)``.

The model is any :class:`~flapjax.aero.coefficients.AbstractCoefficients`; its
float fields are the unknowns (``free`` names a subset; the rest stay).  A fit
published on ``0 ≤ α ≤ 90°`` (:class:`~flapjax.aero.coefficients.AbstractSymmetricFit`)
is fitted through its published formula ``fit(a)``, without the lift closure at 0°
and 90° that the flight models add; any other model through ``model(α)``.

Least squares by ``optimistix.LevenbergMarquardt`` on ``(C − data)/σ`` with one
``σ`` per curve (given, or the RMS of each curve's residual after a first fit),
unknowns scaled by their starting values; the Gauss–Newton covariance
``s² (JᵀJ)⁻¹`` from ``jax.jacfwd`` at the solution, scaled by the residual
variance ``s² = Σr²/(n − p)``.  A Jacobian whose condition number exceeds
:data:`~flapjax.study.identify.MAX_CONDITION` is refused, naming the fields that
cannot be told apart.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from flapjax import status as st
from flapjax.aero.coefficients import AbstractCoefficients, AbstractSymmetricFit
from flapjax.study.identify import MAX_CONDITION, _refuse_if_unidentifiable
from flapjax.text import table

RTOL = ATOL = 1e-12
MAX_STEPS = 200


@dataclasses.dataclass(frozen=True)
class CoefficientFit:
    """``model`` with the fitted fields; ``values``, ``std`` (dicts by field),
    ``correlation``, ``residual_rms`` (``C_L``, ``C_D``), ``status``, ``condition``."""

    model: AbstractCoefficients
    names: tuple[str, ...]
    values: dict
    std: dict
    initial: dict
    correlation: np.ndarray
    residual_rms: dict
    status: st.Status
    condition: float
    steps: int

    @property
    def converged(self) -> bool:
        return bool(st.ok(self.status))

    def summary(self) -> str:
        rows = [(n, f"{self.initial[n]:.6g}", f"{self.values[n]:.6g}", f"{self.std[n]:.3g}")
                for n in self.names]
        return (table(["field", "start", "fitted", "std"], rows)
                + f"\nresidual RMS: C_L {self.residual_rms['C_L']:.3g}, C_D "
                  f"{self.residual_rms['C_D']:.3g}; status: {st.describe(self.status)}; "
                  f"{self.steps} steps; condition number {self.condition:.3g}")


def _fields(model, free) -> tuple[str, ...]:
    floats = tuple(f.name for f in dataclasses.fields(model)
                   if isinstance(getattr(model, f.name), float | int)
                   and not isinstance(getattr(model, f.name), bool)
                   and not f.metadata.get("static", False))
    if free is None:
        return floats
    free = (free,) if isinstance(free, str) else tuple(free)
    unknown = [n for n in free if n not in floats]
    if unknown or not free:
        raise ValueError(f"free: {', '.join(unknown) or 'nothing'} is not a float field of "
                         f"{type(model).__name__}; its fields: {', '.join(floats)}")
    return free


def _curves(model, alpha):
    if isinstance(model, AbstractSymmetricFit):
        return model.fit(alpha)
    return model(alpha)


class _Problem(eqx.Module):
    model: AbstractCoefficients
    names: tuple[str, ...] = eqx.field(static=True)
    scale: jnp.ndarray
    alpha: jnp.ndarray
    data: jnp.ndarray  # (2, n): C_L, C_D
    weights: jnp.ndarray  # (2,)

    def at(self, x):
        return eqx.tree_at(lambda m: tuple(getattr(m, n) for n in self.names), self.model,
                           tuple(self.scale[k] * x[k] for k in range(len(self.names))))

    def residual(self, x, args=None):
        c_l, c_d = _curves(self.at(x), self.alpha)
        return ((jnp.stack([c_l, c_d]) - self.data) * self.weights[:, None]).reshape(-1)


@eqx.filter_jit
def _solve(problem, x0):
    sol = optx.least_squares(problem.residual, optx.LevenbergMarquardt(rtol=RTOL, atol=ATOL),
                             x0, max_steps=MAX_STEPS, throw=False)
    return sol.value, sol.result, sol.stats["num_steps"], jax.jacfwd(problem.residual)(sol.value)


def fit_coefficients(model: AbstractCoefficients, alpha, c_l, c_d, *, free=None,
                     sigma=None) -> CoefficientFit:
    """Refit ``model``'s float fields ``free`` (default all) to samples ``c_l``, ``c_d`` at the
    angles of attack ``alpha`` (rad); ``sigma``: ``(σ_L, σ_D)``, or ``None`` to estimate them
    (module docstring).  Starts from ``model``'s own values."""
    alpha = np.asarray(alpha, dtype=float).ravel()
    c_l, c_d = (np.asarray(c, dtype=float).ravel() for c in (c_l, c_d))
    if not alpha.size == c_l.size == c_d.size or alpha.size == 0:
        raise ValueError(f"alpha, c_l and c_d must be samples of one length, got {alpha.size}, "
                         f"{c_l.size}, {c_d.size}")
    data = np.stack([c_l, c_d])
    for name, row in (("alpha", alpha), ("c_l", data[0]), ("c_d", data[1])):
        bad = np.flatnonzero(~np.isfinite(row))
        if bad.size:
            raise ValueError(f"{name}: NaN or infinite at sample {bad[0]}")
    names = _fields(model, free)
    start = np.array([float(getattr(model, n)) for n in names])
    scale = np.where(start != 0.0, np.abs(start), 1.0)
    w = np.ones(2) if sigma is None else 1.0 / np.asarray(sigma, dtype=float)
    if w.shape != (2,) or not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError(f"sigma must be two positive numbers (C_L, C_D), got {sigma}")
    problem = _Problem(model, names, jnp.asarray(scale), jnp.asarray(alpha), jnp.asarray(data),
                       jnp.asarray(w))
    x0 = jnp.asarray(start / scale)
    _refuse_if_unidentifiable(jax.jacfwd(problem.residual)(x0), names, "at the starting values")
    x, result, steps, jac = _solve(problem, x0)
    if sigma is None:  # each curve weighted by its own residual noise, then refitted
        r = np.asarray(problem.residual(x)).reshape(2, -1)
        rms = np.sqrt(np.mean(r**2, axis=1))
        w = 1.0 / np.maximum(rms, 1e-12 * np.sqrt(np.mean(data**2, axis=1)))
        problem = eqx.tree_at(lambda p: p.weights, problem, jnp.asarray(w))
        x, result, steps2, jac = _solve(problem, x)
        steps = steps + steps2
    jac = np.asarray(jac)
    cond = _refuse_if_unidentifiable(jac, names, "at the solution")
    r = np.asarray(problem.residual(x))
    s2 = float(r @ r) / max(r.size - len(names), 1)
    cov = s2 * np.linalg.inv(jac.T @ jac) * np.outer(scale, scale)
    std = np.sqrt(np.diag(cov))
    values = np.asarray(x) * scale
    fitted = problem.at(x)
    c_fit = np.stack([np.asarray(c) for c in _curves(fitted, jnp.asarray(alpha))])
    rms = np.sqrt(np.mean((c_fit - data) ** 2, axis=1))
    return CoefficientFit(
        model=jax.tree.map(lambda v: float(v) if np.ndim(v) == 0 else v, fitted),
        names=names, values=dict(zip(names, values.tolist(), strict=True)),
        std=dict(zip(names, std.tolist(), strict=True)),
        initial=dict(zip(names, start.tolist(), strict=True)),
        correlation=cov / np.outer(std, std),
        residual_rms={"C_L": float(rms[0]), "C_D": float(rms[1])},
        status=st.from_solver(result), condition=cond, steps=int(steps))


__all__ = ["MAX_CONDITION", "CoefficientFit", "fit_coefficients"]
