"""The :class:`Vehicle` pytree: body, wings, kinematics, aerodynamics, controls.

A vehicle carries one left :class:`~flapjax.geometry.planform.Wing`; the second
wing is made from it by the vehicle's ``pairing`` — the mirror image about the
body x–z plane for flappers, the blade turned by π about z for a rotor
(:mod:`flapjax.frames`).
Every array leaf is differentiable (``vmap`` over a batch of vehicles works for
design sweeps); names, switches and the strip count are static.

Units: SI throughout (kg, m, kg·m², rad).  ``hinge_b`` is the left hinge
relative to the centre of mass in B; ``R_bs`` the left stroke-plane frame;
``attitude_wb`` the body attitude in hover (``R_wb``), used where gravity
enters (trim, linearisation).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax.aero.blade_element import AeroModel
from flapjax.controls import ControlSpace
from flapjax.geometry.planform import Wing
from flapjax.kinematics.base import AbstractKinematics
from flapjax.metadata import VehicleInfo

GRAVITY = 9.81  # m/s²


class Vehicle(eqx.Module):
    name: str = eqx.field(static=True)
    mass: jnp.ndarray  # total mass, kg
    inertia_b: jnp.ndarray  # (3, 3) about the CoM, kg·m²
    hinge_b: jnp.ndarray  # (3,) left hinge relative to the CoM, m
    R_bs: jnp.ndarray  # (3, 3) left stroke plane → body
    attitude_wb: jnp.ndarray  # (3, 3) hover attitude, body → world
    wing: Wing
    kinematics: AbstractKinematics
    aero: AeroModel
    controls: ControlSpace
    wing_mass: jnp.ndarray = eqx.field(default_factory=lambda: jnp.asarray(0.0))  # kg, each
    gravity: float = GRAVITY
    # how the second wing is made from the first: "mirror" (flappers) or "rotor"
    pairing: str = eqx.field(static=True, default="mirror")
    # optional non-wing force generators (propellers …): a Module with
    # ``wrench(vehicle, t, u, v_b, w_b)`` and ``averaged_wrench(vehicle, u, v_b, w_b)``,
    # both (6,) in B about the CoM
    thrusters: eqx.Module | None = None
    # static metadata: title, body axes, default trim and design inputs (flapjax.metadata)
    info: VehicleInfo = eqx.field(static=True, default=VehicleInfo())

    @property
    def body_axes(self) -> str:
        """Which body axes the wrench, inertia and hinges are expressed in."""
        return self.info.body_axes

    @property
    def weight(self):
        """Weight (N)."""
        return self.mass * self.gravity

    def check(self) -> Vehicle:
        """Raise ``ValueError`` naming the field for non-physical concrete values."""
        mass = np.asarray(self.mass)
        if not (np.isfinite(mass) and mass > 0):
            raise ValueError(f"{self.name}: mass must be positive and finite, got {mass} kg")
        inertia = np.asarray(self.inertia_b)
        if not np.all(np.isfinite(inertia)) or np.any(np.linalg.eigvalsh(inertia) <= 0):
            raise ValueError(f"{self.name}: inertia_b must be positive definite, got {inertia}")
        if not np.all(np.isfinite(np.asarray(self.hinge_b))):
            raise ValueError(f"{self.name}: hinge_b must be finite, got {self.hinge_b}")
        rho = float(self.aero.rho)
        if not (np.isfinite(rho) and rho > 0):
            raise ValueError(f"{self.name}: air density rho must be positive, got {rho} kg/m^3")
        self.wing.check(f"{self.name}.wing")
        p_left, _ = self.controls.wing_params(self.controls.nominal)
        f = float(self.kinematics.frequency(p_left))
        if not (np.isfinite(f) and f > 0):
            raise ValueError(f"{self.name}: flapping frequency must be positive, got {f} Hz")
        return self

    def in_body_axes(self, R_nb, body_axes: str | None = None) -> Vehicle:
        """The same physical vehicle described in new body axes N, ``v_n = R_nb v_b``.

        Inertia, hinge, stroke-plane frame and hover attitude are re-expressed;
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
        out = self.replace(
            inertia_b=R @ self.inertia_b @ R.T, hinge_b=R @ self.hinge_b, R_bs=R @ self.R_bs,
            attitude_wb=self.attitude_wb @ R.T,
        )
        if body_axes is None:
            return out
        import dataclasses

        return dataclasses.replace(out, info=self.info.replace(body_axes=body_axes))

    def replace(self, **fields) -> Vehicle:
        """A copy with top-level fields replaced (e.g. ``mass=2e-3``)."""
        names = list(fields)
        return eqx.tree_at(
            lambda v: [getattr(v, n) for n in names], self, [fields[n] for n in names]
        )


def as_array(x):
    return jnp.asarray(x, dtype=float)
