"""Harmonic stroke, tanh feathering, double-frequency deviation (Kim & Han's hawkmoth family).

Per-wing parameters (rad, Hz); with phase ``s = f t``::

    φ = φ_amp sin(2πs) + φ₀
    α = (α_amp / tanh C_α) tanh(C_α sin(2πs − π/2)) + α₀
    θ = θ_amp cos(4πs) + θ₀

At ``s = 0`` the wing is at mid-downstroke (φ̇ > 0) with ``α = -α_amp``, so
the geometric angle of attack is ``90° − α_amp`` with the leading edge leading;
the stroke reverses at phases 1/4 and 3/4 for every parameter value.
"""

from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp

from flapjax.kinematics.base import AbstractKinematics


class HarmonicKinematics(AbstractKinematics):
    """Harmonic / tanh-feathering / double-frequency-deviation wingbeat."""

    c_alpha: float = 4.5  # feathering waveform sharpness C_α (→0: sinusoid, →∞: square)

    param_names: ClassVar[tuple[str, ...]] = (
        "phi_amp",
        "phi0",
        "alpha_amp",
        "alpha0",
        "theta_amp",
        "theta0",
        "frequency",
    )
    reversal_phases: ClassVar[tuple[float, ...]] = (0.25, 0.75)

    def angles(self, phase, params):
        phi_amp, phi0, alpha_amp, alpha0, theta_amp, theta0 = (params[i] for i in range(6))
        x = 2.0 * jnp.pi * phase
        c = self.c_alpha
        feather = jnp.tanh(c * jnp.sin(x - jnp.pi / 2)) / jnp.tanh(c)
        phi = phi_amp * jnp.sin(x) + phi0
        alpha = alpha_amp * feather + alpha0
        theta = theta_amp * jnp.cos(2.0 * x) + theta0
        return jnp.stack([phi, theta, alpha])

    def frequency(self, params):
        return params[6]
