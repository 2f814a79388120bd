"""The split-cycle MAV's reference manoeuvre and its per-axis PD controller (SPEC §5.2).

Manoeuvre (world frame x forward, y left, z up; 20 s; every segment a
minimum-jerk blend ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵``, ``τ = (t − t₀)/(t₁ − t₀)``,
so position, rate and acceleration are continuous and start and end at rest)::

    0 – 1 s    hover at the origin
    1 – 6 s    forward 1 m along x                       → (1, 0, 0)
    6 – 10 s   yaw −90° (nose to −y, a right turn)
    10 – 18 s  up 1 m and forward 1 m (along −y)         → (1, −1, 1)
    18 – 20 s  hold

Controller (:class:`WingbeatPD`), sampled once per hover wingbeat ``T₀ = 2π/ω₀``
and held over it.  Per axis a PD with the reference acceleration fed forward
(:func:`flapjax.control.pd.pd_demand`), gains ``(ω_n rad/s, ζ)`` as published:
``F_x`` (10, 0.5), ``F_z`` (1, 1), ``M_x`` (10, 1), ``M_y`` (20, 0.5), ``M_z`` (10, 1.5):

* ``F_x``: position error along the body x axis (the vehicle flies where its nose points),
* ``F_z``: world altitude, ``F_z,b = m (g + a) / R_zz`` less the weight (tilt compensated),
* ``M_x``, ``M_y``: roll and pitch held at zero (ZYX Euler angles), ``M_z``: the yaw reference,

with the body inertia's diagonal and the mass as the axes' inertias.  The demand
``(F_x, ΔF_z, M_x, M_y, M_z)`` becomes the six inputs through the
pseudo-inverse of those five rows of the 6 × 6 cycle-averaged effectiveness at
hover (``F_y`` has no input: :func:`flapjax.control.pd.allocation`), least norm in
the inputs scaled by their half-ranges (in SI units a bias in rad would be 500 times
cheaper than a frequency in rad/s, and the blade-element model's small yaw moment of a
differential bias would be asked to do the yaw; moving the stroke centre in one
wingbeat yaws the body the other way); inputs are
held inside the publication's sweep ranges (``±0.3 ω₀``, ``±0.175 rad``) and
each clipped wingbeat is counted.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax.analysis.effectiveness import WRENCH_NAMES, control_effectiveness
from flapjax.control.base import AbstractController
from flapjax.control.pd import AxisGains, allocation, pd_demand
from flapjax.dynamics import rigid_body as rb
from flapjax.frames import rotmat_to_euler_zyx

DURATION = 20.0  # s
#: (t0, t1, Δposition_w (m), Δyaw (rad)) of each minimum-jerk segment
SEGMENTS = (
    (1.0, 6.0, (1.0, 0.0, 0.0), 0.0),
    (6.0, 10.0, (0.0, 0.0, 0.0), -0.5 * np.pi),
    (10.0, 18.0, (0.0, -1.0, 1.0), 0.0),
)
AXES = ("Fx", "Fz", "Mx", "My", "Mz")
GAINS = dict(Fx=(10.0, 0.5), Fz=(1.0, 1.0), Mx=(10.0, 1.0), My=(20.0, 0.5), Mz=(10.0, 1.5))


def min_jerk(t, t0, t1):
    """``(s, ṡ, s̈)`` of the minimum-jerk blend from 0 at ``t0`` to 1 at ``t1`` (held outside)."""
    span = t1 - t0
    x = jnp.clip((t - t0) / span, 0.0, 1.0)
    inside = (t > t0) & (t < t1)
    s = x**3 * (10.0 - 15.0 * x + 6.0 * x * x)
    ds = jnp.where(inside, 30.0 * x * x * (1.0 - x) ** 2 / span, 0.0)
    dds = jnp.where(inside, 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / span**2, 0.0)
    return s, ds, dds


def reference(t, segments=SEGMENTS):
    """``(p, ṗ, p̈)`` (world, m) and ``(ψ, ψ̇, ψ̈)`` (rad) of the manoeuvre at time ``t`` (s)."""
    t = jnp.asarray(t, dtype=float)
    pos = [jnp.zeros(t.shape + (3,)) for _ in range(3)]
    yaw = [jnp.zeros(t.shape) for _ in range(3)]
    for t0, t1, dp, dyaw in segments:
        blend = min_jerk(t, t0, t1)
        step = jnp.asarray(dp, dtype=float).reshape((1,) * t.ndim + (3,))
        for k in range(3):
            pos[k] = pos[k] + blend[k][..., None] * step
            yaw[k] = yaw[k] + blend[k] * dyaw
    return tuple(pos), tuple(yaw)


class Manoeuvre(eqx.Module):
    """The reference manoeuvre as a Module: ``manoeuvre(t)`` is :func:`reference` of its segments."""

    segments: tuple = eqx.field(static=True, default=SEGMENTS)

    def __call__(self, t):
        return reference(t, self.segments)


def _wrap(a):
    return jnp.arctan2(jnp.sin(a), jnp.cos(a))


class WingbeatPD(AbstractController):
    """The per-axis PD and allocation (module docstring), a controller of the one interface.

    ``reference``: a :class:`Manoeuvre` (or any ``reference(t) -> ((p, ṗ, p̈), (ψ, ψ̇, ψ̈))``);
    ``None`` holds the hover at the origin.  Memoryless; info: ``clipped`` (an input at its
    range), and the sample it acted on: ``u`` (its command), ``t`` and ``state`` (the rigid
    state it saw).
    """

    allocation: jnp.ndarray  # (6, 5): Δu = allocation @ (F_x, ΔF_z, M_x, M_y, M_z)
    gains: AxisGains
    mass: jnp.ndarray
    inertia: jnp.ndarray  # (3,) diagonal of the body inertia, kg·m²
    gravity: float
    u_low: jnp.ndarray
    u_high: jnp.ndarray
    u_trim: jnp.ndarray

    def demand(self, t, y, manoeuvre=None):
        """``(F_x, ΔF_z, M_x, M_y, M_z)`` (N, N·m) from the rigid state ``y`` (13,) at ``t``."""
        ref = reference(t, ()) if manoeuvre is None else manoeuvre(t)
        (p_r, v_r, a_r), (psi_r, dpsi_r, ddpsi_r) = ref
        R = rb.rotation(y[rb.QUAT])
        yaw, pitch, roll = rotmat_to_euler_zyx(R)
        v_w = R @ y[rb.VELOCITY]
        w = y[rb.OMEGA]
        e_b, de_b, a_b = R.T @ (p_r - y[rb.POSITION]), R.T @ (v_r - v_w), R.T @ a_r
        m, g, inertia = self.mass, self.gravity, self.inertia
        error = jnp.stack([e_b[0], p_r[2] - y[2], -roll, -pitch, _wrap(psi_r - yaw)])
        rate = jnp.stack([de_b[0], v_r[2] - v_w[2], -w[0], -w[1], dpsi_r - w[2]])
        acc = jnp.stack([a_b[0], a_r[2], 0.0, 0.0, ddpsi_r])
        scale = jnp.stack([m, m, inertia[0], inertia[1], inertia[2]])
        d = pd_demand(self.gains, scale, error, rate, acc)
        return d.at[1].set((d[1] + m * g) / R[2, 2] - m * g)

    def envelope(self, t, y):
        """The law acts while the body's z axis points above the horizon (``R₃₃ > 0``): its
        thrust compensation ``1/R₃₃`` is singular on the horizon, and below it more thrust
        would push the vehicle down."""
        return rb.rotation(y[rb.QUAT])[2, 2] > 0.0

    def __call__(self, t, y, reference, memory):
        u = self.u_trim + self.allocation @ self.demand(t, y, reference)
        held = jnp.clip(u, self.u_low, self.u_high)
        rigid = y[:rb.RIGID_SIZE]
        return held, memory, {"clipped": jnp.any(held != u), "u": held, "t": jnp.asarray(t, float),
                              "state": rigid}


def controller(vehicle, effectiveness=None, u_trim=None, n_samples: int = 64) -> WingbeatPD:
    """:class:`WingbeatPD` for ``vehicle`` (the preset at its hover, ``u = 0``).

    ``effectiveness``: the 6 × 6 matrix at hover (computed with ``n_samples`` if not given).
    """
    if effectiveness is None:
        effectiveness = np.asarray(control_effectiveness(vehicle, n_samples=n_samples).matrix)
    rows = [WRENCH_NAMES.index(a) for a in AXES]
    r = np.asarray(vehicle.controls.ranges)
    alloc = allocation(effectiveness, rows, WRENCH_NAMES, scale=vehicle.controls.scale())
    u_trim = np.zeros(vehicle.controls.size) if u_trim is None else np.asarray(u_trim, float)
    w, z = np.array([GAINS[a] for a in AXES]).T
    return WingbeatPD(allocation=jnp.asarray(alloc), gains=AxisGains(jnp.asarray(w), jnp.asarray(z)),
                      mass=jnp.asarray(vehicle.mass),
                      inertia=jnp.asarray(np.diag(np.asarray(vehicle.inertia_b))),
                      gravity=float(vehicle.gravity), u_low=jnp.asarray(r[:, 0]),
                      u_high=jnp.asarray(r[:, 1]), u_trim=jnp.asarray(u_trim))
