"""Aerodynamic wrench of every surface (both members) about the CoM, in B.

Per sample, each wing's forces are summed in its wing frame G and rotated into
its stroke-plane frame S (elementwise, no batched matrix products); the
stroke plane is fixed to the body, so the move to B about the CoM,

    F_b = R_bs F_s,   M_b = h_b × F_b + R_bs M_s^hinge,

is linear and is applied once, after any averaging.

Each surface's first member (the left wing) is evaluated directly; the
second is the first-member formula evaluated in the paired world (body
velocity and rate mapped by the surface's pairing, second-side parameters,
lagged by ``PAIR_PHASE``), then mapped back (:mod:`flapjax.frames`, "Wing
pairs"), so left/right symmetry is exact to round-off for any body state.
:func:`both_members` is that assembly, written once: averages, their
derivatives and the free-flight field all go through it (:func:`member_sum` where
a side sees its member only through data: the two members then are one ``vmap``ped
evaluation, and a compiled program holds the formula once).  A vehicle's optional
``thrusters`` (propellers and other non-wing force generators) add their own
wrench.  ``v_b``/``w_b`` ``None`` means the body is at rest; then the
exact factorised span integral is used (unless the aero model has an inflow
model, whose induced velocity differs from strip to strip), otherwise every
strip is evaluated.  A motion with a frame per strip (articulated segments,
``WingMotion.translation_s`` set) goes through
:func:`flapjax.aero.blade_element.segment_loads`, each strip about its own
moving point, summed about the hinge.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from flapjax.aero.blade_element import (
    factorised_forces,
    segment_loads,
    strip_forces,
    unsteady_equilibrium,
    unsteady_states_rate,
)
from flapjax.frames import PAIR_PHASE, pair_pseudovector, pair_vector, pair_wrench


def _rotate(r, v):
    """``r @ v`` for one 3 × 3 matrix, written elementwise (vmaps to plain arithmetic)."""
    return r[:, 0] * v[0] + r[:, 1] * v[1] + r[:, 2] * v[2]


def _rotate_chordwise(r, v):
    """``r @ v`` for a wing-frame force, whose spanwise component ``v[1]`` is zero."""
    return r[:, 0] * v[0] + r[:, 2] * v[2]


def stroke_wrench(surface, motion, v_b=None, w_b=None, aero_state=None):
    """One sample: ``(F_s, M_s)`` of the first-member formula, S frame, moment about the hinge.

    ``aero_state``: the member's unsteady strip states (n, size) where the surface's
    aero model is unsteady (``None``: their steady values); such a surface always
    takes the strip path (the states differ from strip to strip).
    """
    if motion.translation_s is not None:  # articulated segments: a frame per strip
        points, forces, couples = segment_loads(
            surface.planform, surface.aero, motion, *body_motion_s(surface, v_b, w_b))
        moment = jnp.sum(jnp.cross(points, forces, axis=0) + couples, axis=1)
        return jnp.concatenate([jnp.sum(forces, axis=1), moment])
    if (v_b is None and w_b is None and surface.aero.inflow is None
            and surface.aero.unsteady is None):
        f_g, m_g = factorised_forces(surface.planform, surface.aero, motion)
    else:
        f_g, m_g = strip_forces(surface.planform, surface.aero, motion,
                                *body_motion_s(surface, v_b, w_b), aero_state)
    return jnp.concatenate([_rotate_chordwise(motion.R_sg, f_g), _rotate(motion.R_sg, m_g)])


def aero_state_rate(surface, motion, aero_state, v_b=None, w_b=None):
    """``ẋ`` (n, size) of the member's unsteady strip states, first-member formula."""
    return unsteady_states_rate(surface.planform, surface.aero, motion,
                                *body_motion_s(surface, v_b, w_b), aero_state)


def aero_state_equilibrium(surface, motion, v_b=None, w_b=None):
    """The member's unsteady strip states of steady motion (n, size), first-member formula."""
    return unsteady_equilibrium(surface.planform, surface.aero, motion,
                                *body_motion_s(surface, v_b, w_b))


def body_motion_s(surface, v_b=None, w_b=None):
    """``(hinge_v_s, w_s)``: the hinge's velocity from the body's motion and the body rate, in S."""
    v_b = jnp.zeros(3) if v_b is None else v_b
    w_b = jnp.zeros(3) if w_b is None else w_b
    return surface.R_bs.T @ (v_b + jnp.cross(w_b, surface.hinge_b)), surface.R_bs.T @ w_b


def to_body(surface, w_s):
    """Stroke-plane wrench about the hinge (…, 6) → body wrench about the CoM (…, 6)."""
    f_b = w_s[..., :3] @ surface.R_bs.T
    m_b = jnp.cross(surface.hinge_b, f_b) + w_s[..., 3:] @ surface.R_bs.T
    return jnp.concatenate([f_b, m_b], axis=-1)


def paired_state(pairing, v_b, w_b):
    """Body velocity and rate as the second member's formula sees them."""
    mv = None if v_b is None else pair_vector(pairing, v_b)
    mw = None if w_b is None else pair_pseudovector(pairing, w_b)
    return mv, mw


def both_members(surface, side, v_b=None, w_b=None):
    """Sum over a surface's members of ``side(member, lag, v_b, w_b)`` (…, 6), in B.

    ``side`` evaluates the first-member formula for member 0 or 1 with a phase
    lag (cycles) and the body state as that member sees it; the second
    member's result is mapped back by the pairing.
    """
    first = side(0, 0.0, v_b, w_b)
    if not surface.paired:
        return first
    second = side(1, PAIR_PHASE[surface.pairing], *paired_state(surface.pairing, v_b, w_b))
    return first + pair_wrench(surface.pairing, second)


def stack_members(*trees):
    """Pytrees of one structure (one per member) stacked along a new leading axis."""
    return jax.tree_util.tree_map(lambda *x: jnp.stack(x), *trees)


def member_sum(surface, fn, data, v_b=None, w_b=None):
    """:func:`both_members` for a side ``fn(data[member], v_b, w_b)`` that sees its member
    only through ``data[member]`` (a motion, unsteady states …): the two members are one
    ``vmap``ped evaluation, so the program holds the formula once, not twice."""
    if not surface.paired:
        return fn(data[0], v_b, w_b)
    v2, w2 = paired_state(surface.pairing, v_b, w_b)
    out = jax.vmap(fn)(stack_members(data[0], data[1]), stack_members(v_b, v2),
                       stack_members(w_b, w2))
    return out[0] + pair_wrench(surface.pairing, out[1])


def surface_wrench(surface, t, params, frequency, v_b=None, w_b=None):
    """Instantaneous wrench of one surface's two members at time ``t`` (s), B about the CoM.

    ``params``: the two members' kinematic parameters; ``frequency`` (Hz) the
    vehicle's wingbeat frequency (sets the pairing lag in time).
    """

    def side(member, lag, vb, wb):
        motion = surface.kinematics.motion_at_time(t + lag / frequency, params[member])
        return to_body(surface, stroke_wrench(surface, motion, vb, wb))

    return both_members(surface, side, v_b, w_b)


def wrench(vehicle, t, u, v_b=None, w_b=None):
    """Instantaneous wrench of every surface (and thrusters) at time ``t`` (s) for controls ``u``."""
    p_first, p_second = vehicle.controls.wing_params(u)
    frequency = 1.0 / vehicle.period(u)
    total = sum(surface_wrench(s, t, (s.take(p_first), s.take(p_second)), frequency, v_b, w_b)
                for s in vehicle.surfaces)
    if vehicle.thrusters is not None:
        total = total + vehicle.thrusters.wrench(vehicle, t, u, v_b, w_b)
    return total


def wrench_history(vehicle, times, u, v_b=None, w_b=None):
    """:func:`wrench` at each of ``times``; shape ``(len(times), 6)``."""
    return jax.vmap(lambda t: wrench(vehicle, t, u, v_b, w_b))(times)
