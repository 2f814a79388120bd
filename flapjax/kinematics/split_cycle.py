"""Split-cycle stroke with wing bias (Doman–Oppenheimer; Nogar et al.), SPEC §2.2.

Per-wing parameters (SI): stroke amplitude ``A`` (rad), wingbeat frequency
``omega`` (rad/s), split-cycle parameter ``delta`` (rad/s), bias ``eta``
(rad), the next cycle's bias ``eta_next`` (rad; used by the blend option
only) and the pitch angle ``alpha0`` of the chord to the stroke plane (rad).
With time ``t`` in one period ``2π/ω``::

    first half,  0 ≤ t < π/(ω−δ):      φ = A cos((ω−δ) t) + η
    second half, π/(ω−δ) ≤ t < 2π/ω:   φ = A cos((ω+σ) t + ξ) + η,
    σ = δω/(ω − 2δ),  ξ = −2πδ/(ω − 2δ).

Both halves are one cosine of a *reference phase* ``u`` (cycles):
``φ = A cos(2πu) + η`` with ``u`` piecewise linear in ``t``, advancing at
``(ω−δ)/2π`` in the first half and ``(ω+σ)/2π`` in the second; ``u = 0`` and
``u = ½`` are the joins (the stroke reversals: the wing is at its forward
extreme ``φ = A + η`` at ``u = 0`` and sweeps aft, φ̇ < 0, in the first half).
At the joins φ and φ̇ (= 0) are continuous, φ̈ jumps by the ratio of the
squared half-stroke rates.  ``|δ| < ω/2`` keeps both halves moving forward in
time; it is checked (:meth:`SplitCycleKinematics.check_params`).

Pitch: the feathering angle (from the stroke-plane normal, :mod:`flapjax.kinematics.harmonic`)
flips between ``±(π/2 − α₀)``, i.e. the chord at ``α₀`` to the stroke plane with
the leading edge leading in both half-strokes, through a smooth transition
centred on each reversal (:func:`feathering`)::

    α = (π/2 − α₀) tanh(C g(s)) / tanh C,
    g(s) = sin 2πs − cot(π s_j)(1 − cos 2πs) = 2 sin(πs) sin(π(s_j − s)) / sin(π s_j),

with sharpness ``C`` (``flip_sharpness``), ``s = f t`` the wingbeat phase and
``s_j`` the join (:func:`join_phase`).  ``g`` is one smooth periodic function of
time, zero at both reversals with slope ``±2π`` there, so the flip takes about
``1/(πC)`` of a cycle at each reversal and the pitch *rate* is continuous: a
flip written in the reference phase ``u`` instead (``tanh(C sin 2πu)``) would
jump in rate at the joins with ``u̇`` whenever ``δ ≠ 0``, an impulse a wing
with mass cannot make.  At ``δ = 0``, ``g = sin 2πu``.  The mid-stroke pitch is
``tanh(C g_mid)/tanh C`` of the full ``π/2 − α₀``, ``g_mid = tan(π s_j/2)``
in the first half and ``cot(π s_j/2)`` in the second: 1 at ``δ = 0`` and, at
``C = 6``, within 0.6 % of it for ``|δ| ≤ 0.3 ω``.  The deviation is zero.

Bias blend (``blend_bias=True``, Nogar et al.): in the second half of the
second half-stroke (``¾ ≤ u < 1``) the bias moves from ``eta`` to
``eta_next`` as ``η + (η_next − η)(1 − cos 4π(u − ¾))/2`` (rate zero at both
ends), so consecutive cycles with different biases join with continuous angle
and rate.  With ``eta_next = eta`` the blend is the constant-bias form.

Cycle averages: the quadrature is built in the reference phase (Gauss on each
piece between ``reversal_phases``) and mapped to the wingbeat phase ``s = f t``
by :meth:`sample_phases`, which also gives the weight factor ``ds/du``.  The
map moves with ``ω`` and ``δ`` and is differentiable, so ``jax.jacfwd`` of an
average sees the moving joins exactly.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.kinematics.base import AbstractKinematics

TWO_PI = 2.0 * np.pi


def _rates(params):
    """``(ω, first-half rate ω−δ, second-half rate ω+σ)`` in rad/s."""
    omega, delta = params[1], params[2]
    return omega, omega - delta, omega * (omega - delta) / (omega - 2.0 * delta)


def join_phase(params):
    """Wingbeat phase ``s = f t`` (cycles) of the mid-cycle join: ``ω / (2(ω − δ))``."""
    omega, first, _ = _rates(params)
    return 0.5 * omega / first


def flip_shape(phase, s_join):
    """``g(s) = sin 2πs − cot(π s_j)(1 − cos 2πs)`` (module docstring): period 1 in ``s``,
    zero at ``s = 0`` and ``s = s_j`` with slopes ``+2π`` and ``−2π``."""
    x = TWO_PI * phase
    return jnp.sin(x) - (1.0 - jnp.cos(x)) / jnp.tan(jnp.pi * s_join)


def feathering(phase, params, sharpness):
    """Feathering angle (rad) at wingbeat phase ``phase`` (cycles): the smooth flip of the
    module docstring, leading edge leading, ``±(π/2 − α₀)`` between the reversals."""
    g = flip_shape(phase, join_phase(params))
    return (0.5 * jnp.pi - params[5]) * jnp.tanh(sharpness * g) / jnp.tanh(sharpness)


def _checked(params):
    """``params``, failed (a guard, :func:`flapjax.status.guard`) where ``|δ| ≥ ω/2`` or ``ω ≤ 0``."""
    omega, delta = params[1], params[2]
    bad = (jnp.abs(delta) >= 0.5 * omega) | (omega <= 0.0)
    return st.guard(params, bad, "split-cycle kinematics needs omega > 0 and "
                    "|delta| < omega/2 (rad/s)")


class SplitCycleKinematics(AbstractKinematics):
    """Split-cycle stroke, constant (or blended) bias, pitch flipping with the stroke."""

    flip_sharpness: float = 6.0  # C: → 0 a sinusoidal flip, → ∞ an instantaneous one
    blend_bias: bool = eqx.field(static=True, default=False)

    param_names: ClassVar[tuple[str, ...]] = (
        "amplitude", "omega", "delta", "eta", "eta_next", "alpha0",
    )
    warps_phase: ClassVar[bool] = True

    @property
    def reversal_phases(self):
        """Breaks of the quadrature, in the reference phase ``u``: the joins (and the blend start)."""
        return (0.0, 0.5, 0.75) if self.blend_bias else (0.0, 0.5)

    def check_params(self, params, where: str = "split-cycle kinematics") -> None:
        """``ValueError`` naming the value unless ``A > 0``, ``ω > 0`` and ``|δ| < ω/2`` (concrete)."""
        p = np.asarray(params, dtype=float)
        names = self.param_names
        if p.shape[-1:] != (len(names),):
            raise ValueError(f"{where}: parameters must have shape ({len(names)},) "
                             f"({', '.join(names)}), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"{where}: parameters must be finite, got {dict(zip(names, p, strict=True))}")
        amplitude, omega, delta = p[0], p[1], p[2]
        if not amplitude > 0:
            raise ValueError(f"{where}: amplitude must be positive, got {amplitude!r} rad")
        if not omega > 0:
            raise ValueError(f"{where}: omega must be positive, got {omega!r} rad/s")
        if not abs(delta) < 0.5 * omega:
            raise ValueError(
                f"{where}: split-cycle parameter delta = {delta:.6g} rad/s must satisfy "
                f"|delta| < omega/2 = {0.5 * omega:.6g} rad/s (omega = {omega:.6g} rad/s); "
                "otherwise the second half-stroke does not move forward in time"
            )

    def reference_phase(self, phase, params):
        """Reference phase ``u`` (cycles) at wingbeat phase ``s = f t``; unwrapped like ``s``."""
        omega, first, second = _rates(params)
        n = jnp.floor(phase)
        x = phase - n
        s_join = 0.5 * omega / first
        u = jnp.where(x < s_join, x * first / omega, 0.5 + (x - s_join) * second / omega)
        return n + u

    def sample_phases(self, ref_phase, params):
        """Wingbeat phases ``s(u)`` of reference phases ``u`` and the weight factor ``ds/du``.

        On an exact join the factor is the mean of both sides (a uniform rule in
        ``u`` is then the composite trapezoid rule on each piece).
        """
        params = _checked(params)
        omega, first, second = _rates(params)
        n = jnp.floor(ref_phase)
        x = ref_phase - n
        k_first, k_second = omega / first, omega / second
        s = jnp.where(x < 0.5, x * k_first, 0.5 * k_first + (x - 0.5) * k_second)
        on_join = (x == 0.0) | (x == 0.5)
        ds = jnp.where(on_join, 0.5 * (k_first + k_second), jnp.where(x < 0.5, k_first, k_second))
        return n + s, ds

    def bias(self, u, params):
        """Bias ``η(u)`` (rad): constant, or blended to ``eta_next`` over ``¾ ≤ u < 1``."""
        eta = params[3]
        if not self.blend_bias:
            return eta + 0.0 * u
        x = u - jnp.floor(u)
        b = jnp.where(x < 0.75, 0.0, 0.5 * (1.0 - jnp.cos(4.0 * jnp.pi * (x - 0.75))))
        return eta + (params[4] - eta) * b

    def angles(self, phase, params):
        params = _checked(params)
        u = self.reference_phase(phase, params)
        phi = params[0] * jnp.cos(TWO_PI * u) + self.bias(u, params)
        feather = feathering(phase, params, self.flip_sharpness)
        return jnp.stack([phi, jnp.zeros_like(phi), feather])

    def frequency(self, params):
        return params[1] / TWO_PI

