"""Samara-inspired revolving-wing drone (Bai et al., Sci. Robot. 7, eabg5913, 2022).

Two flat wings spin with the whole vehicle about the body z axis, driven by
two small propellers near the wing tips.  Published: rotor C_T = 5.59e-4
N·s²/rad², C_Q = 4.61e-5 N·m·s²/rad²; wings from r_root = 0.06 m to
r_tip = 0.30 m at a blade pitch of 19.5°; propellers c_T = 1.80e-8 N·s²/rad²,
c_τ = 1.31e-10 N·m·s²/rad², disc radius 0.02 m; mass 35.1 g.

Frames.  The :class:`~flapjax.vehicle.Vehicle` body frame B is the
*non-spinning* frame: origin at the CoM, z along the spin axis (up), the
stroke plane is the B x–y plane (``R_bs = I``) at height ``l_cp`` above the
CoM (``hinge_b = (0, 0, l_cp)``), and the wings revolve in it
(:mod:`flapjax.kinematics.revolving`: spin about −z, signed rate
``Ω_z = −spin_rate``).  Cycle averages over one revolution are the rotor's
steady wrench; their derivatives with respect to the body velocity and rate
of B are the rotor's stability derivatives (b, c, κ).

Chosen here (not in the source; every value overridable):

* planform: linear taper from a 7.8 cm chord at r = 0.06 m to 6.0 cm at
  r = 0.30 m (read off the publication's optimised-wing figure, approximate),
  pitch axis and centre of pressure at the quarter chord;
* the ``samara_flat_plate`` fit as published, without the lift closure the
  symmetric fits apply near 0° and 90° (the rotor's flow angles stay at 7–13°);
* component model (total 35.1 g): each wing 4.2 g, a uniform plate (mass per
  unit span ∝ chord) in the rotor plane; each motor with propeller 3.2 g, a
  point mass on the span axis at r_m = 0.25 m; the central body with battery
  and electronics 20.3 g, a solid cylinder (radius 20 mm, height 40 mm) whose
  centre is 25 mm below the rotor plane.  This puts the CoM ``l_cp`` =
  14.5 mm below the rotor plane (computed, not typed in);
* tip propellers mounted level, their axes along the blade's chord line
  projected on the rotation plane (perpendicular to the span), pushing the
  blade forward; reaction torque ``κ_p`` × thrust along the thrust axis,
  ``κ_p = c_τ / c_T``.

Controls (SI): ``spin_rate`` |Ω_z| (rad/s), ``thrust`` the common propeller
thrust ``(t_p,1 + t_p,2)/2`` (N) and ``d_thrust = t_p,1 − t_p,2`` (N).
Hover trim frees ``spin_rate`` and ``thrust`` and solves Fz and Mz (the other
four components vanish by the rotor's symmetry).

The flight dynamics of the spinning vehicle, the reduced near-hover model and
its passive stability are in :mod:`flapjax.vehicles.samara_dynamics`
(re-exported here); the NDI/INDI controller in :mod:`flapjax.control.samara_ndi`.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.aero.blade_element import AeroModel
from flapjax.aero.coefficients import SamaraFlatPlate
from flapjax.aero.inflow import MomentumInflow
from flapjax.analysis.averaging import averaged_wrench_traced
from flapjax.controls import ControlSpace
from flapjax.geometry import mass as massprops
from flapjax.geometry.planform import Wing
from flapjax.kinematics.revolving import RevolvingKinematics
from flapjax.vehicle import GRAVITY, AbstractThruster, Surface, Vehicle, as_array

DEG = np.pi / 180.0

PUBLISHED = dict(
    C_T=5.59e-4,  # N s²/rad², rotor
    C_Q=4.61e-5,  # N m s²/rad², rotor
    c_T=1.80e-8,  # N s²/rad², each propeller
    c_tau=1.31e-10,  # N m s²/rad², each propeller
    prop_radius=0.02,  # m
    mass=35.1e-3,  # kg
    hover_spin_rate=18.8,  # rad/s, as quoted
)

DEFAULTS = dict(
    r_root=0.06,  # m
    r_tip=0.30,  # m
    chord_root=0.078,  # m, at r_root
    chord_tip=0.060,  # m, at r_tip
    blade_pitch_deg=19.5,
    wing_mass=4.2e-3,  # kg, each
    motor_mass=3.2e-3,  # kg, each motor with propeller
    body_mass=20.3e-3,  # kg, body, battery, electronics
    body_radius=0.020,  # m
    body_height=0.040,  # m
    body_offset=0.025,  # m, body centre below the rotor plane
    r_m=0.25,  # m, propeller radius position
    kappa_p=PUBLISHED["c_tau"] / PUBLISHED["c_T"],  # m, propeller torque / thrust
    pitch_axis=0.25,
    rho=1.225,
    spin_rate=20.0,  # rad/s, nominal (trim start)
    inflow=True,
)

TRIM_FREE = ("spin_rate", "thrust")  # hover-trim inputs (flapjax.analysis.trim)
TRIM_EQUATIONS = ("Fz", "Mz")
N_SAMPLES = 32  # samples per revolution for averages at a body velocity / rate


class TipPropellers(AbstractThruster):
    """Two level propellers at ``r_m`` on the blades' span axes (B, non-spinning).

    At spin phase ``φ = 2π f t`` blade 1 (the first wing) spans
    ``ŝ = (sin φ, cos φ, 0)`` and moves along ``d̂ = (cos φ, −sin φ, 0)``;
    propeller 1 sits at ``h + r_m ŝ`` pushing along ``d̂`` with ``t_p,1``,
    propeller 2 at ``h − r_m ŝ`` along ``−d̂`` with ``t_p,2`` (``h`` the hub,
    ``hinge_b``).  Moment about the CoM: ``−r_m (t_p,1 + t_p,2) e_z +
    (h + κ_p-term)``, i.e. ``h × F + κ_p (t_p,1 − t_p,2) d̂``.
    """

    r_m: jnp.ndarray
    kappa_p: jnp.ndarray

    def thrusts(self, vehicle, u):
        c = vehicle.controls
        t, d = u[c.index("thrust")], u[c.index("d_thrust")]
        return t + 0.5 * d, t - 0.5 * d

    def wrench(self, vehicle, t, u, v_b=None, w_b=None):
        """Instantaneous (6,) wrench in B about the CoM at time ``t`` (s)."""
        t1, t2 = self.thrusts(vehicle, u)
        p_left, _ = vehicle.controls.wing_params(u)
        phi = 2.0 * jnp.pi * vehicle.kinematics.frequency(p_left) * t
        d = jnp.stack([jnp.cos(phi), -jnp.sin(phi), 0.0 * phi])
        force = (t1 - t2) * d
        spin = jnp.stack([0.0 * phi, 0.0 * phi, -self.r_m * (t1 + t2)])
        moment = spin + jnp.cross(vehicle.hinge_b, force) + self.kappa_p * force
        return jnp.concatenate([force, moment])

    def averaged_wrench(self, vehicle, u, v_b=None, w_b=None):
        """Average over one revolution at constant thrusts: only the spin torque remains."""
        t1, t2 = self.thrusts(vehicle, u)
        zero = 0.0 * t1
        return jnp.stack([zero, zero, zero, zero, zero, -self.r_m * (t1 + t2)])


def _positive(name, value):
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"samara: {name} must be positive and finite, got {value!r}")
    return value


def _check_params(p):
    for key in ("r_tip", "chord_root", "chord_tip", "wing_mass", "motor_mass", "body_mass",
                "body_radius", "body_height", "r_m", "rho", "spin_rate"):
        _positive(key, p[key])
    if not (np.isfinite(p["r_root"]) and p["r_root"] >= 0):
        raise ValueError(f"samara: r_root must be ≥ 0, got {p['r_root']!r} m")
    if p["r_root"] >= p["r_tip"]:
        raise ValueError(
            f"samara: r_root = {p['r_root']!r} m must be smaller than r_tip = {p['r_tip']!r} m"
        )
    if not -90.0 < p["blade_pitch_deg"] < 90.0:
        raise ValueError(
            f"samara: blade_pitch_deg must lie in (-90, 90) deg, got {p['blade_pitch_deg']!r}"
        )
    if not (np.isfinite(p["body_offset"]) and np.isfinite(p["kappa_p"])):
        raise ValueError("samara: body_offset and kappa_p must be finite")


def planform(p, n_strips: int) -> Wing:
    """Linear-taper wing on Gauss–Legendre strips from ``r_root`` to ``r_tip``."""
    if n_strips < 1:
        raise ValueError(f"samara: n_strips must be ≥ 1, got {n_strips}")
    x, w = np.polynomial.legendre.leggauss(n_strips)
    span = p["r_tip"] - p["r_root"]
    s = 0.5 * (x + 1.0)
    chord = p["chord_root"] + (p["chord_tip"] - p["chord_root"]) * s
    return Wing(r=jnp.asarray(p["r_root"] + span * s), chord=jnp.asarray(chord),
                width=jnp.asarray(0.5 * w * span), pitch_axis=p["pitch_axis"])


def _wing_part(name, p, sign, n=64):
    """A wing as a plate along ±y (mass per span ∝ chord), inertia about its own CoM."""
    x, w = np.polynomial.legendre.leggauss(n)
    s = 0.5 * (x + 1.0)
    r = p["r_root"] + (p["r_tip"] - p["r_root"]) * s
    c = p["chord_root"] + (p["chord_tip"] - p["chord_root"]) * s
    dm = p["wing_mass"] * (w * c) / np.sum(w * c)
    y = sign * r
    com = np.array([0.0, np.sum(dm * y) / p["wing_mass"], 0.0])
    iyy = np.sum(dm * c**2) / 12.0  # chordwise extent (x)
    ixx = np.sum(dm * (y - com[1]) ** 2)
    inertia = np.diag([ixx, iyy, ixx + iyy])
    return massprops.Part(name, p["wing_mass"], com, inertia)


def component_model(p):
    """Parts in the spinning frame at phase 0 (blade 1 along +y), rotor plane z = 0.

    Returns ``(mass, com, inertia about the CoM)``.
    """
    rad, h = p["body_radius"], p["body_height"]
    body = massprops.Part(
        "body", p["body_mass"], np.array([0.0, 0.0, -p["body_offset"]]),
        np.diag([p["body_mass"] * (3 * rad**2 + h**2) / 12.0] * 2
                + [0.5 * p["body_mass"] * rad**2]),
    )
    parts = [
        body,
        _wing_part("wing 1", p, +1.0),
        _wing_part("wing 2", p, -1.0),
        massprops.point_mass("motor 1", p["motor_mass"], [0.0, p["r_m"], 0.0]),
        massprops.point_mass("motor 2", p["motor_mass"], [0.0, -p["r_m"], 0.0]),
    ]
    return massprops.assemble(parts)


def controls(p) -> ControlSpace:
    """``(spin_rate, thrust, d_thrust)`` → per-wing ``(pitch, frequency)``."""
    a = np.zeros((2, 3))
    a[1, 0] = 1.0 / (2.0 * np.pi)
    b = np.array([p["blade_pitch_deg"] * DEG, 0.0])
    return ControlSpace(
        names=("spin_rate", "thrust", "d_thrust"),
        units=("rad/s", "N", "N"),
        nominal=jnp.asarray([p["spin_rate"], 0.5 * PUBLISHED["C_Q"] * p["spin_rate"] ** 2
                             / (2 * p["r_m"]), 0.0]),
        ranges=jnp.asarray([[10.0, 40.0], [0.0, 0.1], [-0.05, 0.05]]),
        limits=jnp.asarray([[0.0, 1.0e3], [-1.0, 1.0], [-2.0, 2.0]]),
        A_left=jnp.asarray(a), b_left=jnp.asarray(b),
        A_right=jnp.asarray(a), b_right=jnp.asarray(b),
    )


def vehicle(n_strips: int = 20, **overrides) -> Vehicle:
    """The samara preset.  ``overrides`` replace any key of ``DEFAULTS`` (SI, degrees named)."""
    unknown = set(overrides) - set(DEFAULTS)
    if unknown:
        raise ValueError(
            f"unknown samara parameter(s) {sorted(unknown)}; valid: {', '.join(DEFAULTS)}"
        )
    p = {**DEFAULTS, **overrides}
    _check_params(p)
    mass, com, inertia = component_model(p)
    i_d = 0.5 * (inertia[0, 0] + inertia[1, 1])  # revolution average in the non-spinning frame
    # the published fit as it stands: on the rotor the flow meets the blade at 7–13° in hover,
    # far from 0° and 90° where the lift closure of the symmetric fits acts (it would take up
    # to 0.05 off C_L at these angles)
    aero = AeroModel(SamaraFlatPlate(closure_power=0), rho=p["rho"],
                     inflow=MomentumInflow(n_blades=2) if p["inflow"] else None)
    blade = Surface(
        planform=planform(p, n_strips),
        hinge_b=as_array(-com),
        R_bs=as_array(np.eye(3)),
        kinematics=RevolvingKinematics(),
        aero=aero,
        mass=as_array(p["wing_mass"]),
        pairing="rotor",
        name="blade",
    )
    return Vehicle(
        name="samara",
        mass=as_array(mass),
        inertia_b=as_array(np.diag([i_d, i_d, inertia[2, 2]])),
        attitude_wb=as_array(np.eye(3)),
        surfaces=(blade,),
        controls=controls(p),
        thrusters=TipPropellers(r_m=as_array(p["r_m"]), kappa_p=as_array(p["kappa_p"])),
    ).check()


def spinning_inertia(**overrides):
    """Inertia ``diag(I_x, I_y, I_z)`` (kg·m²) in the spinning frame C (blade 1 along +y_c)."""
    p = {**DEFAULTS, **overrides}
    _check_params(p)
    return component_model(p)[2]


# --- rotor coefficients and derivatives from the blade-element model -----------------------------


def hover_controls(vehicle, spin_rate, thrust=0.0):
    c = vehicle.controls
    u = jnp.zeros(c.size)
    return u.at[c.index("spin_rate")].set(spin_rate).at[c.index("thrust")].set(thrust)


def rotor_wrench(vehicle, spin_rate, v_b=None, w_b=None, *, n_samples=N_SAMPLES):
    """Revolution-averaged wing wrench (6,) at ``spin_rate`` (rad/s), B about the CoM."""
    u = hover_controls(vehicle, spin_rate)
    return averaged_wrench_traced(vehicle.replace(thrusters=None), u, v_b, w_b,
                                  n_samples=n_samples, method="trapezoid")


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
    v = vehicle if vehicle is not None else globals()["vehicle"](inflow=inflow)
    if vehicle is not None:
        v = _with_inflow(v, inflow)
    omega = float(v.controls.nominal[v.controls.index("spin_rate")] if spin_rate is None
                  else spin_rate)
    _positive("spin_rate", omega)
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
    from flapjax.analysis.averaging import wing_motions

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
    v = globals()["vehicle"]() if vehicle is None else vehicle
    if spin_rate is None:
        spin_rate = hover_spin_rate(v)
    _positive("spin_rate", spin_rate)
    return _derivatives(v, jnp.asarray(float(spin_rate)), int(n_samples))


# --- hover ---------------------------------------------------------------------------------------


def closed_form_hover(mass, C_T, C_Q, r_m, gravity=GRAVITY):
    """``(Ω*, t_p) = (√(mg/C_T), C_Q Ω*²/(2 r_m))`` (rad/s, N per propeller)."""
    for name, value in (("mass", mass), ("C_T", C_T), ("r_m", r_m)):
        _positive(name, value)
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
        _positive(name, value)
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
    v = globals()["vehicle"](inflow=inflow) if vehicle is None else vehicle
    c_t, c_q = rotor_coefficients(inflow, v)
    r = np.asarray(v.wing.r)
    width = np.asarray(v.wing.width)
    return figures_of_merit(c_t, c_q, mass=float(v.mass), r_root=float(r[0] - 0.5 * width[0]),
                            r_tip=float(v.wing.tip_radius), r_m=float(v.thrusters.r_m),
                            rho=float(v.aero.rho))


from flapjax.vehicles.samara_dynamics import (  # noqa: E402
    FlightParameters,
    ReducedModel,
    flight_parameters,
    full_linearisation,
    passive_stability,
    reduced_linear_model,
    stability_map,
    vector_field,
)

__all__ = [
    "DEFAULTS", "PUBLISHED", "TRIM_EQUATIONS", "TRIM_FREE", "FlightParameters", "ReducedModel",
    "RotorDerivatives", "TipPropellers", "bemt_figures_of_merit", "closed_form_hover",
    "figures_of_merit", "flight_parameters", "full_linearisation", "hover_spin_rate",
    "induced_velocity", "passive_stability", "reduced_linear_model", "rotor_coefficients",
    "rotor_derivatives", "spinning_inertia", "stability_map", "vector_field", "vehicle",
]
