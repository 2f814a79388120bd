"""Fixed-step integration of sampled loops on diffrax: :func:`held_step`, :class:`ClassicalRK4`.

A sampled-data loop holds its inputs over each control period; :func:`held_step`
advances the state by one period in a few fixed steps, inside ``lax.scan``,
and is forward-mode differentiable, so ``jax.jacfwd`` of a loop over one
period gives its monodromy matrix.  (Adaptive free flight is
:func:`flapjax.simulate.simulate`.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import diffrax
import jax.numpy as jnp
import numpy as np


def unit_interval(field, t0, dt):
    """``field(t, y, args)`` in the normalised time ``τ = (t − t0)/dt`` on ``[0, 1]``:
    ``dy/dτ = dt · field(t0 + τ dt, y, args)``.

    diffrax checks ``(t1 − t0) dt0 ≥ 0`` with an in-trace error (a host callback)
    whenever the interval is traced, e.g. a wingbeat period that depends on the
    controls; a program with a host callback is never written to JAX's persistent
    compilation cache.  On ``[0, 1]`` with a concrete first step the check is
    decided while tracing.  Every solve over a traced interval goes through this.
    """
    return lambda tau, y, args: dt * field(t0 + dt * tau, y, args)


class ClassicalRK4(diffrax.AbstractERK):
    """The classical fourth-order Runge–Kutta method, for fixed steps (no error estimate)."""

    tableau: ClassVar[diffrax.ButcherTableau] = diffrax.ButcherTableau(
        c=np.array([0.5, 0.5, 1.0]),
        b_sol=np.array([1.0, 2.0, 2.0, 1.0]) / 6.0,
        b_error=np.zeros(4),
        a_lower=(np.array([0.5]), np.array([0.0, 0.5]), np.array([0.0, 0.0, 1.0])),
    )
    interpolation_cls: ClassVar[Callable] = (
        diffrax.ThirdOrderHermitePolynomialInterpolation.from_k)

    def order(self, terms):
        return 4


def held_steps(field, y0, args, t0, dt, substeps: int = 1, saves: int = 1, solver=None,
               controller=None, max_steps: int | None = None, throw: bool = False):
    """States at ``saves`` equally spaced times of ``(t0, t0 + dt]`` (s), ``args`` held.

    ``field(t, y, args)``; ``substeps`` fixed steps of ``solver`` (default
    :class:`ClassicalRK4`) over the period; shape ``(saves, *y0.shape)``.  With
    ``saves=1`` the state is the last step's end point itself.  ``controller``: a
    diffrax step-size controller instead of the fixed steps (a ``PIDController``
    refines where the field has kinks), starting from ``dt / substeps``, at most
    ``max_steps`` steps (default ``16 substeps``).  A solve that fails (the step budget
    spent) returns NaN states (``throw=True``: diffrax's in-trace error instead, whose
    host callback keeps the program out of the persistent compilation cache).
    """
    save = (diffrax.SaveAt(t1=True) if saves == 1 else
            diffrax.SaveAt(ts=np.arange(1, saves + 1) / saves))
    fixed = controller is None
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(unit_interval(field, t0, dt)), solver or ClassicalRK4(), 0.0, 1.0,
        1.0 / substeps, y0,
        args=args, stepsize_controller=diffrax.ConstantStepSize() if fixed else controller,
        saveat=save, adjoint=diffrax.ForwardMode(),
        max_steps=int(substeps) + 2 if fixed else int(max_steps or 16 * substeps),
        throw=throw,
    )
    if throw:
        return sol.ys
    return jnp.where(sol.result == diffrax.RESULTS.successful, sol.ys, jnp.nan)


def held_step(field, y0, args, dt, substeps: int = 1, solver=None):
    """``y(dt)`` from ``y0`` under ``field(t, y, args)`` with ``args`` held: ``substeps`` fixed steps.

    For sampled loops that integrate one control period at a time inside
    ``lax.scan`` (default solver :class:`ClassicalRK4`); forward-mode
    differentiable (``jax.jacfwd`` of a loop gives its monodromy matrix).
    """
    return held_steps(field, y0, args, 0.0, dt, substeps, 1, solver)[-1]
