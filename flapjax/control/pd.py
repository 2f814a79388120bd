"""Per-axis PD laws with second-order error dynamics, and allocation through the effectiveness.

Each controlled axis ``k`` has a natural frequency ``ω_k`` (rad/s) and damping
ratio ``ζ_k``; with generalised inertia ``I_k`` (mass or moment of inertia)
the demanded force or moment is::

    F_k = I_k (r̈_k + 2 ζ_k ω_k (ṙ_k − ẋ_k) + ω_k² (r_k − x_k)),

the reference acceleration fed forward, so that with the demand delivered the
error obeys the second-order filter ``ë + 2ζω ė + ω² e = 0``
(:func:`pd_demand`).

The demand becomes inputs through the cycle-averaged effectiveness
``B = ∂⟨F, M⟩/∂u`` (6 × n_u) at the trim.  When some wrench rows are not
controllable (a zero or dependent row: the split-cycle MAV makes no side
force) only the controlled rows ``B_c`` (n_c × n_u, full row rank) are
allocated, by the Moore–Penrose pseudo-inverse ``B_c⁺ = B_cᵀ (B_c B_cᵀ)⁻¹``:
the least-norm input change that delivers the demand exactly,
``B_c B_c⁺ = 1`` (:func:`allocation`).  Square and invertible, it is ``B_c⁻¹``.

Least norm needs a norm.  Inputs in different units (a frequency in rad/s, a
bias in rad) are measured in their own scales ``s`` (by default 1 in SI; a
controller passes its inputs' half-ranges): ``Δu = S (B_c S)⁺ d``,
``S = diag(s)``, the change that is smallest as a fraction of each input's
range.  Without it the SI norm favours whichever input has the smallest unit:
an input whose range is 500 times smaller carries, per unit, 500 times the
weight it should.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np


class AxisGains(eqx.Module):
    """Natural frequencies (rad/s) and damping ratios of the controlled axes, in order."""

    omega_n: jnp.ndarray
    zeta: jnp.ndarray

    def __check_init__(self):
        w, z = np.asarray(self.omega_n), np.asarray(self.zeta)
        if w.shape != z.shape or w.ndim != 1:
            raise ValueError(f"axis gains need matching 1-D omega_n and zeta, got shapes "
                             f"{w.shape} and {z.shape}")
        if not (np.all(np.isfinite(w)) and np.all(w > 0) and np.all(np.isfinite(z))
                and np.all(z > 0)):
            raise ValueError(f"axis gains must be positive and finite, got omega_n = {w.tolist()} "
                             f"rad/s, zeta = {z.tolist()}")


def pd_demand(gains: AxisGains, inertia, error, error_rate, ref_acc):
    """``I (r̈ + 2ζω ė + ω² e)`` per axis (module docstring); arrays of the axes' length."""
    w, z = gains.omega_n, gains.zeta
    return inertia * (ref_acc + 2.0 * z * w * error_rate + w * w * error)


def allocation(matrix, rows, names=None, rcond: float = 1e-9, scale=None) -> np.ndarray:
    """``S (B_c S)⁺`` (n_u × n_c) of the wrench rows ``rows`` of ``matrix`` (6 × n_u), SI.

    ``scale``: the inputs' scales ``s`` (n_u, positive; default ones), module docstring.

    ``ValueError`` naming the rows when they are not of full rank (a demand on
    them could not be met): a row below ``rcond`` times the largest (round-off:
    a component no input moves) or rows dependent once scaled to unit norm (so
    forces and moments are judged alike).
    """
    b = np.asarray(matrix, dtype=float)[list(rows)]
    s = np.ones(b.shape[1]) if scale is None else np.asarray(scale, dtype=float)
    if s.shape != (b.shape[1],) or not (np.all(np.isfinite(s)) and np.all(s > 0)):
        raise ValueError(f"allocation: input scales must be {b.shape[1]} positive numbers, "
                         f"got {s.tolist()}")
    b = b * s
    norms = np.linalg.norm(b, axis=1)
    label = [names[i] for i in rows] if names is not None else list(rows)
    tiny = norms <= rcond * norms.max()
    if np.any(tiny) or np.linalg.matrix_rank(b / norms[:, None], tol=rcond) < len(rows):
        raise ValueError(f"allocation: effectiveness rows {label} are not independent "
                         f"(row norms {norms.tolist()}); choose controllable rows")
    return s[:, None] * (b.T @ np.linalg.inv(b @ b.T))
