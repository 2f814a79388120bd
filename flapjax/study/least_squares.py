"""Levenberg–Marquardt iterated from the host, on a compiled linearisation.

:func:`levenberg_marquardt` minimises ``½‖r(x)‖²`` for a batch of independent
problems at once, given ``linearise(X) -> (J, r)``: the residuals ``r (d, n)`` and
their Jacobians ``J (d, n, p)`` at ``d`` points ``X (d, p)`` (one ``jax.jacfwd``
pass, compiled once).  Each iterate is one call of that program; the damped
normal equations (``p`` unknowns, a handful) are solved in NumPy.

Why not a compiled ``optimistix.least_squares``: its while loop compiles the
residual's linearisation a second and third time beside the program that the
covariance needs anyway (on the RoboBee, whose residual goes through the
actuators' periodic steady state, that is about 100 s of XLA compile against
40 s for the linearisation alone).  Here the fit, the Monte Carlo of fits and the
covariance share one program.  The iteration is Nielsen's damping update
(H. B. Nielsen, *Damping parameter in Marquardt's method*, IMM-REP-1999-05) with
Marquardt's scaling by the diagonal of ``JᵀJ``; a trial point whose residual is not
finite (a model that cannot be evaluated there) is rejected like any step that
does not lower the cost.  Termination is the Cauchy test optimistix uses: a
step with ``|Δx| < atol + rtol |x|`` and ``|Δf| < atol + rtol f`` (``f = ½‖r‖²``)
to a point where the residual is finite, or a zero gradient.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import optimistix as optx

TAU = 1e-3  # initial damping, relative to the largest diagonal element of JᵀJ


def levenberg_marquardt(linearise: Callable, x0, *, rtol: float, atol: float,
                        max_steps: int):
    """``(X, results, steps)``: the minimisers ``X (d, p)`` of ``½‖r_i(x)‖²`` from ``x0``
    (``(d, p)``; ``(p,)`` is one problem), each problem's ``optimistix.RESULTS`` and the
    number of iterates taken (the most over the batch).  ``linearise(X) -> (J, r)``
    with ``J (d, n, p)`` and ``r (d, n)``, NumPy or JAX arrays."""
    X = np.array(x0, dtype=float, ndmin=2)
    J, r = (np.asarray(a, dtype=float) for a in linearise(X))
    d, p = X.shape
    cost = 0.5 * np.sum(r * r, axis=1)
    mu = TAU * np.max(np.einsum("dnp,dnp->dp", J, J), axis=1)
    mu = np.where(mu > 0, mu, 1.0)
    nu = np.full(d, 2.0)
    done = ~np.isfinite(cost)
    converged = np.zeros(d, dtype=bool)
    steps = 0
    eye = np.eye(p)
    while steps < int(max_steps) and not done.all():
        steps += 1
        A = np.einsum("dnp,dnq->dpq", J, J)
        g = np.einsum("dnp,dn->dp", J, r)
        converged |= ~done & (np.max(np.abs(g), axis=1) == 0.0)
        done |= converged
        diag = np.maximum(np.einsum("dpp->dp", A), np.finfo(float).tiny)
        dx = -np.linalg.solve(A + mu[:, None, None] * diag[:, None, :] * eye, g[..., None])[..., 0]
        dx[done] = 0.0
        X_new = X + dx
        J_new, r_new = (np.asarray(a, dtype=float) for a in linearise(X_new))
        cost_new = 0.5 * np.sum(r_new * r_new, axis=1)
        predicted = 0.5 * np.einsum("dp,dp->d", dx, mu[:, None] * diag * dx - g)
        with np.errstate(invalid="ignore", divide="ignore"):
            rho = (cost - cost_new) / predicted
        accept = ~done & np.isfinite(cost_new) & (cost_new <= cost) & (predicted > 0)
        small_x = np.all(np.abs(dx) < atol + rtol * np.abs(X_new), axis=1)
        small_f = np.abs(cost - cost_new) < atol + rtol * cost
        X = np.where(accept[:, None], X_new, X)
        J = np.where(accept[:, None, None], J_new, J)
        r = np.where(accept[:, None], r_new, r)
        cost = np.where(accept, cost_new, cost)
        shrink = np.maximum(1.0 / 3.0, 1.0 - (2.0 * np.where(accept, rho, 0.0) - 1.0) ** 3)
        mu = np.where(accept, mu * shrink, mu * nu)
        nu = np.where(accept, 2.0, 2.0 * nu)
        # at the minimum a step of rounding size may not lower the cost: converged too
        newly = ~done & small_x & small_f & np.isfinite(cost_new)
        converged |= newly
        done |= newly | ~np.isfinite(mu)
    results = [optx.RESULTS.successful if c else
               (optx.RESULTS.nonlinear_max_steps_reached if np.isfinite(cst) else
                optx.RESULTS.nonfinite)
               for c, cst in zip(converged, cost, strict=True)]
    return X, results, steps
