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
from flapjax.analysis.periodic_map import eigenvalues


def floquet(monodromy, period):
    """Multipliers ``eig M`` and exponents ``log μ / T`` (1/s), sorted by decreasing real exponent."""
    return exponents(np.asarray(eigenvalues(monodromy)), period)


def exponents(multipliers, period):
    """``(μ, λ = log μ / T)`` (1/s) of the multipliers ``μ``, sorted by decreasing real exponent."""
    mu = np.asarray(multipliers).astype(complex)
    lam = np.log(mu) / period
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
        """The matched table (values below ``zero_tol`` shown as 0), then what the average lacks."""
        z = self.zero_tol
        rows = []
        for k in range(len(self.eigenvalues)):
            rows.append((
                _c(self.eigenvalues[k], z), _c(self.exponents_rigid[k], z),
                f"{self.relative_rigid[k]:.2e}", _c(self.exponents_inertia[k], z),
                f"{self.relative_inertia[k]:.2e}",
            ))
        lines = [rp.table(["averaged λ (1/s)", "Floquet, wings lumped", "rel. diff",
                           "Floquet, wing inertia", "rel. diff"], rows)]
        for label, notes in self.lacking().items():
            lines += [f"{label}: {n}" for n in notes]
        return "\n".join(lines)

    def lacking(self) -> dict:
        """``{"wings lumped": [sentences], "wing inertia": [...]}``, see :func:`modes_the_average_lacks`."""
        return {
            "wings lumped": modes_the_average_lacks(self.eigenvalues, self.exponents_rigid,
                                                    self.relative_rigid, self.zero_tol),
            "wing inertia": modes_the_average_lacks(self.eigenvalues, self.exponents_inertia,
                                                    self.relative_inertia, self.zero_tol),
        }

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
            "modes_the_average_lacks": self.lacking(),
            "units": {"eigenvalues_averaged": "1/s, [real, imag]",
                      "exponents_wings_lumped": "1/s, [real, imag]",
                      "exponents_wing_inertia": "1/s, [real, imag]",
                      "relative_difference_wings_lumped": "-",
                      "relative_difference_wing_inertia": "-",
                      "closure_residual": "SI chart units (m, rad, m/s, rad/s), 2-norm"},
        }


def _c(z, zero_tol=0.0) -> str:
    """``a ± bj`` with parts below ``zero_tol`` shown as 0 (and no imaginary part when real)."""
    re = 0.0 if abs(z.real) <= zero_tol else z.real
    im = 0.0 if abs(z.imag) <= zero_tol else z.imag
    if im == 0.0:
        return "0" if re == 0.0 else f"{re:+.4g}"
    return f"{re:+.4g} {'+' if im >= 0 else '-'} {abs(im):.4g}j"


def conjugate_pairs(z, tol: float = 1e-9):
    """``(upper, lower)`` index arrays of the complex-conjugate pairs in ``z``; the rest are single.

    A value with a non-negligible imaginary part whose conjugate is absent (an
    exponent of a negative real multiplier, Im = π/T) stays single.
    """
    z = np.asarray(z, dtype=complex)
    scale = tol * np.maximum(1.0, np.abs(z))
    upper, lower, used = [], [], set()
    for i in np.flatnonzero(z.imag > scale):
        cands = [k for k in np.flatnonzero(z.imag < -scale) if k not in used]
        if not cands:
            continue
        k = min(cands, key=lambda k: abs(z[k] - np.conj(z[i])))
        if abs(z[k] - np.conj(z[i])) <= 1e3 * scale[i]:
            upper.append(i)
            lower.append(k)
            used.add(k)
    return np.array(upper, dtype=int), np.array(lower, dtype=int)


def _assign(ref, val):
    """Hungarian assignment on √distance: ``(rows, cols)``.

    The concave cost pairs near-equal values exactly and leaves an outlier an
    outlier (a squared cost would shift several pairs to shorten the one long link).
    """
    if len(ref) == 0 or len(val) == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    return scipy.optimize.linear_sum_assignment(np.sqrt(np.abs(ref[:, None] - val[None, :])))


def match(reference, values, *, tol: float = 1e-9):
    """Reorder ``values`` to pair one to one with ``reference``, conjugate pairs kept together.

    Complex pairs are assigned to complex pairs first (Hungarian,
    ``scipy.optimize.linear_sum_assignment``, on the distance between their
    upper members), each member to the partner with its sign of imaginary part;
    what is left (real values, pairs without a pair on the other side) is then
    assigned value by value (cost: :func:`_assign`).
    """
    ref, val = np.asarray(reference, dtype=complex), np.asarray(values, dtype=complex)
    out = np.full(ref.shape, np.nan, dtype=complex)
    (ur, lr), (uv, lv) = conjugate_pairs(ref, tol), conjugate_pairs(val, tol)
    r, c = _assign(ref[ur], val[uv])
    out[ur[r]], out[lr[r]] = val[uv[c]], val[lv[c]]
    left_r = np.setdiff1d(np.arange(len(ref)), np.concatenate([ur[r], lr[r]]))
    left_v = np.setdiff1d(np.arange(len(val)), np.concatenate([uv[c], lv[c]]))
    r, c = _assign(ref[left_r], val[left_v])
    out[left_r[r]] = val[left_v[c]]
    return out


def _kind(z, zero_tol):
    if abs(z) <= zero_tol:
        return "neutral"
    stab = "unstable" if z.real > zero_tol else "stable"
    return f"{'real' if abs(z.imag) <= zero_tol else 'oscillatory'}, {stab}"


def modes_the_average_lacks(eigenvalues, exponents, relative, zero_tol, *, rel_tol=0.5):
    """Sentences for each periodic mode far from its matched averaged eigenvalue (upper half only).

    Far: a relative difference above ``rel_tol``, or another kind (real versus
    oscillatory, stable versus unstable).
    """
    out = []
    for lam, mu, rel in zip(eigenvalues, exponents, relative, strict=True):
        if mu.imag < -zero_tol:
            continue  # the conjugate of a pair already described
        if rel <= rel_tol and _kind(lam, zero_tol) == _kind(mu, zero_tol):
            continue
        if _kind(lam, zero_tol) != _kind(mu, zero_tol):
            out.append(f"the periodic system has a mode λ = {_c(mu, zero_tol)} 1/s "
                       f"({_kind(mu, zero_tol)}) that the average lacks: the averaged eigenvalue "
                       f"assigned to it is {_c(lam, zero_tol)} 1/s ({_kind(lam, zero_tol)})")
        else:
            out.append(f"the periodic mode λ = {_c(mu, zero_tol)} 1/s ({_kind(mu, zero_tol)}) is "
                       f"far from its averaged counterpart {_c(lam, zero_tol)} 1/s (relative "
                       f"difference {rel:.2g})")
    return out


def _relative(ref, val, zero_tol):
    d = np.abs(val - ref)
    return np.where(np.abs(ref) > zero_tol, d / np.maximum(np.abs(ref), zero_tol), d)
