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
The rotor's coefficients, derivatives and figures of merit are in
:mod:`~flapjax.vehicles.samara.rotor`, the flight dynamics of the spinning
vehicle in :mod:`~flapjax.vehicles.samara.dynamics`, the reduced near-hover
model and its passive stability in :mod:`~flapjax.vehicles.samara.reduced` and
:mod:`~flapjax.vehicles.samara.stability`, the NDI/INDI controller in
:mod:`~flapjax.vehicles.samara.controller` and
:mod:`~flapjax.vehicles.samara.closed_loop` (all re-exported by the package).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from flapjax.aero.blade_element import AeroModel
from flapjax.aero.coefficients import SamaraFlatPlate
from flapjax.aero.inflow import MomentumInflow
from flapjax.aero.scaled import Scaled
from flapjax.controls import ControlSpace
from flapjax.geometry import mass as massprops
from flapjax.geometry.planform import Wing
from flapjax.kinematics.revolving import RevolvingKinematics
from flapjax.metadata import VehicleInfo
from flapjax.vehicle import AbstractThruster, Surface, Vehicle, as_array
from flapjax.vehicles.parameters import (
    array_module,
    build_compiled,
    float_arrays,
    origin,
    positive,
    require,
    unscaled,
    with_defaults,
)
from flapjax.vehicles.samara import SECTIONS, TITLE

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
    lift_scale=1.0,  # factors on the published samara_flat_plate C_L and C_D
    drag_scale=1.0,
)
_P, _C = "published", "chosen"
_B = "Bai et al. 2022"
_COMPONENT = "component model summing to the published 35.1 g"
#: name → (unit, provenance, source or reason); see the module docstring
PARAMETERS = dict(
    r_root=("m", _P, _B), r_tip=("m", _P, _B),
    chord_root=("m", _C, "read off the publication's optimised-wing figure (approximate)"),
    chord_tip=("m", _C, "read off the publication's optimised-wing figure (approximate)"),
    blade_pitch_deg=("deg", _P, f"{_B}, optimised wing"),
    wing_mass=("kg", _C, _COMPONENT), motor_mass=("kg", _C, _COMPONENT),
    body_mass=("kg", _C, _COMPONENT), body_radius=("m", _C, _COMPONENT),
    body_height=("m", _C, _COMPONENT), body_offset=("m", _C, _COMPONENT),
    r_m=("m", _C, "propellers near the tips"),
    kappa_p=("m", _P, f"c_tau / c_T of the propellers ({_B})"),
    pitch_axis=("1", _C, "quarter chord"), rho=("kg/m^3", _P, "standard sea-level air"),
    spin_rate=("rad/s", _C, "nominal spin, the trim's start"),
    inflow=("", _C, "momentum-theory inflow on (the BEMT of the publication)"),
    lift_scale=("1", _C, "1: the published samara_flat_plate fit unscaled (a factor on C_L)"),
    drag_scale=("1", _C, "1: the published samara_flat_plate fit unscaled (a factor on C_D)"),
)

TRIM_FREE = ("spin_rate", "thrust")  # hover-trim inputs (flapjax.analysis.trim)
TRIM_EQUATIONS = ("Fz", "Mz")
INFO = VehicleInfo(title=TITLE, trim_inputs=TRIM_FREE, trim_equations=TRIM_EQUATIONS,
                   sections=SECTIONS)


class TipPropellers(AbstractThruster):
    """Two level propellers at ``r_m`` on the blades' span axes, riding on the blades.

    At blade 1's stroke angle ``φ`` (``2π f t`` for the revolving blade of the
    non-spinning frame, 0 for the blade held in the spinning frame of
    :mod:`~flapjax.vehicles.samara.spinning`) blade 1 spans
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
        kin = vehicle.kinematics
        phi = kin.angles(kin.frequency(p_left) * t, p_left)[0]  # the propellers ride on blade 1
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


_POSITIVE = ("r_tip", "chord_root", "chord_tip", "wing_mass", "motor_mass", "body_mass",
             "body_radius", "body_height", "r_m", "rho", "spin_rate", "lift_scale", "drag_scale")


def check_positive(name, value):
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"samara: {name} must be positive and finite, got {value!r}")
    return value


def check(p):
    """The physical checks (NumPy; scalars or arrays); the full parameter dict, defaults filled."""
    p = with_defaults(DEFAULTS, p, "samara")
    require("samara", p, _POSITIVE, positive, "be positive and finite")
    require("samara", p, ("r_root",), lambda x: np.isfinite(x) & (x >= 0), "be ≥ 0", " m")
    root, tip = np.broadcast_arrays(np.asarray(p["r_root"], float), np.asarray(p["r_tip"], float))
    if np.any(root >= tip):
        k = int(np.flatnonzero((root >= tip).reshape(-1))[0])
        r, t = (p["r_root"], p["r_tip"]) if root.ndim == 0 else (
            float(root.reshape(-1)[k]), float(tip.reshape(-1)[k]))
        raise ValueError(f"samara: r_root = {r!r} m must be smaller than r_tip = {t!r} m")
    require("samara", p, ("blade_pitch_deg",), lambda x: (x > -90.0) & (x < 90.0),
            "lie in (-90, 90) deg")
    require("samara", p, ("body_offset", "kappa_p"), np.isfinite, "be finite")
    return p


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
    xn = array_module(p)
    x, w = np.polynomial.legendre.leggauss(n)
    s = 0.5 * (x + 1.0)
    r = p["r_root"] + (p["r_tip"] - p["r_root"]) * s
    c = p["chord_root"] + (p["chord_tip"] - p["chord_root"]) * s
    dm = p["wing_mass"] * (w * c) / xn.sum(w * c)
    y = sign * r
    y_com = xn.sum(dm * y) / p["wing_mass"]
    com = xn.stack([0.0 * y_com, y_com, 0.0 * y_com])
    iyy = xn.sum(dm * c**2) / 12.0  # chordwise extent (x)
    ixx = xn.sum(dm * (y - com[1]) ** 2)
    inertia = xn.diag(xn.stack([ixx, iyy, ixx + iyy]))
    return massprops.Part(name, p["wing_mass"], com, inertia)


def component_model(p, wings: str = "plates"):
    """Parts in the spinning frame at phase 0 (blade 1 along +y), rotor plane z = 0.

    ``wings="plates"``: each wing a plate along its span axis; ``"hub"``: a point
    mass at the hub (the convention of the free-flight dynamics, which adds the
    distributed wings itself).  Returns ``(mass, com, inertia about the CoM)``.
    """
    if wings not in ("plates", "hub"):
        raise ValueError(f"samara: wings must be 'plates' or 'hub', got {wings!r}")
    xn = array_module(p)
    rad, h, zero = p["body_radius"], p["body_height"], 0.0 * p["body_offset"]
    i_t = p["body_mass"] * (3 * rad**2 + h**2) / 12.0
    body = massprops.Part(
        "body", p["body_mass"], xn.stack([zero, zero, -p["body_offset"]]),
        xn.diag(xn.stack([i_t, i_t, 0.5 * p["body_mass"] * rad**2])),
    )
    parts = [
        body,
        *((_wing_part("wing 1", p, +1.0), _wing_part("wing 2", p, -1.0)) if wings == "plates"
          else (massprops.point_mass(f"wing {k}", p["wing_mass"], [zero, zero, zero])
                for k in (1, 2))),
        massprops.point_mass("motor 1", p["motor_mass"], [zero, p["r_m"], zero]),
        massprops.point_mass("motor 2", p["motor_mass"], [zero, -p["r_m"], zero]),
    ]
    return massprops.assemble(parts)


def controls(p) -> ControlSpace:
    """``(spin_rate, thrust, d_thrust)`` → per-wing ``(pitch, frequency)``."""
    a = np.zeros((2, 3))
    a[1, 0] = 1.0 / (2.0 * np.pi)
    pitch = jnp.asarray(p["blade_pitch_deg"] * DEG)
    b = jnp.stack([pitch, 0.0 * pitch])
    spin = jnp.asarray(p["spin_rate"])
    return ControlSpace(
        names=("spin_rate", "thrust", "d_thrust"),
        units=("rad/s", "N", "N"),
        nominal=jnp.stack([spin, 0.5 * PUBLISHED["C_Q"] * spin**2 / (2 * p["r_m"]), 0.0 * spin]),
        ranges=jnp.asarray([[10.0, 40.0], [0.0, 0.1], [-0.05, 0.05]]),
        limits=jnp.asarray([[0.0, 1.0e3], [-1.0, 1.0], [-2.0, 2.0]]),
        A_left=jnp.asarray(a), b_left=jnp.asarray(b),
        A_right=jnp.asarray(a), b_right=jnp.asarray(b),
        active=tuple(int(i) for i in np.flatnonzero(np.abs(a).sum(1))),
    )


def build(p, n_strips: int = 20) -> Vehicle:
    """The samara from the full parameter dict ``p`` (pure ``jax.numpy``; no checks)."""
    # the published fit as it stands: on the rotor the flow meets the blade at 7–13° in hover,
    # far from 0° and 90° where the lift closure of the symmetric fits acts (it would take up
    # to 0.05 off C_L at these angles); unwrapped at scales of exactly 1 (read before any
    # conversion: build_compiled keeps them concrete)
    bare = unscaled(p)
    p = float_arrays(p)
    mass, com, inertia = component_model(p)
    i_d = 0.5 * (inertia[0, 0] + inertia[1, 1])  # revolution average in the non-spinning frame
    coefficients = SamaraFlatPlate(closure_power=0)
    if not bare:
        coefficients = Scaled(coefficients, p["lift_scale"], p["drag_scale"])
    aero = AeroModel(coefficients, rho=p["rho"],
                     inflow=MomentumInflow(n_blades=2) if p["inflow"] else None)
    blade = Surface(
        planform=planform(p, n_strips),
        hinge_b=-com,
        R_bs=as_array(np.eye(3)),
        kinematics=RevolvingKinematics(),
        aero=aero,
        mass=p["wing_mass"],
        pairing="rotor",
        name="blade",
    )
    return Vehicle(
        name="samara",
        mass=mass,
        inertia_b=jnp.diag(jnp.stack([i_d, i_d, inertia[2, 2]])),
        attitude_wb=as_array(np.eye(3)),
        surfaces=(blade,),
        controls=controls(p),
        thrusters=TipPropellers(r_m=p["r_m"], kappa_p=p["kappa_p"]),
        info=INFO,
        origin=origin("samara", p, options=(("n_strips", n_strips),)),
    )


def vehicle(n_strips: int = 20, **overrides) -> Vehicle:
    """The samara preset.  ``overrides`` replace any key of ``DEFAULTS`` (SI, degrees named)."""
    if n_strips < 1:
        raise ValueError(f"samara: n_strips must be ≥ 1, got {n_strips}")
    return build_compiled(build, check(overrides), int(n_strips),  # build records the origin
                          structural=("lift_scale", "drag_scale")).check()


def spinning_inertia(**overrides):
    """Inertia ``diag(I_x, I_y, I_z)`` (kg·m²) in the spinning frame C (blade 1 along +y_c)."""
    return component_model(check(overrides))[2]
