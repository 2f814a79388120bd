"""Rigid-body state, quaternion kinematics and the 12-coordinate chart.

State vector (SI, frames of :mod:`flapjax.frames`)::

    y = (position_w (3, m), quat_wb (4, scalar first), velocity_b (3, m/s),
         omega_b (3, rad/s), wing states …)

``position_w`` is the world position of the body-frame origin O (the vehicle's
centre of mass with the wings counted at their hinges), ``velocity_b`` its
velocity and ``omega_b`` the body rate, both in B.  Kinematics::

    ṗ_w = R_wb v_b,     q̇ = ½ q ⊗ (0, ω_b) + (k/2)(1 − |q|²) q.

The quaternion is projected, not renormalised: the rotation matrix is built
from ``q/|q|`` (so the vector field does not depend on ``|q|``), and the
second term (gain ``k = QUAT_GAIN`` in 1/s) pulls ``|q|`` back to 1, the
norm error decaying as ``exp(−k t)``.  On the unit sphere the term vanishes
and the flow is the exact attitude flow.

Small perturbations use 12 coordinates ``δ = (δp_w, δθ_b, δv_b, δω_b)`` with
``q = q_ref ⊗ exp(δθ_b/2)``, the attitude error a rotation vector in B
(:func:`boxplus`, :func:`boxminus`); Floquet multipliers and eigenvalues are
independent of this choice of chart.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.frames import quat_conj, quat_mul, quat_rate, quat_to_rotmat, rotmat_to_euler_zyx

POSITION = slice(0, 3)
QUAT = slice(3, 7)
VELOCITY = slice(7, 10)
OMEGA = slice(10, 13)
RIGID_SIZE = 13
RIGID_NAMES = (
    "x", "y", "z", "qw", "qx", "qy", "qz", "u", "v", "w", "p", "q", "r",
)
RIGID_UNITS = ("m",) * 3 + ("-",) * 4 + ("m/s",) * 3 + ("rad/s",) * 3
CHART_NAMES = ("x", "y", "z", "dtheta_x", "dtheta_y", "dtheta_z", "u", "v", "w", "p", "q", "r")
QUAT_GAIN = 1.0  # 1/s, quaternion-norm projection gain


def rotation(q):
    """``R_wb`` of a (not necessarily unit) quaternion ``quat_wb``."""
    return quat_to_rotmat(q / jnp.sqrt(q @ q))


def quat_derivative(q, omega_b, gain=QUAT_GAIN):
    """``q̇`` with the norm projection term (see module docstring)."""
    return quat_rate(q, omega_b) + 0.5 * gain * (1.0 - q @ q) * q


def rigid_state(position_w=None, quat_wb=None, velocity_b=None, omega_b=None):
    """Assemble the 13-state vector; ``None`` parts are zero (identity attitude)."""
    z3 = jnp.zeros(3)
    q = jnp.array([1.0, 0.0, 0.0, 0.0]) if quat_wb is None else jnp.asarray(quat_wb, float)
    parts = [position_w, None, velocity_b, omega_b]
    p, _, v, w = (z3 if x is None else jnp.asarray(x, float) for x in parts)
    return jnp.concatenate([p, q, v, w])


def kinematics(y):
    """``(ṗ_w, q̇)`` of the rigid-body part of ``y``."""
    q = y[QUAT]
    return rotation(q) @ y[VELOCITY], quat_derivative(q, y[OMEGA])


def quat_exp(rotvec):
    """Unit quaternion of a rotation vector (rad); smooth at zero."""
    a2 = rotvec @ rotvec
    small = a2 < 1e-12
    a = jnp.sqrt(jnp.where(small, 1.0, a2))
    half_sinc = jnp.where(small, 0.5 - a2 / 48.0, jnp.sin(0.5 * a) / a)
    cos_half = jnp.where(small, 1.0 - a2 / 8.0, jnp.cos(0.5 * a))
    return jnp.concatenate([cos_half[None], half_sinc * rotvec])


def quat_log(q):
    """Rotation vector (rad) of a quaternion (normalised first, shortest rotation)."""
    q = q / jnp.sqrt(q @ q)
    q = jnp.where(q[0] < 0, -q, q)
    v = q[1:]
    s2 = v @ v
    small = s2 < 1e-12
    s = jnp.sqrt(jnp.where(small, 1.0, s2))
    k = jnp.where(small, 2.0 + s2 / 3.0, 2.0 * jnp.arctan2(s, q[0]) / s)
    return k * v


def boxplus(y_ref, delta):
    """Rigid state ``y_ref`` perturbed by chart coordinates ``delta`` (12,)."""
    q = quat_mul(y_ref[QUAT], quat_exp(delta[3:6]))
    return jnp.concatenate([y_ref[POSITION] + delta[0:3], q, y_ref[7:13] + delta[6:12]])


def boxminus(y, y_ref):
    """Chart coordinates (12,) of rigid state ``y`` relative to ``y_ref``."""
    dq = quat_mul(quat_conj(y_ref[QUAT]), y[QUAT])
    return jnp.concatenate(
        [y[POSITION] - y_ref[POSITION], quat_log(dq), y[7:13] - y_ref[7:13]]
    )


def euler_zyx(quats):
    """``(yaw, pitch, roll)`` (rad, N × 3) of quaternions (N × 4); positive pitch nose-down."""
    quats = jnp.asarray(quats, dtype=float).reshape(-1, 4)
    return np.asarray(jax.vmap(lambda q: rotmat_to_euler_zyx(rotation(q)))(quats))
