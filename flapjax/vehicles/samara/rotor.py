"""The samara's rotor from the blade-element model: coefficients, derivatives, hover, figures of merit.

Revolution averages of the wings' wrench (blade-element momentum theory) at a
spin rate give the thrust and torque coefficients ``C_T = F_z/Ω²``,
``C_Q = M_z/Ω²``; their ``jax.jacfwd`` with respect to the body velocity and
rate the rotor's stability derivatives (:class:`RotorDerivatives`).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.aero.inflow import MomentumInflow
from flapjax.analysis.averaging import averaged_wrench, wing_motions
from flapjax.vehicle import GRAVITY
from flapjax.vehicles.samara.preset import DEFAULTS, DEG, PUBLISHED, check_positive
from flapjax.vehicles.samara.preset import vehicle as samara_vehicle

N_SAMPLES = 32  # samples per revolution for averages at a body velocity / rate


def hover_controls(vehicle, spin_rate, thrust=0.0):
    c = vehicle.controls
    u = jnp.zeros(c.size)
    return u.at[c.index("spin_rate")].set(spin_rate).at[c.index("thrust")].set(thrust)


def rotor_wrench(vehicle, spin_rate, v_b=None, w_b=None, *, n_samples=N_SAMPLES):
    """Revolution-averaged wing wrench (6,) at ``spin_rate`` (rad/s), B about the CoM."""
    u = hover_controls(vehicle, spin_rate)
    return averaged_wrench(vehicle.replace(thrusters=None), u, n_samples, velocity_b=v_b,
                           omega_b=w_b, method="trapezoid")


@eqx.filter_jit
def _coefficients(vehicle, spin_rate):
    w = rotor_wrench(vehicle, spin_rate, n_samples=2)
    return w[2] / spin_rate**2, w[5] / spin_rate**2


def rotor_coefficients(inflow: bool = True, vehicle=None, *, spin_rate=None):
    """Rotor thrust and torque coefficients ``(C_T, C_Q)`` (N·s²/rad², N·m·s²/rad²).

    Blade-element momentum theory of the preset's wings (or of ``vehicle``),
    averaged over one revolution at ``spin_rate`` (default nominal): ``C_T =
    F_z/Ω²`` and ``C_Q = M_z/Ω²``, the wings' drag torque opposing the spin.
    Quasi-steady and without Reynolds-number effects, both are independent of
    Ω.  Raises ``ValueError`` when the blade pitch gives no positive thrust.
    """
    v = vehicle if vehicle is not None else samara_vehicle(inflow=inflow)
    if vehicle is not None:
        v = _with_inflow(v, inflow)
    omega = float(v.controls.nominal[v.controls.index("spin_rate")] if spin_rate is None
                  else spin_rate)
    check_positive("spin_rate", omega)
    c_t, c_q = (float(x) for x in _coefficients(v, jnp.asarray(omega)))
    if not (np.isfinite(c_t) and c_t > 0):
        pitch = float(v.controls.b_left[v.kinematics.index("pitch")]) / DEG
        raise ValueError(
            f"samara: blade_pitch = {pitch:.6g} deg gives no positive rotor thrust "
            f"(C_T = {c_t:.4g} N s^2/rad^2): no hover solution"
        )
    return c_t, c_q


def _with_inflow(v, inflow: bool):
    has = v.aero.inflow is not None
    if has == bool(inflow):
        return v
    new = MomentumInflow(n_blades=2) if inflow else None
    return v.replace(aero=eqx.tree_at(lambda a: a.inflow, v.aero, new, is_leaf=lambda x: x is None))


def induced_velocity(vehicle, spin_rate):
    """Hover induced velocity per strip (m/s, downwash) at ``spin_rate`` (rad/s)."""
    if vehicle.aero.inflow is None:
        raise ValueError("samara: vehicle has no inflow model (aero.inflow is None)")
    p_left, _ = vehicle.controls.wing_params(hover_controls(vehicle, spin_rate))
    m = wing_motions(vehicle.surface, p_left, np.zeros(1))
    m0 = jax.tree.map(lambda x: x[..., 0], m)
    return vehicle.aero.inflow.induced_velocity(
        vehicle.wing, vehicle.aero, m0.R_sg, m0.omega_g, jnp.zeros(3))


class RotorDerivatives(eqx.Module):
    """Rotor coefficients and stability derivatives (SI), B non-spinning, at spin ``Omega``.

    ``b = −∂F_x/∂v_x`` (N·s/m), ``b_z = −∂F_z/∂v_z``, ``c = −∂M_x/∂ω_x``
    (N·m·s/rad), ``kappa = −(∂M_x/∂v_x)/Ω_z`` (N·s²/rad, dissymmetry of lift,
    ``Ω_z`` the signed spin rate), ``l_cp = (∂M_x/∂v_y)/b`` (m, the height above
    the CoM where the drag acts), ``cross_rate = ∂M_x/∂ω_y`` (N·m·s/rad, not in
    the reduced model); ``jacobian``: the (6, 6) ∂W/∂(v_b, ω_b).
    """

    C_T: jnp.ndarray
    C_Q: jnp.ndarray
    b: jnp.ndarray
    b_z: jnp.ndarray
    c: jnp.ndarray
    kappa: jnp.ndarray
    l_cp: jnp.ndarray
    cross_rate: jnp.ndarray
    Omega: jnp.ndarray  # signed spin rate Ω_z (rad/s)
    jacobian: jnp.ndarray


@eqx.filter_jit
def _derivatives(vehicle, spin_rate, n_samples):
    def f(x):
        return rotor_wrench(vehicle, spin_rate, x[:3], x[3:], n_samples=n_samples)

    w0 = f(jnp.zeros(6))
    jac = jax.jacfwd(f)(jnp.zeros(6))
    omega_z = -spin_rate
    b = -jac[0, 0]
    return RotorDerivatives(
        C_T=w0[2] / spin_rate**2, C_Q=w0[5] / spin_rate**2, b=b, b_z=-jac[2, 2],
        c=-jac[3, 3], kappa=-jac[3, 0] / omega_z, l_cp=jac[3, 1] / b, cross_rate=jac[3, 4],
        Omega=omega_z, jacobian=jac,
    )


def rotor_derivatives(vehicle=None, spin_rate=None, *, n_samples: int = N_SAMPLES):
    """:class:`RotorDerivatives` by ``jax.jacfwd`` of the revolution-averaged BEMT wrench."""
    v = samara_vehicle() if vehicle is None else vehicle
    if spin_rate is None:
        spin_rate = hover_spin_rate(v)
    check_positive("spin_rate", spin_rate)
    return _derivatives(v, jnp.asarray(float(spin_rate)), int(n_samples))


# --- hover ---------------------------------------------------------------------------------------


def closed_form_hover(mass, C_T, C_Q, r_m, gravity=GRAVITY):
    """``(Ω*, t_p) = (√(mg/C_T), C_Q Ω*²/(2 r_m))`` (rad/s, N per propeller)."""
    for name, value in (("mass", mass), ("C_T", C_T), ("r_m", r_m)):
        check_positive(name, value)
    omega = np.sqrt(mass * gravity / C_T)
    return float(omega), float(C_Q * omega**2 / (2.0 * r_m))


def hover_spin_rate(vehicle) -> float:
    """Closed-form hover spin rate (rad/s) of ``vehicle`` with its own BEMT ``C_T``."""
    c_t, _ = rotor_coefficients(vehicle.aero.inflow is not None, vehicle)
    return float(np.sqrt(float(vehicle.weight) / c_t))


# --- figures of merit ----------------------------------------------------------------------------


def figures_of_merit(C_T=PUBLISHED["C_T"], C_Q=PUBLISHED["C_Q"], *, mass=PUBLISHED["mass"],
                     c_T=PUBLISHED["c_T"], c_tau=PUBLISHED["c_tau"],
                     prop_radius=PUBLISHED["prop_radius"], r_root=DEFAULTS["r_root"],
                     r_tip=DEFAULTS["r_tip"], r_m=DEFAULTS["r_m"], rho=DEFAULTS["rho"],
                     gravity=GRAVITY):
    """Figures of merit and mechanical power loadings (Bai et al. 2022).

    ``η_w = C_T^{3/2}/(√(2ρA_w) C_Q)``, ``A_w = π(r_tip² − r_root²)``;
    ``η_p = c_T^{3/2}/(√(2ρA_p) c_τ)``, ``A_p = π r_p²``;
    ``PL_w = mg/(C_Q (mg/C_T)^{3/2})`` and ``PL_p = t_p/(c_τ (t_p/c_T)^{3/2})`` with
    the hover propeller thrust ``t_p = C_Q (mg/C_T)/(2 r_m)``.  Power loadings in g/W
    (grams lifted per watt of shaft power), the rest SI.
    """
    for name, value in (("C_T", C_T), ("C_Q", C_Q), ("c_T", c_T), ("c_tau", c_tau),
                        ("mass", mass), ("prop_radius", prop_radius), ("rho", rho)):
        check_positive(name, value)
    if r_root >= r_tip:
        raise ValueError(f"samara: r_root = {r_root!r} m must be smaller than r_tip = {r_tip!r} m")
    a_w = np.pi * (r_tip**2 - r_root**2)
    a_p = np.pi * prop_radius**2
    weight = mass * gravity
    eta_w = C_T**1.5 / (np.sqrt(2 * rho * a_w) * C_Q)
    eta_p = c_T**1.5 / (np.sqrt(2 * rho * a_p) * c_tau)
    t_p = C_Q * (weight / C_T) / (2.0 * r_m)
    pl_w = weight / (C_Q * (weight / C_T) ** 1.5)  # N/W
    pl_p = t_p / (c_tau * (t_p / c_T) ** 1.5)  # N/W per propeller
    to_g = 1e3 / gravity
    return {"eta_w": float(eta_w), "eta_p": float(eta_p), "PL_w": float(pl_w * to_g),
            "PL_p": float(pl_p * to_g), "t_p": float(t_p),
            "P_w": float(C_Q * (weight / C_T) ** 1.5), "P_p": float(2 * c_tau * (t_p / c_T) ** 1.5)}


def bemt_figures_of_merit(vehicle=None, inflow: bool = True):
    """:func:`figures_of_merit` with the BEMT model's own ``C_T``, ``C_Q`` (power ``C_Q Ω³``)."""
    v = samara_vehicle(inflow=inflow) if vehicle is None else vehicle
    c_t, c_q = rotor_coefficients(inflow, v)
    r = np.asarray(v.wing.r)
    width = np.asarray(v.wing.width)
    return figures_of_merit(c_t, c_q, mass=float(v.mass), r_root=float(r[0] - 0.5 * width[0]),
                            r_tip=float(v.wing.tip_radius), r_m=float(v.thrusters.r_m),
                            rho=float(v.aero.rho))
