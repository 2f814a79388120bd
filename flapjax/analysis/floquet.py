"""Floquet analysis of a periodic orbit, and its comparison with the cycle-averaged model.

The monodromy matrix ``M = ∂(Φ_T(y₀ ⊞ δ) ⊖ y₀)/∂δ`` at ``δ = 0`` comes from
``jax.jacfwd`` through the one-period flow map
(:func:`flapjax.analysis.periodic.periodic_orbit`); multipliers ``μ = eig M``,
exponents ``λ = log μ / T`` (1/s; principal branch).  Translations and yaw
about the vertical leave the dynamics unchanged, so four multipliers are
exactly 1.  :func:`~flapjax.analysis.periodic.compare_averaging` puts the exponents beside the
eigenvalues of the cycle-averaged model's ``A``
(:func:`flapjax.analysis.linearize.linearize`), with the wings' inertia on and off.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.optimize

from flapjax import text as rp


def floquet(monodromy, period):
    """Multipliers ``eig M`` and exponents ``log μ / T`` (1/s), sorted by decreasing real exponent."""
    mu = np.linalg.eigvals(np.asarray(monodromy))
    lam = np.log(mu.astype(complex)) / period
    order = np.argsort(-lam.real, kind="stable")
    return mu[order], lam[order]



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
    orbit_rigid: PeriodicOrbit  # noqa: F821
    orbit_inertia: PeriodicOrbit  # noqa: F821
    zero_tol: float

    def table(self) -> str:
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
