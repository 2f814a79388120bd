"""Held angles: a wing whose stroke, deviation and pitch stay at set values.

Per-wing parameters ``(phi, theta, alpha, frequency)`` (rad, Hz).  The family
for a surface whose motion comes from its actuators
(:mod:`flapjax.actuators`): each driven coordinate replaces its held value by
the actuator's state, and the others stay put (e.g. the RoboBee: stroke from
the piezo actuator, pitch from the passive hinge, deviation held at
``theta``).  ``frequency`` is the wingbeat frequency the vehicle's period and
cycle averages use.
"""

from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp

from flapjax.kinematics.base import AbstractKinematics


class HeldAngles(AbstractKinematics):
    """``(φ, θ, α)`` held at the parameters; wingbeat frequency ``params[3]`` (Hz)."""

    param_names: ClassVar[tuple[str, ...]] = ("phi", "theta", "alpha", "frequency")

    def angles(self, phase, params):
        ones = jnp.ones_like(phase)
        return jnp.stack([params[0] * ones, params[1] * ones, params[2] * ones])

    def frequency(self, params):
        return params[3]
