"""Revolving wing: a blade spinning about the stroke-plane normal at a fixed pitch (samara rotor).

Per-wing parameters: ``pitch`` (rad), the blade pitch — the angle between the
chord line and the rotation (stroke) plane, leading edge up — and
``frequency`` (Hz), the revolutions per second ``|Ω|/2π``.  With phase
``s = f t`` (revolutions)::

    φ = 2π s,   θ = 0,   α = pitch − π/2.

Spin direction.  In :mod:`flapjax.frames` the stroke angle turns the wing about
``−z_s`` (``φ > 0`` swings the left wing's span forward), so ``φ̇ = 2πf > 0``
is a spin about ``−z_s``: clockwise seen from above, signed body rate
``Ω_z = −2πf`` when the stroke plane is the body x–y plane.  This is the sense
in which the tip propellers of the samara drone drive the rotor (their
torque ``−r_m (t_p,1 + t_p,2) e_z``; Bai et al. 2022).  The wing's motion is
along ``+x_g`` (leading edge first) and ``α = pitch − π/2`` tips the leading
edge up by ``pitch`` above the rotation plane, so a positive pitch gives a
positive geometric angle of attack and lift along ``+z_s``.

The motion is smooth (no stroke reversal): the trapezoid rule averages it.
"""

from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp

from flapjax.kinematics.base import AbstractKinematics


class RevolvingKinematics(AbstractKinematics):
    """Steady revolution at fixed blade pitch; no deviation."""

    param_names: ClassVar[tuple[str, ...]] = ("pitch", "frequency")
    reversal_phases: ClassVar[tuple[float, ...] | None] = None

    def angles(self, phase, params):
        pitch = params[0]
        phi = 2.0 * jnp.pi * phase
        return jnp.stack([phi, 0.0 * phi, pitch - 0.5 * jnp.pi + 0.0 * phi])

    def frequency(self, params):
        return params[1]
