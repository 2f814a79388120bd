"""Aerodynamic wrench of both wings about the CoM, in B.

Per sample, each wing's forces are summed in its wing frame G and rotated into
its stroke-plane frame S (elementwise, no batched matrix products); the
stroke plane is fixed to the body, so the move to B about the CoM,

    F_b = R_bs F_s,   M_b = h_b × F_b + R_bs M_s^hinge,

is linear and is applied once, after any averaging.

The first (left) wing is evaluated directly; the second is the first-wing
formula evaluated in the paired world (body velocity and rate mapped by the
vehicle's pairing, second-wing parameters, lagged by ``PAIR_PHASE``),
then mapped back (:mod:`flapjax.frames`, "Wing pairs"), so left/right
symmetry is exact to round-off for any body state.  A vehicle's optional
``thrusters`` (propellers and other non-wing force generators) add their own
wrench.  ``v_b``/``w_b`` ``None`` means the body is at rest; then the
exact factorised span integral is used (unless the aero model has an inflow
model, whose induced velocity differs from strip to strip), otherwise every
strip is evaluated.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from flapjax.aero.blade_element import factorised_forces, strip_forces
from flapjax.frames import PAIR_PHASE, pair_pseudovector, pair_vector, pair_wrench


def _rotate(r, v):
    """``r @ v`` for one 3 × 3 matrix, written elementwise (vmaps to plain arithmetic)."""
    return r[:, 0] * v[0] + r[:, 1] * v[1] + r[:, 2] * v[2]


def _rotate_chordwise(r, v):
    """``r @ v`` for a wing-frame force, whose spanwise component ``v[1]`` is zero."""
    return r[:, 0] * v[0] + r[:, 2] * v[2]


def stroke_wrench(vehicle, motion, v_b=None, w_b=None):
    """One sample: ``(F_s, M_s)`` of the left-wing formula, S frame, moment about the hinge."""
    if v_b is None and w_b is None and vehicle.aero.inflow is None:
        f_g, m_g = factorised_forces(vehicle.wing, vehicle.aero, motion)
    else:
        v_b = jnp.zeros(3) if v_b is None else v_b
        w_b = jnp.zeros(3) if w_b is None else w_b
        hinge_v_s = vehicle.R_bs.T @ (v_b + jnp.cross(w_b, vehicle.hinge_b))
        f_g, m_g = strip_forces(
            vehicle.wing, vehicle.aero, motion, hinge_v_s, vehicle.R_bs.T @ w_b
        )
    return jnp.concatenate([_rotate_chordwise(motion.R_sg, f_g), _rotate(motion.R_sg, m_g)])


def to_body(vehicle, w_s):
    """Stroke-plane wrench about the hinge (…, 6) → body wrench about the CoM (…, 6)."""
    f_b = w_s[..., :3] @ vehicle.R_bs.T
    m_b = jnp.cross(vehicle.hinge_b, f_b) + w_s[..., 3:] @ vehicle.R_bs.T
    return jnp.concatenate([f_b, m_b], axis=-1)


def wing_wrench(vehicle, t, params, v_b=None, w_b=None):
    """Wrench ``(Fx, Fy, Fz, Mx, My, Mz)`` (N, N·m) of the left-wing formula, B about CoM."""
    motion = vehicle.kinematics.motion_at_time(t, params)
    return to_body(vehicle, stroke_wrench(vehicle, motion, v_b, w_b))


def paired_state(vehicle, v_b, w_b):
    """Body velocity and rate as the second wing's formula sees them."""
    mv = None if v_b is None else pair_vector(vehicle.pairing, v_b)
    mw = None if w_b is None else pair_pseudovector(vehicle.pairing, w_b)
    return mv, mw


def wrench(vehicle, t, u, v_b=None, w_b=None):
    """Instantaneous wrench of both wings (and thrusters) at time ``t`` (s) for controls ``u``."""
    p_left, p_right = vehicle.controls.wing_params(u)
    left = wing_wrench(vehicle, t, p_left, v_b, w_b)
    lag = PAIR_PHASE[vehicle.pairing] / vehicle.kinematics.frequency(p_right)
    right = wing_wrench(vehicle, t + lag, p_right, *paired_state(vehicle, v_b, w_b))
    total = left + pair_wrench(vehicle.pairing, right)
    if vehicle.thrusters is not None:
        total = total + vehicle.thrusters.wrench(vehicle, t, u, v_b, w_b)
    return total


def wrench_history(vehicle, times, u, v_b=None, w_b=None):
    """:func:`wrench` at each of ``times``; shape ``(len(times), 6)``."""
    return jax.vmap(lambda t: wrench(vehicle, t, u, v_b, w_b))(times)
