"""Free-flight vector field of a flapping vehicle: ``ẏ = f(t, y, u)`` for diffrax.

Stages, in order (each a small function of explicit inputs)::

    surface motions (prescribed kinematics; actuator states where parts drive them)
      → aerodynamic wrench (blade elements, body velocity and rate, all strips)
      → gravity at the system centre of mass
      → mass terms of body + wings → Newton–Euler solve (:mod:`flapjax.dynamics.wings`)
      → position / quaternion kinematics (:mod:`flapjax.dynamics.rigid_body`)

State layout: :mod:`flapjax.dynamics.rigid_body` (13 rigid states, SI, B/W
frames), then the actuators' states (:mod:`flapjax.dynamics.coupled`).  A
vehicle without actuators takes the prescribed-motion path: one 6 × 6 solve.
With actuators, the body's accelerations and those of every inertial
coordinate (a passive hinge) are solved together, so a hinge feels the body's
rotation and acceleration.

Switches (static): ``wing_inertia`` (distributed moving wings, else wings lumped
at the hinges), ``aerodynamics``, ``gravity``, ``body_airflow`` (the body's velocity
and rate in the strips' airflow; off, the wings see only their own motion, as a
model ``L = k φ̇²`` assumes).  ``FlightDynamics`` is called as
``dyn(t, y, u)``, the ``(t, y, args)`` signature of a diffrax ``ODETerm``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax.aero.wrench import member_sum, stroke_wrench, to_body
from flapjax.dynamics import coupled, wings
from flapjax.dynamics import rigid_body as rb
from flapjax.frames import rotmat_to_quat


class FlightDynamics(eqx.Module):
    """Body + wings in free flight; ``__call__(t, y, u) -> ẏ``."""

    vehicle: eqx.Module
    wing_inertia: bool = eqx.field(static=True, default=True)
    aerodynamics: bool = eqx.field(static=True, default=True)
    gravity: bool = eqx.field(static=True, default=True)
    body_airflow: bool = eqx.field(static=True, default=True)

    @property
    def n_z(self) -> int:
        """Actuator states (all actuators, all members), then unsteady aero states."""
        return coupled.state_size(self.vehicle)

    @property
    def size(self) -> int:
        return rb.RIGID_SIZE + self.n_z

    @property
    def state_names(self) -> tuple[str, ...]:
        return rb.RIGID_NAMES + coupled.state_names(self.vehicle)

    def period(self, u):
        return self.vehicle.period(u)

    def motions(self, t, y, u, slots=None, qdd=None):
        """Every surface's members' motion relative to the body (first-member formula each)."""
        veh = self.vehicle
        if not veh.actuators:
            return wings.prescribed_motions(veh, t, u)
        return tuple(tuple(m for m, _ in pair)
                     for pair in coupled.member_motions(veh, t, u, slots, qdd))

    def aero_wrench(self, t, y, u, motions):
        """Aerodynamic (+ thruster) wrench (6,), B about O, for the current body state."""
        veh = self.vehicle
        v, w = self.airflow(y)
        aero = coupled.aero_states(veh, y[rb.RIGID_SIZE:])
        total = jnp.zeros(6)
        for j, (surface, m) in enumerate(zip(veh.surfaces, motions, strict=True)):
            def side(data, vb, wb, s=surface):
                return to_body(s, stroke_wrench(s, data[0], vb, wb, data[1]))

            data = [(m[k], aero.get((j, k))) for k in range(len(m))]
            total = total + member_sum(surface, side, data, v, w)
        if veh.thrusters is not None:
            total = total + veh.thrusters.wrench(veh, t, u, v, w)
        return total

    def airflow(self, y):
        """Body velocity and rate as the strips see them (zero without ``body_airflow``)."""
        if not self.body_airflow:
            return jnp.zeros(3), jnp.zeros(3)
        return y[rb.VELOCITY], y[rb.OMEGA]

    def aero_rates(self, y, motions):
        """``ẋ`` of the unsteady strip states (:mod:`flapjax.aero.unsteady`); empty if none."""
        if not coupled.aero_layout(self.vehicle):
            return jnp.zeros(0)
        return coupled.aero_rates(self.vehicle, motions, y[rb.RIGID_SIZE:], *self.airflow(y))

    def with_steady_aero(self, t, y, u):
        """``y`` with its unsteady strip states replaced by their steady-motion values for the
        body state and wing motion at ``t`` (no actuators: prescribed motions)."""
        veh = self.vehicle
        if not coupled.aero_layout(veh):
            return y
        if veh.actuators:
            raise ValueError(f"{veh.name}: steady aero states of a vehicle with actuators need the "
                             "actuators' periodic steady state (flapjax.analysis.steady_state)")
        y = y[:rb.RIGID_SIZE + coupled.actuator_size(veh)]
        x = coupled.aero_equilibrium(veh, self.motions(t, y, u), *self.airflow(y))
        return jnp.concatenate([y, x])

    def external_wrench(self, t, y, u, motions, mo):
        """Aerodynamics plus gravity (at the system CoM), B about O."""
        total = jnp.zeros(6)
        if self.aerodynamics:
            total = total + self.aero_wrench(t, y, u, motions)
        if self.gravity:
            g_b = self.gravity_b(y)
            total = total + jnp.concatenate([mo.mass * g_b, jnp.cross(mo.S, g_b)])
        return total

    def gravity_b(self, y):
        g = self.vehicle.gravity if self.gravity else 0.0
        return rb.rotation(y[rb.QUAT]).T @ jnp.array([0.0, 0.0, -g])

    def momentum_terms(self, t, y, u):
        if self.vehicle.actuators:
            slots, qdd, _ = self._coupled(t, y, u)
            motions = self.motions(t, y, u, slots, qdd)
        else:
            motions = self.motions(t, y, u)
        return motions, wings.system_momentum(self.vehicle, motions, self.wing_inertia)

    def _residual(self, t, y, u, slots, qdd, dv, dw):
        """Newton–Euler and inertial-coordinate residuals at given accelerations."""
        veh = self.vehicle
        v, w = y[rb.VELOCITY], y[rb.OMEGA]
        full = coupled.member_motions(veh, t, u, slots, qdd)
        motions = tuple(tuple(m for m, _ in pair) for pair in full)
        mo = wings.system_momentum(veh, motions, self.wing_inertia)
        ext = self.external_wrench(t, y, u, motions, mo)
        body = wings.newton_euler_residual(mo, v, w, dv, dw, ext[:3], ext[3:])
        rows = coupled.slot_rows(veh, t, u, slots, qdd, full, v, w, dv, dw, self.gravity_b(y),
                                 coupled.aero_states(veh, y[rb.RIGID_SIZE:]))
        return jnp.concatenate([body, rows])

    def _coupled(self, t, y, u):
        """``(slots, q̈ per slot, (v̇, ω̇))`` from one affine solve (:mod:`flapjax.dynamics.coupled`)."""
        slots = coupled.commands(self.vehicle, t, u, y[rb.RIGID_SIZE:])
        qdd = coupled.kinematic_accelerations(t, slots)
        idx = coupled.inertial_slots(slots)

        def residual(x):
            return self._residual(t, y, u, slots, coupled.with_slots(qdd, idx, x[6:]), x[:3], x[3:6])

        x = coupled.solve_affine(residual, 6 + len(idx))
        return slots, coupled.with_slots(qdd, idx, x[6:]), (x[:3], x[3:6])

    def __call__(self, t, y, u):
        dp, dq = rb.kinematics(y)
        if self.vehicle.actuators:
            slots, qdd, (dv, dw) = self._coupled(t, y, u)
            dz = coupled.slot_rates(t, slots, qdd)
            motions = self.motions(t, y, u, slots, qdd) if coupled.aero_layout(self.vehicle) else ()
        else:
            motions, mo = self.momentum_terms(t, y, u)
            ext = self.external_wrench(t, y, u, motions, mo)
            dv, dw = wings.accelerations(mo, y[rb.VELOCITY], y[rb.OMEGA], ext[:3], ext[3:])
            dz = jnp.zeros(0)
        return jnp.concatenate([dp, dq, dv, dw, dz, self.aero_rates(y, motions)])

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
        z = jnp.zeros(self.n_z) if z0 is None else jnp.asarray(z0, float)
        return jnp.concatenate([y, z])


def flight_dynamics(vehicle, *, wing_inertia=True, aerodynamics=True, gravity=True):
    """:class:`FlightDynamics` of ``vehicle`` with the given switches."""
    return FlightDynamics(vehicle, bool(wing_inertia), bool(aerodynamics), bool(gravity))
