"""Free-flight vector field of a flapping vehicle: ``ẏ = f(t, y, u)`` for diffrax.

Stages, in order (each a small function of explicit inputs)::

    wing motions (prescribed kinematics, or wing ODE states)
      → aerodynamic wrench (blade elements, body velocity and rate, all strips)
      → gravity at the system centre of mass
      → mass terms of body + wings → Newton–Euler solve (:mod:`flapjax.dynamics.wings`)
      → position / quaternion kinematics (:mod:`flapjax.dynamics.rigid_body`)

State layout: :mod:`flapjax.dynamics.rigid_body` (13 rigid states, SI, B/W
frames), then ``2 n_z`` wing states when the kinematics family carries its own
ODE states (``state_size = n_z`` per wing; first wing, then second).  Such a
family provides ``state_field(t, z, params)`` (its ODE with the body held still)
and ``motion_from_state(t, z, params)``; in free flight its states follow that
same ODE, i.e. the body's own motion does not act back on them.

Switches (static): ``wing_inertia`` (distributed moving wings, else wings lumped
at the hinges), ``aerodynamics``, ``gravity``.  ``FlightDynamics`` is called as
``dyn(t, y, u)``, the ``(t, y, args)`` signature of a diffrax ``ODETerm``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax.aero.wrench import paired_state, stroke_wrench, to_body
from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics import wings
from flapjax.frames import PAIR_PHASE, pair_wrench, rotmat_to_quat


def wing_state_size(kinematics) -> int:
    """ODE states per wing of a kinematics family (0 for prescribed motion)."""
    return int(getattr(kinematics, "state_size", 0))


class FlightDynamics(eqx.Module):
    """Body + wings in free flight; ``__call__(t, y, u) -> ẏ``."""

    vehicle: eqx.Module
    wing_inertia: bool = eqx.field(static=True, default=True)
    aerodynamics: bool = eqx.field(static=True, default=True)
    gravity: bool = eqx.field(static=True, default=True)

    @property
    def n_z(self) -> int:
        return wing_state_size(self.vehicle.kinematics)

    @property
    def size(self) -> int:
        return rb.RIGID_SIZE + 2 * self.n_z

    @property
    def state_names(self) -> tuple[str, ...]:
        names = getattr(self.vehicle.kinematics, "state_names", None)
        names = names or tuple(f"z{i}" for i in range(self.n_z))
        return rb.RIGID_NAMES + tuple(f"{s}_{n}" for s in ("left", "right") for n in names)

    def period(self, u):
        p1, _ = self.vehicle.controls.wing_params(u)
        return self.vehicle.kinematics.period(p1)

    def _lag(self, p2):
        return PAIR_PHASE[self.vehicle.pairing] / self.vehicle.kinematics.frequency(p2)

    def motions(self, t, y, u):
        """Both wings' motion relative to the body (first-wing formula each)."""
        veh = self.vehicle
        if not self.n_z:
            return wings.prescribed_motions(veh, t, u)
        p1, p2 = veh.controls.wing_params(u)
        z1, z2 = self._wing_states(y)
        kin = veh.kinematics
        return (kin.motion_from_state(t, z1, p1),
                kin.motion_from_state(t + self._lag(p2), z2, p2))

    def _wing_states(self, y):
        n = self.n_z
        return y[rb.RIGID_SIZE:rb.RIGID_SIZE + n], y[rb.RIGID_SIZE + n:rb.RIGID_SIZE + 2 * n]

    def wing_state_rates(self, t, y, u):
        if not self.n_z:
            return jnp.zeros(0)
        p1, p2 = self.vehicle.controls.wing_params(u)
        z1, z2 = self._wing_states(y)
        kin = self.vehicle.kinematics
        return jnp.concatenate([kin.state_field(t, z1, p1),
                                kin.state_field(t + self._lag(p2), z2, p2)])

    def aero_wrench(self, t, y, u, motions):
        """Aerodynamic (+ thruster) wrench (6,), B about O, for the current body state."""
        veh = self.vehicle
        v, w = y[rb.VELOCITY], y[rb.OMEGA]
        first = to_body(veh, stroke_wrench(veh, motions[0], v, w))
        second = to_body(veh, stroke_wrench(veh, motions[1], *paired_state(veh, v, w)))
        total = first + pair_wrench(veh.pairing, second)
        if veh.thrusters is not None:
            total = total + veh.thrusters.wrench(veh, t, u, v, w)
        return total

    def external_wrench(self, t, y, u, motions, mo):
        """Aerodynamics plus gravity (at the system CoM), B about O."""
        total = jnp.zeros(6)
        if self.aerodynamics:
            total = total + self.aero_wrench(t, y, u, motions)
        if self.gravity:
            g_b = rb.rotation(y[rb.QUAT]).T @ jnp.array([0.0, 0.0, -self.vehicle.gravity])
            total = total + jnp.concatenate([mo.mass * g_b, jnp.cross(mo.S, g_b)])
        return total

    def momentum_terms(self, t, y, u):
        motions = self.motions(t, y, u)
        return motions, wings.system_momentum(self.vehicle, motions, self.wing_inertia)

    def __call__(self, t, y, u):
        motions, mo = self.momentum_terms(t, y, u)
        ext = self.external_wrench(t, y, u, motions, mo)
        dv, dw = wings.accelerations(mo, y[rb.VELOCITY], y[rb.OMEGA], ext[:3], ext[3:])
        dp, dq = rb.kinematics(y)
        return jnp.concatenate([dp, dq, dv, dw, self.wing_state_rates(t, y, u)])

    def momentum_world(self, t, y, u):
        """Total linear momentum and angular momentum about the world origin, in W."""
        _, mo = self.momentum_terms(t, y, u)
        v, w = y[rb.VELOCITY], y[rb.OMEGA]
        R = rb.rotation(y[rb.QUAT])
        p_w = R @ wings.linear_momentum(mo, v, w)
        h_w = R @ wings.angular_momentum(mo, v, w) + jnp.cross(y[rb.POSITION], p_w)
        return p_w, h_w

    def hover_state(self, z0=None):
        """Rest at the origin in the vehicle's hover attitude (wing states ``z0`` or zero)."""
        q = rotmat_to_quat(np.asarray(self.vehicle.attitude_wb))
        y = rb.rigid_state(quat_wb=q)
        z = jnp.zeros(2 * self.n_z) if z0 is None else jnp.asarray(z0, float)
        return jnp.concatenate([y, z])


def flight_dynamics(vehicle, *, wing_inertia=True, aerodynamics=True, gravity=True):
    """:class:`FlightDynamics` of ``vehicle`` with the given switches."""
    return FlightDynamics(vehicle, bool(wing_inertia), bool(aerodynamics), bool(gravity))
