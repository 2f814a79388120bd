"""Per-segment aerodynamic loads of the bat: force, application point and couple, both wings.

:func:`segment_loads` evaluates, for every segment surface and both wings, the
same first-member formula the generic wrench uses
(:func:`flapjax.aero.blade_element.segment_loads`, a frame per strip), and returns the
force at the segment's quarter-chord point and the couple about that point,
all in B.  The right wing is the first-member formula evaluated in the paired
world (mirrored body velocity and rate, second-side parameters) and mapped
back (points and forces ``M v``, couples ``−M m``), exactly as
:func:`flapjax.aero.wrench.both_members` does, so the loads sum, about the
body origin, to :func:`flapjax.aero.wrench.wrench` (a test checks it).
"""

from __future__ import annotations

import jax.numpy as jnp

from flapjax.aero.blade_element import segment_loads as segment_strip_loads
from flapjax.aero.wrench import body_motion_s, paired_state
from flapjax.frames import MIRROR, PAIR_PHASE
from flapjax.kinematics.segments import SegmentKinematics


def _member_loads(surface, motion, v_b, w_b):
    """One member's ``(points_b, forces_b, couples_b)`` ``(N, 3)``, the first-member formula."""
    p_s, f_s, c_s = segment_strip_loads(surface.planform, surface.aero, motion,
                                        *body_motion_s(surface, v_b, w_b))
    r = surface.R_bs
    return surface.hinge_b[None] + (r @ p_s).T, (r @ f_s).T, (r @ c_s).T


def segment_loads(vehicle, t, u, v_b=None, w_b=None):
    """``(points_b, forces_b, moments_b)``, each ``(2, N, 3)`` (left, right; root to tip), SI.

    ``moments_b`` are couples about each segment's point; the body wrench about
    the origin is ``Σ forces`` and ``Σ (points × forces + moments)``.  The bat's
    wing is the vehicle's one surface (mirror-paired).
    """
    v_b = jnp.zeros(3) if v_b is None else jnp.asarray(v_b, dtype=float)
    w_b = jnp.zeros(3) if w_b is None else jnp.asarray(w_b, dtype=float)
    u = jnp.asarray(u, dtype=float)
    s = vehicle.surface
    if s.pairing != "mirror" or not isinstance(s.kinematics, SegmentKinematics):
        raise ValueError(f"segment_loads needs one mirror-paired surface of articulated "
                         f"segments; {vehicle.name} has {s.name} ({s.pairing})")
    p_first, p_second = vehicle.controls.wing_params(u)
    lag = PAIR_PHASE[s.pairing] * vehicle.period(u)
    left = _member_loads(s, s.kinematics.motion_at_time(t, s.take(p_first)), v_b, w_b)
    mv, mw = paired_state(s.pairing, v_b, w_b)
    p, f, m = _member_loads(s, s.kinematics.motion_at_time(t + lag, s.take(p_second)), mv, mw)
    mirror = jnp.asarray(MIRROR)
    right = (p @ mirror, f @ mirror, -(m @ mirror))
    return tuple(jnp.stack([a, b]) for a, b in zip(left, right, strict=True))


def loads_wrench(points_b, forces_b, moments_b):
    """The wrench (6,) about the body origin of :func:`segment_loads`' output."""
    f = jnp.sum(forces_b, axis=(0, 1))
    m = jnp.sum(jnp.cross(points_b, forces_b) + moments_b, axis=(0, 1))
    return jnp.concatenate([f, m])
