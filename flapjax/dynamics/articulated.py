"""Any vehicle as a :class:`~flapjax.dynamics.lagrangian.Lagrangian`, and its free-flight field.

:func:`vehicle_lagrangian` builds the root body and one child per wing:

* a vehicle with ``wing_masses`` (:class:`flapjax.vehicle.AbstractWingMasses`,
  articulated wings): the body alone from ``wing_masses.body``, and one
  :class:`~flapjax.dynamics.lagrangian.PointMasses` child per member whose points
  are the part's points at time t (child frame = B at ``d = φ = 0``);
* otherwise every surface member with mass is a rigid child carried by its
  prescribed kinematics (frame G at the hinge, ``R_bg = R_bs R_sg(t)``, the
  thin-plate mass of :func:`flapjax.dynamics.wings.wing_mass_properties`); the
  body alone is :func:`flapjax.dynamics.wings.body_only`.  This is the model of
  :class:`~flapjax.dynamics.vehicle.FlightDynamics` written as a Lagrangian; the
  tests check the two give the same accelerations.

:class:`ArticulatedFlight` is the forward mode with the root free and every wing
coordinate prescribed (``d = φ = 0``, the motion in the carriers and points), in
the rigid-body state layout of :mod:`flapjax.dynamics.rigid_body`
``(p_w, quat_wb, v_b, ω_b)``: at each evaluation the attitude chart is centred on
the current attitude (``θ = 0``, ``θ̇ = ω_b``), the root accelerations
``(p̈_w, θ̈)`` come from :func:`~flapjax.dynamics.lagrangian.solve_partition`, and
``v̇_b = R_wbᵀ p̈_w − ω_b × v_b``, ``ω̇_b = θ̈``.  Aerodynamics: the vehicle's
blade-element wrench about O (:meth:`FlightDynamics.aero_wrench`), a load on
the root (only the root's rows are solved for).  Gravity: the potential.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.dynamics import lagrangian as lg
from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics import wings
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.frames import PAIR_PHASE, pair_vector, rotmat_to_quat

ROOT_FREE = (0, 1, 2, 3, 4, 5)
MEMBER_NAMES = ("left_wing", "right_wing")


def _about_com(mass, first, inertia_o):
    """``(m, c, J about c)`` from the mass, first moment and inertia about O."""
    c = first / mass
    return mass, c, inertia_o - mass * ((c @ c) * jnp.eye(3) - jnp.outer(c, c))


class WingPoints(eqx.Module):
    """``t -> (m (2, K), ρ_b (2, K, 3))``: the vehicle's articulated wing masses, both members."""

    vehicle: eqx.Module
    u: jnp.ndarray

    def __call__(self, t):
        return self.vehicle.wing_masses.points(self.vehicle, t, self.u)


class MemberPoints(eqx.Module):
    """``t -> (m (K,), ρ_b (K, 3))`` of one member of a both-members points function."""

    points: object
    member: int = eqx.field(static=True)

    def __call__(self, t):
        m, x = self.points(t)
        return m[self.member], x[self.member]


class SurfaceCarrier(eqx.Module):
    """``t -> (hinge_b (+ translation), R_bg(t))`` of one member of a surface (pairing applied)."""

    vehicle: eqx.Module
    u: jnp.ndarray
    surface: int = eqx.field(static=True)
    member: int = eqx.field(static=True)

    def __call__(self, t):
        veh = self.vehicle
        s = veh.surfaces[self.surface]
        p = veh.controls.wing_params(self.u)[self.member]
        lag = PAIR_PHASE[s.pairing] * veh.period(self.u) if self.member else 0.0
        motion = s.kinematics.motion_at_time(t + lag, s.take(p))
        r = s.hinge_b
        if getattr(motion, "translation_s", None) is not None:
            r = r + s.R_bs @ motion.translation_s
        R = s.R_bs @ motion.R_sg
        if self.member:
            P = jnp.diag(pair_vector(s.pairing, jnp.ones(3)))
            return P @ r, P @ R @ P
        return r, R


def _surface_children(vehicle, u):
    children = []
    for i, s in enumerate(vehicle.surfaces):
        wm = wings.wing_mass_properties(s.planform, s.mass)
        if not isinstance(s.mass, jax.core.Tracer) and float(s.mass) == 0.0:
            continue  # a massless surface adds no child
        _, c, J = _about_com(wm.mass, wm.first_moment_g, wm.inertia_g)
        for k in range(1 + s.paired):
            cc, JJ = c, J
            if k:
                P = jnp.diag(pair_vector(s.pairing, jnp.ones(3)))
                cc, JJ = P @ c, P @ J @ P
            name = f"{s.name}.{MEMBER_NAMES[k].split('_')[0]}"
            children.append(lg.Child(lg.RigidMass(wm.mass, cc, JJ),
                                     SurfaceCarrier(vehicle, u, i, k), name))
    return tuple(children)


def vehicle_lagrangian(vehicle, u, *, gravity: bool = True, frozen_at=None) -> lg.Lagrangian:
    """The vehicle's :class:`~flapjax.dynamics.lagrangian.Lagrangian` at controls ``u`` (see above).

    ``frozen_at``: a time t at which the model is only evaluated; its time functions
    are then their :class:`~flapjax.dynamics.lagrangian.TaylorAt` t (exact there; the
    wing points of both members are differentiated once).
    """
    u = jnp.asarray(u, float)
    g = vehicle.gravity if gravity else 0.0
    if vehicle.wing_masses is not None:
        root = lg.RigidMass(*vehicle.wing_masses.body(vehicle))
        points = WingPoints(vehicle, u)
        if frozen_at is not None:
            points = lg.TaylorAt.of(points, frozen_at)
        children = tuple(lg.Child(lg.PointMasses(MemberPoints(points, k)), None, name)
                         for k, name in enumerate(MEMBER_NAMES))
        return lg.Lagrangian(root, children, g)
    else:
        root = lg.RigidMass(*_about_com(*wings.body_only(vehicle)))
        out = lg.Lagrangian(root, _surface_children(vehicle, u), g)
    return out if frozen_at is None else out.frozen(frozen_at)


def root_coordinates(model: lg.Lagrangian, y):
    """``(model centred on y's attitude, q, q̇)`` of a rigid state ``y``; child coordinates zero."""
    model = model.centred(rb.rotation(y[rb.QUAT]))
    R, n = model.attitude_ref, model.size
    q = jnp.zeros(n).at[0:3].set(y[rb.POSITION])
    qd = jnp.zeros(n).at[0:3].set(R @ y[rb.VELOCITY]).at[3:6].set(y[rb.OMEGA])
    return model, q, qd


def free_root_rates(model: lg.Lagrangian, t, y, Q):
    """``ẏ`` (13,) of the root's rigid state, children prescribed at ``d = φ = 0``.

    ``model`` centred on ``y``'s attitude (:func:`root_coordinates`), ``Q`` the applied
    generalised forces; ``v̇_b = R_wbᵀ p̈_w − ω_b × v_b``, ``ω̇_b = θ̈`` (module docstring).
    """
    _, q, qd = root_coordinates(model, y)
    acc = lg.solve_partition(model, q, qd, jnp.zeros_like(q), t, Q, ROOT_FREE)
    R = model.attitude_ref
    dp, dq = rb.kinematics(y)
    dv = R.T @ acc[0:3] - jnp.cross(y[rb.OMEGA], y[rb.VELOCITY])
    return jnp.concatenate([dp, dq, dv, acc[3:6]])


class ArticulatedFlight(eqx.Module):
    """Body free, wings prescribed; ``__call__(t, y, u) -> ẏ`` in the rigid-body state layout."""

    vehicle: eqx.Module
    aerodynamics: bool = eqx.field(static=True, default=True)
    gravity: bool = eqx.field(static=True, default=True)

    def __check_init__(self):
        if self.vehicle.actuators:
            raise ValueError(f"{self.vehicle.name}: the Lagrangian body + wings prescribes every "
                             "wing coordinate; a vehicle with actuators uses FlightDynamics")

    n_z = 0
    size = rb.RIGID_SIZE
    state_names = rb.RIGID_NAMES

    def period(self, u):
        return self.vehicle.period(u)

    def coordinates(self, t, y, u):
        """``(model, q, q̇)`` at state ``y``: the chart centred there, the time functions frozen
        at ``t`` (:class:`~flapjax.dynamics.lagrangian.TaylorAt`), wing coordinates zero."""
        model = vehicle_lagrangian(self.vehicle, u, gravity=self.gravity, frozen_at=t)
        return root_coordinates(model, y)

    def applied(self, t, y, u, model):
        """Generalised aerodynamic force (n,): the blade-element wrench about O on the root."""
        if not self.aerodynamics:
            return jnp.zeros(model.size)
        fd = FlightDynamics(self.vehicle, True, True, self.gravity)
        w = fd.aero_wrench(t, y, u, wings.prescribed_motions(self.vehicle, t, u))
        load = lg.Load(lg.ROOT, jnp.zeros((1, 3)), w[None, :3], w[None, 3:])
        return model.load(jnp.zeros(model.size).at[0:3].set(y[rb.POSITION]), t, load)

    def __call__(self, t, y, u):
        model, q, qd = self.coordinates(t, y, u)
        return free_root_rates(model, t, y, self.applied(t, y, u, model))

    def momentum_world(self, t, y, u):
        """Total linear and angular momentum (about the world origin), W."""
        model, q, qd = self.coordinates(t, y, u)
        return model.momentum(q, qd, t)

    def hover_state(self, z0=None):
        """Rest at the origin in the vehicle's hover attitude."""
        return rb.rigid_state(quat_wb=rotmat_to_quat(np.asarray(self.vehicle.attitude_wb)))


def articulated_flight(vehicle, *, aerodynamics=True, gravity=True) -> ArticulatedFlight:
    """:class:`ArticulatedFlight` of ``vehicle`` with the given switches."""
    return ArticulatedFlight(vehicle, bool(aerodynamics), bool(gravity))
