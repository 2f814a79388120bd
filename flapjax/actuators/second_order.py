"""A second-order actuator filtering a sinusoidal command (a piezo stroke actuator).

Command (rad) from the actuator's parameters ``(amplitude, bias, frequency)``::

    q_cmd(t) = amplitude sin(2π f t) + bias,

and the coordinate follows the filter (natural frequency ``omega_n`` rad/s,
damping ratio ``zeta``, static gain ``gain``)::

    q̈ = ω_n² (gain q_cmd − q) − 2 ζ ω_n q̇,

states ``z = (q, q̇)`` (rad, rad/s).  A kinematic actuator: the wing's loads do
not act back on it (the drive is stiff beside them).
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp

from flapjax.actuators.base import AbstractActuator


class SecondOrderActuator(AbstractActuator):
    """``q̈ = ω_n² (gain q_cmd − q) − 2 ζ ω_n q̇`` driven by a sinusoid (module docstring)."""

    omega_n: jnp.ndarray  # rad/s
    zeta: jnp.ndarray
    gain: jnp.ndarray
    surface: int = eqx.field(static=True)
    coordinate: str = eqx.field(static=True)
    params: tuple[int, int] | None = eqx.field(static=True)  # slice: (amplitude, bias, f)

    state_names: ClassVar[tuple[str, ...]] = ("angle", "rate")
    inertial: ClassVar[bool] = False

    def command(self, t, params):
        amplitude, bias, frequency = params[0], params[1], params[2]
        return amplitude * jnp.sin(2.0 * jnp.pi * frequency * t) + bias

    def field(self, t, z, command, load=None):
        w = self.omega_n
        return jnp.stack([z[1], w * w * (self.gain * command - z[0]) - 2.0 * self.zeta * w * z[1]])

    def initial_state(self, params):
        return jnp.stack([params[1], jnp.zeros_like(params[1])])
