"""Samara drone flight dynamics: the full model of the spinning vehicle.

Full model (Bai et al. 2022), in the *spinning* craft frame C: origin at the
CoM, z_c the spin axis (up), blade 1 along +y_c and moving along +x_c (the
thrust axis of propeller 1), so ``R_bc = Rz(−φ)`` relative to the
non-spinning frame of :mod:`flapjax.vehicles.samara.preset`.  (The publication's
``e₂`` — propeller 1's thrust axis — is our ``x_c``.)  State
``y = (P_w, Ṗ_w, q_wc, Ω_c)`` (m, m/s, unit quaternion scalar first, rad/s);
inputs the propeller thrusts ``(t_p,1, t_p,2)`` (N)::

    m P̈ = R (x̂ (t_p,1 − t_p,2) + f_w) − m g ẑ,   f_w = ẑ C_T Ω_z² − D Rᵀ Ṗ
    J Ω̇ + Ω × JΩ = τ_prop + τ_w
    τ_prop = −r_m (t_p,1 + t_p,2) ẑ + (κ_p x̂ + h_p ŷ)(t_p,1 − t_p,2)
    τ_w = (−c Ω_x, −c Ω_y, −C_Q Ω_z |Ω_z|) + l_cp ẑ × f_w − κ Ω_z diag(1, 1, 0) Rᵀ Ṗ

with ``D = diag(b, b, b_z)`` (the publication's single ``b`` split into the
in-plane and axial drag derivatives of the rotor, which the blade-element
model gives separately).  ``h_p ŷ (t_p,1 − t_p,2)`` is the moment of the
propeller thrusts about the CoM: the propellers sit on the blades, in the rotor
plane, a height ``h_p = l_cp`` above the CoM, so thrusts ``t_p,1 x̂`` at
``(0, r_m, h_p)`` and ``−t_p,2 x̂`` at ``(0, −r_m, h_p)`` have the moment
``(0, h_p (t_p,1 − t_p,2), −r_m (t_p,1 + t_p,2))`` — the same moment
:class:`flapjax.vehicles.samara.preset.TipPropellers` gives the vehicle model.  The
published equations omit it (``h_p = 0``);
``flight_parameters(prop_lever=False)`` reproduces them.  Hover is a relative
equilibrium: upright, ``Ω_z = Ω* = −√(mg/C_T)`` (spin about −z),
``t_p,1 = t_p,2 = C_Q Ω*²/(2 r_m)``; ``h_p`` does not enter it.

The reduced near-hover model is in :mod:`flapjax.vehicles.samara.reduced`.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.frames import quat_rate, quat_to_rotmat
from flapjax.vehicle import GRAVITY
from flapjax.vehicles.samara.preset import PUBLISHED, spinning_inertia
from flapjax.vehicles.samara.preset import vehicle as samara_vehicle
from flapjax.vehicles.samara.rotor import rotor_derivatives


class FlightParameters(eqx.Module):
    """Parameters of the full model (SI): see the module docstring."""

    mass: jnp.ndarray
    J: jnp.ndarray  # (3,) diag(I_x, I_y, I_z) in C
    r_m: jnp.ndarray
    kappa_p: jnp.ndarray
    C_T: jnp.ndarray
    C_Q: jnp.ndarray
    b: jnp.ndarray
    b_z: jnp.ndarray
    c: jnp.ndarray
    kappa: jnp.ndarray
    l_cp: jnp.ndarray
    h_p: jnp.ndarray  # height of the propeller thrust line above the CoM (m)
    gravity: float = GRAVITY

    @property
    def hover_spin(self):
        """Signed hover spin rate ``Ω*`` (rad/s, negative: about −z)."""
        return -jnp.sqrt(self.mass * self.gravity / self.C_T)

    @property
    def hover_thrust(self):
        """Each propeller's hover thrust (N)."""
        return self.C_Q * self.hover_spin**2 / (2.0 * self.r_m)

    def reduced(self, Omega=None):
        """The reduced model's parameters as a dict (``I_d = (I_x + I_y)/2``)."""
        return dict(I_d=0.5 * (self.J[0] + self.J[1]), I_z=self.J[2],
                    Omega=self.hover_spin if Omega is None else Omega, c=self.c, b=self.b,
                    m=self.mass, l_cp=self.l_cp, kappa=self.kappa)


def flight_parameters(vehicle=None, *, coefficients: str = "bemt", derivatives=None, J=None,
                      prop_lever: bool = True):
    """:class:`FlightParameters` of a samara vehicle.

    Stability derivatives ``b, b_z, c, κ`` always come from the blade-element
    model (``jax.jacfwd`` of the revolution-averaged wrench at the hover spin);
    ``coefficients="bemt"`` takes ``C_T, C_Q`` from it too, ``"published"``
    the publication's.  ``l_cp`` is the rotor-plane height above the CoM.
    ``J`` (3,): spinning-frame inertia; default the component model's
    ``diag(I_x, I_y, I_z)`` for the default preset, else the vehicle's
    revolution-averaged ``inertia_b`` diagonal (axisymmetric).  ``prop_lever``:
    the propeller thrusts act in the rotor plane (``h_p = l_cp``, default) or,
    as in the published equations, through the CoM (``h_p = 0``).
    """
    v = samara_vehicle() if vehicle is None else vehicle
    d = rotor_derivatives(v) if derivatives is None else derivatives
    if coefficients == "bemt":
        c_t, c_q = d.C_T, d.C_Q
    elif coefficients == "published":
        c_t, c_q = PUBLISHED["C_T"], PUBLISHED["C_Q"]
    else:
        raise ValueError(f"coefficients must be 'bemt' or 'published', got {coefficients!r}")
    if J is not None:
        spin_j = np.asarray(J, dtype=float)
    elif vehicle is None:
        spin_j = spinning_inertia().diagonal()
    else:
        spin_j = np.diagonal(np.asarray(v.inertia_b))
    f = lambda x: jnp.asarray(x, dtype=float)
    return FlightParameters(
        mass=f(v.mass), J=f(spin_j), r_m=f(v.thrusters.r_m), kappa_p=f(v.thrusters.kappa_p),
        C_T=f(c_t), C_Q=f(c_q), b=f(d.b), b_z=f(d.b_z), c=f(d.c), kappa=f(d.kappa),
        l_cp=f(v.hinge_b[2]), h_p=f(v.hinge_b[2] if prop_lever else 0.0),
        gravity=float(v.gravity),
    )


# --- full model --------------------------------------------------------------------------------


def body_forces(prm: FlightParameters, v_c, w_c, thrusts):
    """``(F_c, τ_c)``: total force (without gravity) and moment about the CoM, frame C."""
    t1, t2 = thrusts[0], thrusts[1]
    ez = jnp.array([0.0, 0.0, 1.0])
    drag = jnp.stack([prm.b, prm.b, prm.b_z]) * v_c
    omega_z = w_c[2]
    f_w = ez * (prm.C_T * omega_z**2) - drag
    diff = t1 - t2
    f_prop = jnp.stack([diff, 0.0 * diff, 0.0 * diff])
    tau_prop = jnp.stack([prm.kappa_p * diff, prm.h_p * diff, -prm.r_m * (t1 + t2)])
    tau_b = jnp.stack([-prm.c * w_c[0], -prm.c * w_c[1], -prm.C_Q * omega_z * jnp.abs(omega_z)])
    tau_t = prm.l_cp * jnp.cross(ez, f_w)
    tau_d = -prm.kappa * omega_z * v_c * jnp.array([1.0, 1.0, 0.0])
    return f_prop + f_w, tau_prop + tau_b + tau_t + tau_d


def vector_field(t, y, args):
    """diffrax vector field; ``args = (FlightParameters, thrusts (2,))`` held over the step."""
    prm, thrusts = args
    q, w = y[6:10], y[10:13]
    r = quat_to_rotmat(q)
    v_w = y[3:6]
    force_c, tau_c = body_forces(prm, r.T @ v_w, w, thrusts)
    acc = r @ force_c / prm.mass - jnp.array([0.0, 0.0, prm.gravity])
    dw = (tau_c - jnp.cross(w, prm.J * w)) / prm.J
    return jnp.concatenate([v_w, acc, quat_rate(q, w), dw])


#: the full model's state: world position and velocity (m, m/s), q_wc (scalar first), Ω_c (rad/s)
STATE_NAMES = ("x", "y", "z", "vx_w", "vy_w", "vz_w", "qw", "qx", "qy", "qz", "p", "q", "r")


class LumpedModel(eqx.Module):
    """The full spinning model as a model of :func:`flapjax.fly`: ``(t, y, thrusts) -> ẏ``.

    ``project`` renormalises the quaternion at the end of every control interval.
    """

    prm: FlightParameters
    state_names: tuple[str, ...] = eqx.field(static=True, default=STATE_NAMES)

    def __call__(self, t, y, thrusts):
        return vector_field(t, y, (self.prm, thrusts))

    def project(self, y):
        return y.at[6:10].set(y[6:10] / jnp.linalg.norm(y[6:10]))


class StepReference(eqx.Module):
    """Hover at ``altitude`` (m), the horizontal set point stepping by ``step`` (2,) m at ``t_step`` (s)."""

    altitude: float
    step: jnp.ndarray
    t_step: float

    def __call__(self, t):
        xy = jnp.where(t >= self.t_step, self.step, jnp.zeros(2))
        return jnp.concatenate([xy, jnp.atleast_1d(jnp.asarray(self.altitude, dtype=float))])


def hover_state(prm: FlightParameters, position_w=(0.0, 0.0, 0.0)):
    """Relative-equilibrium state (13,) and thrusts (2,) of the hover."""
    y = jnp.concatenate([jnp.asarray(position_w, dtype=float), jnp.zeros(3),
                         jnp.array([1.0, 0.0, 0.0, 0.0]),
                         jnp.stack([0.0, 0.0, prm.hover_spin])])
    return y, jnp.stack([prm.hover_thrust, prm.hover_thrust])


def spinning_linear_field(prm: FlightParameters, x, thrusts):
    """Time-invariant model in C: ``x = (v_c, Ω_c, g_c)``, ``g_c = Rᵀ ẑ`` (the world's up)."""
    v, w, gdir = x[:3], x[3:6], x[6:9]
    force_c, tau_c = body_forces(prm, v, w, thrusts)
    dv = force_c / prm.mass - jnp.cross(w, v) - prm.gravity * gdir
    dw = (tau_c - jnp.cross(w, prm.J * w)) / prm.J
    return jnp.concatenate([dv, dw, -jnp.cross(w, gdir)])


def full_linearisation(prm: FlightParameters):
    """``(A (9, 9), eigenvalues)`` of the full model at hover, in C, by ``jax.jacfwd``.

    Eigenvalues: one 0 (``|g_c| = 1``), heave ``−b_z/m``, spin ``−2 C_Q |Ω*| / I_z``
    and six transverse ones, the reduced model's shifted by ``±iΩ*`` when
    ``I_x = I_y``.
    """
    a = _hover_jacobian(prm)
    return a, np.linalg.eigvals(np.asarray(a))


@jax.jit
def _hover_jacobian(prm):
    y, thrusts = hover_state(prm)
    x0 = jnp.concatenate([jnp.zeros(3), y[10:13], jnp.array([0.0, 0.0, 1.0])])
    return jax.jacfwd(lambda x: spinning_linear_field(prm, x, thrusts))(x0)
