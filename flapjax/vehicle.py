"""A vehicle is an assembly of parts: a body, lifting surfaces, actuators, thrusters, controls.

:class:`Surface`
    one lifting surface and how its partner is made: planform strips
    (:class:`~flapjax.geometry.planform.Wing`), hinge point ``hinge_b`` and
    stroke-plane frame ``R_bs`` on the body, a kinematics family, an aero
    model, its mass (a thin plate spread over the strips,
    :func:`flapjax.dynamics.wings.wing_mass_properties`) and its ``pairing``:
    ``"mirror"`` (the second member is the mirror image about the body x–z
    plane, flappers), ``"rotor"`` (turned by π about body z) or ``"none"``.
    The surface's parameters are the slice ``params`` of the per-side
    parameter vector of the control map.
:class:`Vehicle`
    the body (total mass, inertia about the CoM, hover attitude), a tuple of
    surfaces, optional actuators (:mod:`flapjax.actuators`: parts with their
    own states that drive a surface coordinate), an optional thruster
    (:class:`AbstractThruster`), the :class:`~flapjax.controls.ControlSpace`
    and static metadata :class:`~flapjax.metadata.VehicleInfo`.

The control map gives one parameter vector per side,
``p_first = A_left u + b_left`` and ``p_second = A_right u + b_right``: the
concatenation of every surface's kinematic parameters (and actuator command
parameters), each part reading its own slice.  All surfaces share the
wingbeat frequency of the first.

Every array leaf is differentiable (``vmap`` over a batch of vehicles works for
design sweeps); names, switches, slices and the strip count are static.

Units: SI throughout (kg, m, kg·m², rad).  ``hinge_b`` is the first member's
hinge relative to the centre of mass in B; ``R_bs`` its stroke-plane frame;
``attitude_wb`` the body attitude in hover (``R_wb``), used where gravity
enters (trim, linearisation).  ``inertia_b`` and the CoM count every surface
as a point mass at its hinge (:mod:`flapjax.dynamics.wings`).
"""

from __future__ import annotations

import abc
import dataclasses

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax.aero.blade_element import AeroModel
from flapjax.arrays import host
from flapjax.controls import ControlSpace, check_controls
from flapjax.geometry.planform import Wing
from flapjax.kinematics.base import AbstractKinematics
from flapjax.metadata import Origin, VehicleInfo

GRAVITY = 9.81  # m/s²
PAIRINGS = ("mirror", "rotor", "none")


#: why an articulated surface refuses ``AeroModel(added_mass=True)``
ARTICULATED_ADDED_MASS = (
    "added_mass=True is not available for articulated segments (the reduced-order segment "
    "model has translational and rotational forces only); build its AeroModel with "
    "added_mass=False")


class Surface(eqx.Module):
    """One lifting surface (first member) and how its partner is made; SI units."""

    planform: Wing
    hinge_b: jnp.ndarray  # (3,) hinge relative to the CoM, B, m
    R_bs: jnp.ndarray  # (3, 3) stroke plane → body
    kinematics: AbstractKinematics
    aero: AeroModel
    mass: jnp.ndarray  # kg, each member
    pairing: str = eqx.field(static=True, default="mirror")
    params: tuple[int, int] | None = eqx.field(static=True, default=None)  # slice of p
    name: str = eqx.field(static=True, default="wing")

    def __check_init__(self):
        if self.pairing not in PAIRINGS:
            raise ValueError(f"surface {self.name}: pairing must be one of {PAIRINGS}, "
                             f"got {self.pairing!r}")

    @property
    def paired(self) -> bool:
        return self.pairing != "none"

    def take(self, p):
        """This surface's kinematic parameters from a side's parameter vector."""
        return p if self.params is None else p[self.params[0]:self.params[1]]

    def check(self, where: str) -> None:
        self.planform.check(f"{where}.planform")
        for field in ("hinge_b", "R_bs"):
            if not np.all(np.isfinite(np.asarray(getattr(self, field)))):
                raise ValueError(f"{where}.{field} must be finite, got {getattr(self, field)}")
        mass = np.asarray(self.mass)
        if not (np.isfinite(mass) and mass >= 0):
            raise ValueError(f"{where}.mass must be finite and ≥ 0, got {mass} kg")
        rho = float(self.aero.rho)
        if not (np.isfinite(rho) and rho > 0):
            raise ValueError(f"{where}: air density rho must be positive, got {rho} kg/m^3")
        if self.kinematics.articulated and self.aero.added_mass:
            raise ValueError(f"{where}: {ARTICULATED_ADDED_MASS}")
        if self.kinematics.articulated and self.aero.unsteady is not None:
            raise ValueError(f"{where}: an unsteady aero model (unsteady="
                             f"{type(self.aero.unsteady).__name__}) is not available for "
                             "articulated segments; build its AeroModel with unsteady=None")


class AbstractThruster(eqx.Module):
    """A non-wing force generator (propellers …); wrenches (6,) in B about the CoM."""

    @abc.abstractmethod
    def wrench(self, vehicle, t, u, v_b=None, w_b=None):
        """Instantaneous wrench at time ``t`` (s) for controls ``u``."""

    @abc.abstractmethod
    def averaged_wrench(self, vehicle, u, v_b=None, w_b=None):
        """Cycle-averaged wrench for controls ``u``."""


class AbstractWingMasses(eqx.Module):
    """Articulated wing inertia: point masses (bones) that move with the wing, both members.

    A vehicle that carries one (``Vehicle.wing_masses``) is integrated in free flight
    by the Lagrangian body + wings (:mod:`flapjax.dynamics.articulated`), the wings'
    mass, centre of mass and inertia following the points at every instant.
    """

    @abc.abstractmethod
    def points(self, vehicle, t, u):
        """``(masses (2, K) kg, positions (2, K, 3) m)``: first then second member, B, relative to O."""

    @abc.abstractmethod
    def body(self, vehicle):
        """``(mass kg, CoM (3,) m, inertia about that CoM (3, 3) kg·m²)`` of the body alone, B."""


class Vehicle(eqx.Module):
    name: str = eqx.field(static=True)
    mass: jnp.ndarray  # total mass, kg
    inertia_b: jnp.ndarray  # (3, 3) about the CoM, kg·m²
    attitude_wb: jnp.ndarray  # (3, 3) hover attitude, body → world
    surfaces: tuple[Surface, ...]
    controls: ControlSpace
    actuators: tuple = ()  # flapjax.actuators.AbstractActuator parts
    thrusters: AbstractThruster | None = None
    gravity: float = GRAVITY
    wing_masses: AbstractWingMasses | None = None  # articulated wing inertia (point masses)
    origin: Origin | None = None  # the preset and physical parameters it was built from
    # static metadata: title, body axes, default trim and design inputs (flapjax.metadata)
    info: VehicleInfo = eqx.field(static=True, default=VehicleInfo())

    # --- the single-surface view (most analyses of a one-surface vehicle) --------------------

    @property
    def surface(self) -> Surface:
        """The vehicle's only surface; ``ValueError`` for a multi-surface vehicle."""
        if len(self.surfaces) != 1:
            raise ValueError(f"{self.name} has {len(self.surfaces)} surfaces "
                             f"({', '.join(s.name for s in self.surfaces)}); use vehicle.surfaces")
        return self.surfaces[0]

    wing = property(lambda self: self.surface.planform, doc="The only surface's planform.")
    kinematics = property(lambda self: self.surfaces[0].kinematics,
                          doc="The kinematics family of the first surface (it sets the frequency).")
    aero = property(lambda self: self.surface.aero, doc="The only surface's aero model.")
    hinge_b = property(lambda self: self.surface.hinge_b, doc="The only surface's hinge (B, m).")
    R_bs = property(lambda self: self.surface.R_bs, doc="The only surface's stroke plane.")
    pairing = property(lambda self: self.surface.pairing, doc="The only surface's pairing.")
    wing_mass = property(lambda self: self.surface.mass, doc="The only surface's mass (kg).")

    @property
    def body_axes(self) -> str:
        """Which body axes the wrench, inertia and hinges are expressed in."""
        return self.info.body_axes

    @property
    def weight(self):
        """Weight (N)."""
        return self.mass * self.gravity

    @property
    def reference_velocity_b(self):
        """Body velocity (m/s, B) of the preset's reference operating point; ``None``: hover,
        the body at rest (a preset flying forward, the bat, gives its flight velocity)."""
        return None

    @property
    def operating_point(self) -> str:
        """The reference operating point in words (reports and tables name it)."""
        return "hover (body at rest)"

    @property
    def reference_length(self):
        """Longest surface tip radius from its hinge (m): the length scale of moments."""
        return jnp.max(jnp.stack([s.planform.tip_radius for s in self.surfaces]))

    @property
    def unsteady(self) -> bool:
        """Whether any surface carries unsteady strip states (:mod:`flapjax.aero.unsteady`)."""
        return any(s.aero.unsteady is not None for s in self.surfaces)

    @property
    def has_states(self) -> bool:
        """Whether the vehicle has states besides the rigid body's (actuators, unsteady aero):
        its cycle averages then go through their tethered periodic steady state."""
        return bool(self.actuators) or self.unsteady

    @property
    def mirrored(self) -> bool:
        """Every surface mirror-paired and no thruster: left/right symmetry is available."""
        return self.thrusters is None and all(s.pairing == "mirror" for s in self.surfaces)

    def period(self, u):
        """Wingbeat period (s) at controls ``u`` (every surface shares the first's frequency)."""
        p_first, _ = self.controls.wing_params(u)
        first = self.surfaces[0]
        return first.kinematics.period(first.take(p_first))

    def check(self) -> Vehicle:
        """Raise ``ValueError`` naming the field for non-physical concrete values."""
        mass = np.asarray(self.mass)
        if not (np.isfinite(mass) and mass > 0):
            raise ValueError(f"{self.name}: mass must be positive and finite, got {mass} kg")
        inertia = np.asarray(self.inertia_b)
        if not np.all(np.isfinite(inertia)) or np.any(np.linalg.eigvalsh(inertia) <= 0):
            raise ValueError(f"{self.name}: inertia_b must be positive definite, got {inertia}")
        if not self.surfaces:
            raise ValueError(f"{self.name}: a vehicle needs at least one surface")
        for s in self.surfaces:
            s.check(f"{self.name}.{s.name}")
        f = 1.0 / float(self.period(self.controls.nominal))
        if not (np.isfinite(f) and f > 0):
            raise ValueError(f"{self.name}: flapping frequency must be positive, got {f} Hz")
        return self

    def check_controls(self, u, name: str | None = None) -> np.ndarray:
        """Validate a concrete control vector ``(n,)`` or grid ``(m, n)``; return it as float64.

        The control space's checks (:func:`flapjax.controls.check_controls`), then each
        surface's kinematics family checks the parameters ``u`` gives each member
        (``check_params``: e.g. the split cycle's ``|δ| < ω/2``), naming the member and row.
        """
        u = check_controls(self.controls, u, name)
        rows = u.reshape(-1, u.shape[-1])
        c = self.controls
        sides = (("first member (left)", c.A_left, c.b_left),
                 ("second member (right)", c.A_right, c.b_right))
        for side, a, b in sides:
            checked = [s for s in self.surfaces
                       if type(s.kinematics).check_params is not AbstractKinematics.check_params
                       and (s.paired or not side.startswith("second"))]
            if not checked:
                continue
            params = rows @ host(a).T + host(b)
            for s in checked:
                for k, p in enumerate(params):
                    row = "" if u.ndim == 1 else f", row {k}"
                    s.kinematics.check_params(np.asarray(s.take(p)),
                                              f"{self.name}.{s.name} {side}{row}")
        return u

    def in_body_axes(self, R_nb, body_axes: str | None = None) -> Vehicle:
        """The same physical vehicle described in new body axes N, ``v_n = R_nb v_b``.

        Inertia, hinges, stroke-plane frames and hover attitude are re-expressed;
        nothing physical moves.  ``R_nb`` must be a rotation about ``y_b`` so the
        mirror plane (body x–z) of a mirrored pair stays the mirror plane.
        """
        R = np.asarray(R_nb, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-12) or not (
            np.linalg.det(R) > 0
        ):
            raise ValueError(f"R_nb must be a proper rotation matrix (3, 3), got {R.tolist()}")
        if not np.allclose(R[1], [0.0, 1.0, 0.0], atol=1e-12):
            raise ValueError(f"R_nb must be a rotation about y_b (keeps the mirror plane), got {R.tolist()}")
        if self.thrusters is not None:
            raise ValueError(f"{self.name}: in_body_axes does not re-express thrusters")
        R = jnp.asarray(R)
        surfaces = tuple(eqx.tree_at(lambda s: (s.hinge_b, s.R_bs), s, (R @ s.hinge_b, R @ s.R_bs))
                         for s in self.surfaces)
        out = eqx.tree_at(lambda v: (v.inertia_b, v.attitude_wb, v.surfaces), self,
                          (R @ self.inertia_b @ R.T, self.attitude_wb @ R.T, surfaces))
        if body_axes is None:
            return out
        return dataclasses.replace(out, info=self.info.replace(body_axes=body_axes))

    def replace(self, **fields) -> Vehicle:
        """A copy with fields replaced (e.g. ``mass=2e-3``; ``aero=…`` of the only surface)."""
        names = list(fields)
        return eqx.tree_at(
            lambda v: [getattr(v, n) for n in names], self, [fields[n] for n in names]
        )


def as_array(x):
    return jnp.asarray(x, dtype=float)
