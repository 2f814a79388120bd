"""Frames, rotations and mirroring: the one home of flapjax's sign conventions.

Frames (all right-handed, SI units, radians)
--------------------------------------------
``W`` world
    x forward, y left, z up.  Gravity is ``-g e_z`` with ``g = 9.81 m/s^2``.
``B`` body
    Origin at the vehicle's centre of mass; x forward (head), y left, z up
    (dorsal).  A wrench ``(F, M)`` is force and moment about the CoM in B,
    always ordered ``Fx, Fy, Fz, Mx, My, Mz``.  A preset states which body axes
    it uses (``Vehicle.body_axes``): the hawkmoth's, as in its publication, are
    parallel to the stroke plane (z along the stroke-plane normal), not to the
    anatomical long axis; ``Vehicle.in_body_axes`` re-expresses a vehicle in
    other axes.
``S`` stroke plane (one per wing, fixed to the body)
    For the *left* wing: ``x_s`` the forward stroke direction, ``y_s`` left,
    ``z_s`` the stroke-plane normal.  ``R_bs`` maps S into B; a body-fixed
    tilt of the stroke plane is a rotation about ``y_b``.
``G`` wing (one per wing, moves with the wing)
    ``y_g`` along the span from the hinge to the tip (the pitch axis),
    ``x_g`` along the chord towards the leading edge, ``z_g = x_g × y_g`` the
    wing normal.

Wing angles of the left wing relative to S, applied in this order:

* stroke ``φ`` about ``-z_s`` (``φ > 0`` swings the wing forward),
* deviation ``θ`` about the swung chordwise axis (``θ > 0`` lifts the wing above
  the stroke plane),
* feathering ``α`` about the span axis, measured from the stroke-plane normal:
  ``α = 0`` puts the chord (leading edge) along ``+z_s``; ``α < 0`` tips the
  leading edge forward, so with ``φ̇ > 0`` and ``α = -α_amp`` the geometric angle
  of attack is ``90° - α_amp`` with the leading edge leading.

    R_sg = Rz(-φ) · Rx(θ) · Ry(-α - π/2)

Rotation matrices are *active*: ``R_ab`` maps b-coordinates into a, so
``v_a = R_ab @ v_b``.  Quaternions are unit, scalar first ``(w, x, y, z)``,
and ``quat_wb`` maps B into W.

Euler angles (only at the edges: presets, CLI, plots) are ZYX:
``R_wb = Rz(yaw) · Ry(pitch) · Rx(roll)``, each an active right-handed rotation
about the axes of this frame convention.  Because y points left and z up,
**positive pitch is nose-down** and **positive roll lifts the left wing** (right
wing down).  Presets name nose-up angles explicitly
(``body_axis_angle_deg``) and convert.

Wing pairs
----------
A vehicle's second wing is made from its first by a *pairing*: ``"mirror"``
(flappers: the right wing is the mirror image of the left) or ``"rotor"``
(revolving wings: the second blade is the first turned by π about body z at
the same instant — for a blade revolving with ``φ = 2π f t`` a further half-cycle
lag would turn it back onto the first).  :func:`pair_vector`, :func:`pair_pseudovector`,
:func:`pair_wrench` and :data:`PAIR_PHASE` apply either; both are involutions.

Mirroring
---------
The right wing is the mirror image of the left about the body x–z plane,
``M = diag(1, -1, 1)``.  Positions, velocities and forces (polar vectors)
map as ``M v``; angular velocities and moments (pseudo-vectors) map as
``-M m = (-mx, my, -mz)``; rotation matrices map as ``M R M``.  Inputs come in
symmetric / antisymmetric pairs with ``ΔX = X_right - X_left``.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

MIRROR = np.diag([1.0, -1.0, 1.0])
"""Reflection about the body x–z plane (left ↔ right)."""

_WRENCH_MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def rot_x(angle):
    """Active rotation by ``angle`` (rad) about +x."""
    c, s = jnp.cos(angle), jnp.sin(angle)
    one, zero = jnp.ones_like(c), jnp.zeros_like(c)
    return jnp.stack(
        [jnp.stack([one, zero, zero]), jnp.stack([zero, c, -s]), jnp.stack([zero, s, c])]
    )


def rot_y(angle):
    """Active rotation by ``angle`` (rad) about +y (positive tips +x towards -z)."""
    c, s = jnp.cos(angle), jnp.sin(angle)
    one, zero = jnp.ones_like(c), jnp.zeros_like(c)
    return jnp.stack(
        [jnp.stack([c, zero, s]), jnp.stack([zero, one, zero]), jnp.stack([-s, zero, c])]
    )


def rot_z(angle):
    """Active rotation by ``angle`` (rad) about +z (positive turns +x towards +y)."""
    c, s = jnp.cos(angle), jnp.sin(angle)
    one, zero = jnp.ones_like(c), jnp.zeros_like(c)
    return jnp.stack(
        [jnp.stack([c, -s, zero]), jnp.stack([s, c, zero]), jnp.stack([zero, zero, one])]
    )


def wing_rotation_sg(stroke, deviation, pitch):
    """``R_sg = Rz(-φ) Rx(θ) Ry(-α - π/2)`` of the left wing (rad), in closed form."""
    angles = jnp.stack([stroke, deviation, pitch])
    return wing_rotation_sg_trig(jnp.cos(angles), jnp.sin(angles))


def wing_rotation_sg_trig(cos_a, sin_a):
    """:func:`wing_rotation_sg` from ``cos`` and ``sin`` of ``(φ, θ, α)`` (leading axis 3)."""
    c_p, s_p = cos_a[0], -sin_a[0]  # of -φ
    c_t, s_t = cos_a[1], sin_a[1]
    c_b, s_b = -sin_a[2], -cos_a[2]  # of β = -α - π/2
    # rows of Rx(θ) Ry(β); Rz(-φ) then mixes rows 0 and 1 (entrywise: works on arrays)
    r0 = (c_b, 0.0 * c_b, s_b)
    r1 = (s_t * s_b, c_t + 0.0 * c_b, -s_t * c_b)
    r2 = (-c_t * s_b, s_t + 0.0 * c_b, c_t * c_b)
    row0 = [c_p * a - s_p * b for a, b in zip(r0, r1, strict=True)]
    row1 = [s_p * a + c_p * b for a, b in zip(r0, r1, strict=True)]
    return jnp.stack([jnp.stack(row0), jnp.stack(row1), jnp.stack(list(r2))])


def skew(v):
    """Cross-product matrix: ``skew(a) @ b == cross(a, b)``."""
    zero = jnp.zeros_like(v[0])
    return jnp.stack(
        [
            jnp.stack([zero, -v[2], v[1]]),
            jnp.stack([v[2], zero, -v[0]]),
            jnp.stack([-v[1], v[0], zero]),
        ]
    )


def vee(m):
    """Inverse of :func:`skew` (uses the antisymmetric part of ``m``)."""
    return 0.5 * jnp.stack([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


# --- quaternions (scalar first) -------------------------------------------------------------


def quat_mul(p, q):
    """Hamilton product ``p ⊗ q``."""
    pw, pv = p[0], p[1:]
    qw, qv = q[0], q[1:]
    return jnp.concatenate(
        [jnp.array([pw * qw - pv @ qv]), pw * qv + qw * pv + jnp.cross(pv, qv)]
    )


def quat_conj(q):
    """Conjugate (the inverse of a unit quaternion)."""
    return q * jnp.array([1.0, -1.0, -1.0, -1.0])


def quat_to_rotmat(q):
    """Rotation matrix of a unit quaternion (``quat_wb`` → ``R_wb``)."""
    w, x, y, z = q
    return jnp.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def tilt_heading(quat_wb, quat_ref=None):
    """Attitude change from ``quat_ref`` (default: the first row) as tilt and heading (rad).

    NumPy, for figures and tables; ``quat_wb`` (n, 4) scalar first.  The world-frame change
    ``q = q_wb ⊗ q_ref⁻¹`` is split into a swing (a rotation about a horizontal axis) after a
    twist about world z: the tilt is the swing's angle, ``arccos`` of the change's ``R_zz``
    (how far the body's vertical has tipped), the heading the twist ``2 atan2(q_z, q_w)``,
    unwrapped along the rows.  Unlike Euler angles there is no gimbal lock at 90° of pitch:
    the heading is undefined only at a tilt of 180°.
    """
    q = np.atleast_2d(np.asarray(quat_wb, dtype=float))
    ref = q[0] if quat_ref is None else np.asarray(quat_ref, dtype=float)
    w0, v0 = ref[0], -ref[1:]  # the conjugate of the reference
    w, v = q[:, 0], q[:, 1:]
    cw = w * w0 - v @ v0
    cv = w[:, None] * v0[None, :] + w0 * v + np.cross(v, v0[None, :])
    r_zz = 1.0 - 2.0 * (cv[:, 0] ** 2 + cv[:, 1] ** 2)
    tilt = np.arccos(np.clip(r_zz, -1.0, 1.0))
    twist = 2.0 * np.arctan2(cv[:, 2], cw)  # q and −q give the same heading modulo 2π
    heading = np.unwrap((twist + np.pi) % (2 * np.pi) - np.pi)
    return tilt, heading


def rotmat_to_quat(r):
    """Unit quaternion (w ≥ 0) of a rotation matrix; NumPy, for set-up code."""
    r = np.asarray(r, dtype=float)
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = np.zeros(4)
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.asarray(q)
    return q if q[0] >= 0 else -q


def quat_rate(q, omega_b):
    """``q̇ = ½ q ⊗ (0, ω_b)`` for body rates ``omega_b`` (rad/s, in B)."""
    return 0.5 * quat_mul(q, jnp.concatenate([jnp.zeros(1), omega_b]))


def euler_zyx_to_rotmat(yaw, pitch, roll):
    """``R_wb = Rz(yaw) Ry(pitch) Rx(roll)`` (rad).  Positive pitch is nose-down here."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def rotmat_to_euler_zyx(r):
    """Inverse of :func:`euler_zyx_to_rotmat`: ``(yaw, pitch, roll)`` in rad."""
    yaw = jnp.arctan2(r[1, 0], r[0, 0])
    pitch = jnp.arcsin(jnp.clip(-r[2, 0], -1.0, 1.0))
    roll = jnp.arctan2(r[2, 1], r[2, 2])
    return jnp.stack([yaw, pitch, roll])


def euler_zyx_to_quat(yaw, pitch, roll):
    """Unit quaternion of ZYX Euler angles (rad)."""
    hy, hp, hr = yaw / 2, pitch / 2, roll / 2
    qz = jnp.stack([jnp.cos(hy), 0.0 * hy, 0.0 * hy, jnp.sin(hy)])
    qy = jnp.stack([jnp.cos(hp), 0.0 * hp, jnp.sin(hp), 0.0 * hp])
    qx = jnp.stack([jnp.cos(hr), jnp.sin(hr), 0.0 * hr, 0.0 * hr])
    return quat_mul(quat_mul(qz, qy), qx)


# --- mirroring ---------------------------------------------------------------------------


def mirror_vector(v):
    """Mirror a polar vector (position, velocity, force) left ↔ right."""
    return v * jnp.array([1.0, -1.0, 1.0])


def mirror_pseudovector(m):
    """Mirror a pseudo-vector (angular velocity, moment) left ↔ right."""
    return m * jnp.array([-1.0, 1.0, -1.0])


def mirror_wrench(w):
    """Mirror a wrench ``(F, M)`` left ↔ right: ``(Fx, -Fy, Fz, -Mx, My, -Mz)``."""
    return w * _WRENCH_MIRROR.reshape((1,) * (jnp.ndim(w) - 1) + (6,))


def mirror_rotation(r):
    """Mirror a rotation matrix left ↔ right: ``M R M``."""
    m = jnp.asarray(MIRROR)
    return m @ r @ m


# --- wing pairs ------------------------------------------------------------------------------

_PAIR_VECTOR = {"mirror": np.array([1.0, -1.0, 1.0]), "rotor": np.array([-1.0, -1.0, 1.0])}
_PAIR_PSEUDO = {"mirror": np.array([-1.0, 1.0, -1.0]), "rotor": np.array([-1.0, -1.0, 1.0])}
PAIR_PHASE = {"mirror": 0.0, "rotor": 0.0}
"""Phase lag (cycles) of the second wing behind the first."""


def _pairing(pairing: str) -> str:
    if pairing not in PAIR_PHASE:
        raise ValueError(f"unknown wing pairing {pairing!r}; use 'mirror' or 'rotor'")
    return pairing


def pair_vector(pairing: str, v):
    """First-wing ↔ second-wing map of a polar vector."""
    return v * _PAIR_VECTOR[_pairing(pairing)]


def pair_pseudovector(pairing: str, m):
    """First-wing ↔ second-wing map of a pseudo-vector."""
    return m * _PAIR_PSEUDO[_pairing(pairing)]


def pair_wrench(pairing: str, w):
    """First-wing ↔ second-wing map of a wrench (…, 6)."""
    k = np.concatenate([_PAIR_VECTOR[_pairing(pairing)], _PAIR_PSEUDO[pairing]])
    return w * k.reshape((1,) * (jnp.ndim(w) - 1) + (6,))
