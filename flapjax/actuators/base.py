"""The actuator interface: states, an ODE ``field(t, z, command, load)``, and what it drives.

An actuator is attached to surface ``surface`` (index into ``vehicle.surfaces``)
and drives its coordinate ``coordinate`` — ``"stroke"`` φ, ``"deviation"`` θ or
``"pitch"`` α of :mod:`flapjax.frames` — in place of the surface's kinematics
family, which still gives the other two.  Each member of the surface (left and
right wing) carries its own copy of the states; the state vector ``z`` holds
the driven coordinate and its rate first, ``z = (q, q̇, …)`` (rad, rad/s).

Two kinds, declared by the class variable ``inertial``:

* ``inertial = False`` — a *kinematic* actuator: ``field`` gives ``ż`` from
  ``z`` and the command alone (a filter: the RoboBee's piezo stroke);
* ``inertial = True`` — the coordinate is a mechanical degree of freedom whose
  acceleration follows from the equations of motion (a passive hinge, a motor
  driving a linkage).  The actuator supplies the generalised force of its own
  element (:meth:`AbstractActuator.generalized_force`: spring, damper, motor
  torque); the dynamics supply :class:`Load` — the generalised force of
  everything else on that coordinate (air load, inertial reaction of the wing
  to the body's motion and to the other coordinates, gravity) with the
  coordinate's own acceleration set to zero, and the generalised inertia — and
  ``field`` is then ``q̈ = (load.force + generalized_force) / load.inertia``.
  In free flight the body's accelerations and every inertial coordinate's
  acceleration are solved together (:mod:`flapjax.dynamics.coupled`).

The command is read from the control map: ``params`` is the actuator's slice
of the per-side parameter vector, and :meth:`AbstractActuator.command` turns
it into the command signal at time ``t``.
"""

from __future__ import annotations

import abc
from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp

COORDINATES = ("stroke", "deviation", "pitch")


class Load(eqx.Module):
    """Generalised load on a driven coordinate: ``force`` (N·m) and ``inertia`` (kg·m²)."""

    force: jnp.ndarray
    inertia: jnp.ndarray


class AbstractActuator(eqx.Module):
    """A part with ODE states that drives one coordinate of one surface (module docstring)."""

    surface: eqx.AbstractVar[int]
    coordinate: eqx.AbstractVar[str]
    params: eqx.AbstractVar[tuple[int, int] | None]
    state_names: ClassVar[tuple[str, ...]]
    inertial: ClassVar[bool]

    @property
    def index(self) -> int:
        """Position of the driven coordinate in ``(φ, θ, α)``."""
        if self.coordinate not in COORDINATES:
            raise ValueError(f"{type(self).__name__}: coordinate must be one of {COORDINATES}, "
                             f"got {self.coordinate!r}")
        return COORDINATES.index(self.coordinate)

    @property
    def size(self) -> int:
        return len(self.state_names)

    def take(self, p):
        """The actuator's parameters from a side's parameter vector."""
        return p[0:0] if self.params is None else p[self.params[0]:self.params[1]]

    def command(self, t, params):
        """The command signal at time ``t`` (s) from the actuator's parameters."""
        return params

    def generalized_force(self, t, z, command):
        """The actuator's own generalised force on its coordinate (inertial actuators)."""
        raise TypeError(f"{type(self).__name__} is not inertial")

    @abc.abstractmethod
    def field(self, t, z, command, load: Load | None):
        """``ż`` at time ``t`` (s); ``load`` is ``None`` for kinematic actuators."""

    @abc.abstractmethod
    def initial_state(self, params):
        """A starting guess of ``z`` (e.g. for the periodic steady state)."""


class AbstractInertialActuator(AbstractActuator):
    """An actuator whose coordinate's acceleration comes from the equations of motion.

    States ``z = (q, q̇)``; ``field`` divides the total generalised force by the inertia.
    """

    inertial: ClassVar[bool] = True

    def field(self, t, z, command, load: Load | None):
        qdd = (load.force + self.generalized_force(t, z, command)) / load.inertia
        return jnp.stack([z[1], qdd])

    @abc.abstractmethod
    def generalized_force(self, t, z, command):
        """The actuator's own generalised force (N·m) on its coordinate."""
