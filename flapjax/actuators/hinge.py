"""A passive torsional hinge: a spring and a damper, no drive.

``τ = −k (q − q_rest) − c q̇`` (N·m), with ``q_rest`` read from the control
map (for the hawkmoth's feathering hinge, the input ``alpha0``).  The hinge's
coordinate is a mechanical degree of freedom of the wing
(:class:`~flapjax.actuators.base.AbstractInertialActuator`): its acceleration
follows from the air load, the wing's inertia and the body's motion (cf.
Whitney & Wood 2010 for the RoboBee's flexure; Ishihara et al. 2009 for
insects).
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp

from flapjax.actuators.base import AbstractInertialActuator


class PassiveHinge(AbstractInertialActuator):
    """Torsional spring ``stiffness`` (N·m/rad) and damper ``damping`` (N·m·s/rad)."""

    stiffness: jnp.ndarray
    damping: jnp.ndarray
    surface: int = eqx.field(static=True)
    coordinate: str = eqx.field(static=True)
    params: tuple[int, int] | None = eqx.field(static=True)  # slice: (rest angle,)

    state_names: ClassVar[tuple[str, ...]] = ("angle", "rate")

    def rest_angle(self, command):
        return command[0] if command.shape[0] else jnp.zeros(())

    def generalized_force(self, t, z, command):
        return -self.stiffness * (z[0] - self.rest_angle(command)) - self.damping * z[1]

    def initial_state(self, params):
        rest = self.rest_angle(params)
        return jnp.stack([rest, jnp.zeros_like(rest)])


class FollowingHinge(PassiveHinge):
    """A passive hinge whose rest angle follows the surface's own prescribed angle.

    ``q_rest(t)`` is the angle that ``kinematics`` (the surface's family) gives its
    coordinate at ``t`` from the side's whole parameter vector (``params`` must span it):
    a rigid flip becomes the rest of a torsional spring, the reduced flexible wing whose
    pitch lags, overshoots or resonates as the wingbeat frequency nears the spring's
    natural frequency ``√(k / I)``.
    """

    kinematics: eqx.Module = None

    def command(self, t, params):
        phase = t * self.kinematics.frequency(params)
        return self.kinematics.angles(phase, params)[self.index][None]
