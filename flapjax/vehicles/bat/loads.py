"""Per-segment aerodynamic loads of the bat: force, application point and couple, both wings.

:func:`segment_loads` evaluates, for every segment surface and both wings, the
same first-member formula the generic wrench uses
(:func:`flapjax.aero.wrench.stroke_wrench`, strip path), and returns the
force at the segment's quarter-chord point and the couple about that point,
all in B.  The right wing is the first-member formula evaluated in the paired
world (mirrored body velocity and rate, second-side parameters) and mapped
back (points and forces ``M v``, couples ``−M m``), exactly as
:func:`flapjax.aero.wrench.both_members` does, so the loads sum, about the
body origin, to :func:`flapjax.aero.wrench.wrench` (a test checks it).
"""

from __future__ import annotations

import jax.numpy as jnp

from flapjax.aero.wrench import paired_state, stroke_wrench
from flapjax.frames import MIRROR, PAIR_PHASE


def _member_loads(surface, motion, v_b, w_b):
    """One member's ``(point_b, force_b, couple_b)``, the first-member formula."""
    w_s = stroke_wrench(surface, motion, v_b, w_b)  # about the hinge, S
    d_s = motion.translation_s
    f_s, m_s = w_s[:3], w_s[3:] - jnp.cross(d_s, w_s[:3])  # couple about the segment point
    return surface.hinge_b + surface.R_bs @ d_s, surface.R_bs @ f_s, surface.R_bs @ m_s


def segment_loads(vehicle, t, u, v_b=None, w_b=None):
    """``(points_b, forces_b, moments_b)``, each ``(2, N, 3)`` (left, right; root to tip), SI.

    ``moments_b`` are couples about each segment's point; the body wrench about
    the origin is ``Σ forces`` and ``Σ (points × forces + moments)``.
    """
    v_b = jnp.zeros(3) if v_b is None else jnp.asarray(v_b, dtype=float)
    w_b = jnp.zeros(3) if w_b is None else jnp.asarray(w_b, dtype=float)
    u = jnp.asarray(u, dtype=float)
    p_first, p_second = vehicle.controls.wing_params(u)
    frequency = 1.0 / vehicle.period(u)
    mirror = jnp.asarray(MIRROR)
    sides = ([], [])
    for s in vehicle.surfaces:
        if s.pairing != "mirror":
            raise ValueError(f"segment_loads needs mirror-paired surfaces; {s.name} is {s.pairing!r}")
        left = _member_loads(s, s.kinematics.motion_at_time(t, s.take(p_first)), v_b, w_b)
        mv, mw = paired_state(s.pairing, v_b, w_b)
        lag = PAIR_PHASE[s.pairing] / frequency
        p, f, m = _member_loads(s, s.kinematics.motion_at_time(t + lag, s.take(p_second)), mv, mw)
        sides[0].append(left)
        sides[1].append((mirror @ p, mirror @ f, -(mirror @ m)))
    out = [jnp.stack([jnp.stack([x[k] for x in side]) for side in sides]) for k in range(3)]
    return tuple(out)


def loads_wrench(points_b, forces_b, moments_b):
    """The wrench (6,) about the body origin of :func:`segment_loads`' output."""
    f = jnp.sum(forces_b, axis=(0, 1))
    m = jnp.sum(jnp.cross(points_b, forces_b) + moments_b, axis=(0, 1))
    return jnp.concatenate([f, m])
