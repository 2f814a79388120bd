"""The bat's time-varying wing inertia: bone point masses that follow the segments.

:func:`wing_points` gives one wing's bone point masses and their positions in B
at time ``t`` (the left wing's segment poses; the right wing is their mirror
image, ``y → −y``; :class:`BoneMasses` is the vehicle's part
``wing_masses`` that the free flight reads); :func:`wing_mass_properties` the wing's mass, centre of
mass, inertia tensor about it and principal axes at that instant
(:func:`flapjax.geometry.point_masses.point_mass_properties`).  Both are
traceable in ``t``, the controls and the vehicle's leaves (``jax.jvp`` in ``t``
gives the points' velocities).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from flapjax.frames import MIRROR
from flapjax.geometry.point_masses import point_mass_properties
from flapjax.vehicle import AbstractWingMasses

SIDES = ("left", "right")


class BoneMasses(AbstractWingMasses):
    """The bat's bones: ``masses (K,)`` kg of one wing, one per segment, and the trunk.

    Bone ``k`` sits at its segment's quarter-chord point plus ``offset_g[k]``
    in the segment's frame G (``x_g`` towards the leading edge); the right
    wing's are the mirror images.  ``body_mass`` (kg) and ``body_inertia``
    (3, 3, kg·m², about the trunk's CoM at the body origin) are the trunk alone.
    """

    masses: jnp.ndarray
    offset_g: jnp.ndarray  # (K, 3) m
    body_mass: jnp.ndarray
    body_inertia: jnp.ndarray

    def points(self, vehicle, t, u):
        """``(masses (2, K), positions_b (2, K, 3))``: left then right wing, B, about the origin."""
        sides = [wing_points(vehicle, t, u, side) for side in SIDES]
        return jnp.stack([m for m, _ in sides]), jnp.stack([x for _, x in sides])

    def body(self, vehicle):
        return self.body_mass, jnp.zeros(3), self.body_inertia


def _side(side: str) -> int:
    if side not in SIDES:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return SIDES.index(side)


def segment_frames(vehicle, t, u, side: str = "left"):
    """Per segment ``(points_b (N, 3), R_bg (N, 3, 3))``: quarter-chord points and orientations in B."""
    params = vehicle.controls.wing_params(jnp.asarray(u, dtype=float))[_side(side)]
    s = vehicle.surfaces[0]
    m = s.kinematics.motion_at_time(t, s.take(params))
    points = s.hinge_b[None] + (s.R_bs @ m.translation_s).T  # (N, 3)
    frames = jnp.einsum("ij,jkn->nik", s.R_bs, m.R_sg)  # (N, 3, 3) R_bg per segment
    if side == "right":
        mirror = jnp.asarray(MIRROR)
        points, frames = points @ mirror, mirror @ frames @ mirror
    return points, frames


def wing_points(vehicle, t, u, side: str = "left"):
    """``(masses (K,) kg, positions_b (K, 3) m)``: one wing's bones at time ``t`` (s)."""
    points, frames = segment_frames(vehicle, t, u, side)
    offset = vehicle.wing_masses.offset_g
    if side == "right":  # the mirror image of the left wing's bone offsets
        offset = offset @ jnp.asarray(MIRROR)
    positions = points + jnp.einsum("kij,kj->ki", frames, offset)
    return vehicle.wing_masses.masses, positions


def wing_point_velocities(vehicle, t, u, side: str = "left"):
    """``(masses, positions_b, velocities_b)`` of one wing's bones at ``t`` (``jax.jvp`` in t)."""
    def pos(tt):
        return wing_points(vehicle, tt, u, side)[1]

    x, v = jax.jvp(pos, (jnp.asarray(t, dtype=float),), (jnp.ones(()),))
    return vehicle.wing_masses.masses, x, v


def wing_mass_properties(vehicle, t, u, side: str = "left"):
    """One wing's :class:`~flapjax.geometry.point_masses.MassProperties` at time ``t``, in B."""
    return point_mass_properties(*wing_points(vehicle, t, u, side))
