"""A second-order actuator filtering a sinusoidal command (a piezo stroke actuator).

Command (rad) from the actuator's parameters ``(amplitude, bias, frequency, phase)``::

    q_cmd(t) = amplitude sin(2π f t + phase) + bias,

and the coordinate follows the filter (natural frequency ``omega_n`` rad/s,
damping ratio ``zeta``, static gain ``gain``)::

    q̈ = ω_n² (gain q_cmd − q) − 2 ζ ω_n q̇,

states ``z = (q, q̇)`` (rad, rad/s).  A kinematic actuator: the wing's loads do
not act back on it (the drive is stiff beside them).  Its periodic response is
``gain |H| amplitude sin(2π f t + phase + ∠H) + gain bias`` with
``H = ω_n² / (ω_n² − ω² + 2 i ζ ω_n ω)``, ``ω = 2π f`` (:meth:`SecondOrderActuator.response`).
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
    params: tuple[int, int] | None = eqx.field(static=True)  # slice: (amplitude, bias, f, phase)

    state_names: ClassVar[tuple[str, ...]] = ("angle", "rate")
    inertial: ClassVar[bool] = False

    def command(self, t, params):
        amplitude, bias, frequency, phase = params[0], params[1], params[2], params[3]
        return amplitude * jnp.sin(2.0 * jnp.pi * frequency * t + phase) + bias

    def response(self, frequency):
        """``(gain |H|, ∠H)`` of the periodic response at ``frequency`` (Hz)."""
        w, wn = 2.0 * jnp.pi * frequency, self.omega_n
        h = wn * wn / (wn * wn - w * w + 2j * self.zeta * wn * w)
        return self.gain * jnp.abs(h), jnp.angle(h)

    def field(self, t, z, command, load=None):
        w = self.omega_n
        return jnp.stack([z[1], w * w * (self.gain * command - z[0]) - 2.0 * self.zeta * w * z[1]])

    def initial_state(self, params):
        return jnp.stack([params[1], jnp.zeros_like(params[1])])
