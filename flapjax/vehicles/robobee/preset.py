"""RoboBee (Harvard): piezo-driven stroke, passive wing pitch, centre of pressure moving with α.

Parameters: ``shared/params/robobee.md`` (one consistent set; the vehicle changed
between papers).  Published, with provenance:

* body mass 80 mg (Ma et al. 2013); body inertia diag(1.42, 1.34, 0.45)e-9 kg·m²
  (public RoboBee simulators; Fuller et al. use diag(1.5, 1.5, 0.5)e-9);
* flapping (drive) frequency 120 Hz (Ma et al. 2013);
* wing length 15 mm, root 3 mm from the body axis (Fuller et al.); area 54.4 mm²,
  r̂₂ = 0.551 (Jafferis et al. 2016; Whitney & Wood planform);
* coefficients ``C_L = 1.8 sin 2α``, ``C_D = 1.9 − 1.5 cos 2α``; chordwise centre
  of pressure ``d̂_cp = 0.82 |α|/π + 0.05`` (Dickson et al., as used by Whitney &
  Wood 2010);
* rotational damping about the span, ``C_rd`` in the 2–5 range of Whitney & Wood;
* hinge stiffness 1e-5 N·m/rad (polyimide flexure estimate, 1.1e-5; public models
  0.75–1.1e-5) and damping 4.5e-9 N·m·s/rad (public models);
* stroke actuator as a second-order system, natural frequency 180 Hz, damping
  ratio 0.2 (Steinmeyer et al. 2019, lumped piezo + transmission + wing);
* the stroke plane 7 mm above the CoM (Fuller et al.'s wing aerodynamic centre height).

Chosen here (not in the sources; each overridable):

* ``wing_mass = 0.75 mg`` per wing, so that the thin-plate wing's stroke inertia
  about the hinge is 51 mg·mm², the published value (the "about 1 mg" of public
  models gives 68 mg·mm²);
* ``rotational_damping = 5`` (the upper end of the quoted range);
* the pitch axis (flexure) at the leading edge, ``pitch_axis = 0``;
* the wing's pitch at rest with its chord along the stroke-plane normal
  (``α = 0``: the hinge's rest angle, so air and inertia alone feather the wing);
* added mass on (it enters the hinge equation);
* the stroke's travel ``max_stroke_deg = 75``: a steady stroke whose peak
  ``|H| (φ₀ ± φ_r/2) + |φ_p|`` exceeds it saturates the transmission
  (:func:`stroke_peak`; the control limits follow from it).

Frames: body axes x forward, y left, z up (dorsal, along the stroke-plane
normal; the body hangs below the wings).  The wings' stroke plane is the body
x–y plane; each wing's hinge (stroke axis) is at ``(0, ±3 mm, +7 mm)``.

Controls (SPEC §2.3; rad): ``phi0`` the nominal stroke command amplitude,
``phi_p`` the pitch input, ``phi_r`` the roll input.  Left wing (first member):
``A = φ₀ + φ_r/2``; right wing ``A = φ₀ − φ_r/2``; both ``φ̄ = −φ_p``; the
command is ``A sin(2π f t) + φ̄``, filtered by the actuator.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from flapjax.actuators import PassiveHinge, SecondOrderActuator
from flapjax.aero.blade_element import AeroModel, LinearCentreOfPressure
from flapjax.aero.coefficients import ThinPlate
from flapjax.controls import ControlSpace
from flapjax.geometry.planform import beta_planform, check_beta
from flapjax.kinematics.held import HeldAngles
from flapjax.metadata import VehicleInfo
from flapjax.vehicle import Surface, Vehicle, as_array
from flapjax.vehicles.parameters import (
    build_compiled,
    float_arrays,
    origin,
    positive,
    require,
    require_mass_above_wings,
    unsteady_variant,
    with_defaults,
)

DEG = np.pi / 180.0

DEFAULTS = dict(
    mass=80e-6,  # kg, total
    inertia_xx=1.42e-9, inertia_yy=1.34e-9, inertia_zz=0.45e-9,  # kg·m²
    frequency=120.0,  # Hz, drive
    wing_length=15e-3, wing_area=54.4e-6, r2_hat=0.551,  # m, m²
    root_offset=3e-3,  # m, hinge from the body axis
    stroke_plane_height=7e-3,  # m, above the CoM
    wing_mass=0.75e-6,  # kg, each
    pitch_axis=0.0,  # flexure at the leading edge
    hinge_stiffness=1e-5,  # N·m/rad
    hinge_damping=4.5e-9,  # N·m·s/rad
    actuator_frequency=180.0,  # Hz
    actuator_damping_ratio=0.2,
    rotational_damping=5.0,  # C_rd
    lift_coefficient=1.8, drag_coefficient_0=1.9, drag_coefficient_2=1.5,
    max_stroke_deg=75.0,
    rho=1.225,
)

PARAM_NAMES = HeldAngles.param_names + ("amplitude", "bias", "drive_frequency", "phase")
INPUTS = ("phi0", "phi_p", "phi_r")
BODY_AXES = "body axes (x forward, y left, z up along the stroke-plane normal)"
TITLE = "RoboBee (Harvard): piezo stroke actuators, passive wing pitch"  # as the registry's
SECTIONS = ("effectiveness", "sweep", "trim", "linearize", "simulate")
INFO = VehicleInfo(title=TITLE, body_axes=BODY_AXES, trim_inputs=INPUTS,
                   trim_equations=("Fz", "Mx", "My"), sections=SECTIONS)
_POSITIVE = ("mass", "inertia_xx", "inertia_yy", "inertia_zz", "frequency", "wing_length",
             "wing_area", "wing_mass", "hinge_stiffness", "actuator_frequency",
             "actuator_damping_ratio", "max_stroke_deg", "rho", "lift_coefficient")
_NONNEGATIVE = ("root_offset", "hinge_damping", "rotational_damping", "drag_coefficient_0",
                "drag_coefficient_2")
_P, _C = "published", "chosen"
_MD = "shared/params/robobee.md"
#: name → (unit, provenance, source or reason); see the module docstring
PARAMETERS = dict(
    mass=("kg", _P, "Ma et al. 2013 (Science 340:603), 80 mg"),
    inertia_xx=("kg*m^2", _P, "public RoboBee simulators (Fuller et al.: 1.5e-9)"),
    inertia_yy=("kg*m^2", _P, "public RoboBee simulators (Fuller et al.: 1.5e-9)"),
    inertia_zz=("kg*m^2", _P, "public RoboBee simulators (Fuller et al.: 0.5e-9)"),
    frequency=("Hz", _P, "Ma et al. 2013, drive frequency"),
    wing_length=("m", _P, "Fuller et al."),
    wing_area=("m^2", _P, "Jafferis et al. 2016"),
    r2_hat=("1", _P, "Jafferis et al. 2016 / Whitney & Wood planform"),
    root_offset=("m", _P, "Fuller et al. (about 3 mm from the body axis)"),
    stroke_plane_height=("m", _P, "Fuller et al.'s wing aerodynamic centre above the CoM (7 mm)"),
    wing_mass=("kg", _C, "0.75 mg makes the thin-plate wing's stroke inertia the published "
               "51 mg*mm^2 (Jafferis et al. 2016)"),
    pitch_axis=("1", _C, "flexure at the leading edge"),
    hinge_stiffness=("N*m/rad", _P, "polyimide flexure estimate 1.1e-5; public models "
                     "0.75-1.1e-5"),
    hinge_damping=("N*m*s/rad", _P, "public RoboBee models"),
    actuator_frequency=("Hz", _P, "Steinmeyer et al. 2019 lumped piezo model"),
    actuator_damping_ratio=("1", _P, "Steinmeyer et al. 2019 lumped piezo model"),
    rotational_damping=("1", _C, "C_rd at the upper end of Whitney & Wood's 2-5"),
    lift_coefficient=("1", _P, "C_L = A sin 2a, Dickinson-style fit used for RoboBee BET"),
    drag_coefficient_0=("1", _P, "C_D = B - C cos 2a, Dickinson-style fit used for RoboBee BET"),
    drag_coefficient_2=("1", _P, "C_D = B - C cos 2a, Dickinson-style fit used for RoboBee BET"),
    max_stroke_deg=("deg", _C, "transmission travel, so the control limits follow"),
    rho=("kg/m^3", _P, "standard sea-level air"),
)


def check(p):
    """The physical checks (NumPy; scalars or arrays); the full parameter dict, defaults filled."""
    p = with_defaults(DEFAULTS, p, "robobee")
    require("robobee", p, _POSITIVE, positive, "be positive and finite")
    require("robobee", p, _NONNEGATIVE, lambda x: np.isfinite(x) & (x >= 0), "be finite and ≥ 0")
    require("robobee", p, ("stroke_plane_height",), np.isfinite, "be finite")
    require("robobee", p, ("pitch_axis",), lambda x: (x >= 0.0) & (x <= 1.0),
            "lie on the chord (0..1)")
    require("robobee", p, ("max_stroke_deg",), lambda x: x < 90.0,
            "be below 90 deg (the wing would enter the body)")
    require_mass_above_wings("robobee", p)
    check_beta(p["r2_hat"])
    return p


def actuator(p=None) -> SecondOrderActuator:
    """The stroke actuator of the left wing's surface (each member carries its own states)."""
    p = {**DEFAULTS, **(p or {})}
    i = PARAM_NAMES.index("amplitude")
    return SecondOrderActuator(omega_n=as_array(2 * jnp.pi * as_array(p["actuator_frequency"])),
                               zeta=as_array(p["actuator_damping_ratio"]), gain=as_array(1.0),
                               surface=0, coordinate="stroke", params=(i, i + 4))


def _controls(p, gain):
    """The (φ₀, φ_p, φ_r) map and limits that keep the steady stroke inside its travel."""
    n = len(PARAM_NAMES)
    amp, bias = PARAM_NAMES.index("amplitude"), PARAM_NAMES.index("bias")
    a_l, a_r = np.zeros((n, 3)), np.zeros((n, 3))
    for a, roll in ((a_l, 0.5), (a_r, -0.5)):
        a[amp, 0], a[bias, 1], a[amp, 2] = 1.0, -1.0, roll
    e = np.zeros(n)
    e[PARAM_NAMES.index("frequency")] = e[PARAM_NAMES.index("drive_frequency")] = 1.0
    b = as_array(p["frequency"]) * e
    travel = as_array(p["max_stroke_deg"]) * DEG
    one = jnp.ones_like(travel)
    limits = [(0.0 * one, travel / gain), (-travel, travel), (-2 * travel / gain, 2 * travel / gain)]
    ranges = [(0.25 * travel / gain, 0.9 * travel / gain), (-0.1 * travel, 0.1 * travel),
              (-0.2 * travel / gain, 0.2 * travel / gain)]
    return ControlSpace(names=INPUTS, units=("rad",) * 3,
                        nominal=jnp.stack([0.6 * travel / gain, 0.0 * one, 0.0 * one]),
                        ranges=jnp.stack([jnp.stack(r) for r in ranges]),
                        limits=jnp.stack([jnp.stack(r) for r in limits]),
                        A_left=jnp.asarray(a_l), b_left=b, A_right=jnp.asarray(a_r), b_right=b,
                        active=tuple(int(i) for i in np.flatnonzero(
                            (np.abs(a_l) + np.abs(a_r)).sum(1))))


def build(p, n_strips: int = 6) -> Vehicle:
    """The RoboBee from the full parameter dict ``p`` (pure ``jax.numpy``; no checks)."""
    p = float_arrays(p)
    aero = AeroModel(ThinPlate(p["lift_coefficient"], p["drag_coefficient_0"],
                               p["drag_coefficient_2"]), rho=p["rho"],
                     centre_of_pressure=LinearCentreOfPressure(), added_mass=True,
                     rotational_damping=p["rotational_damping"])
    zero = 0.0 * p["root_offset"]
    wing = Surface(
        planform=beta_planform(p["wing_length"], p["wing_area"], p["r2_hat"], n_strips=n_strips,
                               pitch_axis=p["pitch_axis"]),
        hinge_b=jnp.stack([zero, p["root_offset"], p["stroke_plane_height"]]),
        R_bs=as_array(np.eye(3)), kinematics=HeldAngles(), aero=aero,
        mass=p["wing_mass"], pairing="mirror", params=(0, 4),
    )
    act = actuator(p)
    hinge = PassiveHinge(stiffness=p["hinge_stiffness"], damping=p["hinge_damping"], surface=0,
                         coordinate="pitch", params=None)
    gain, _ = act.response(p["frequency"])
    return Vehicle(
        name="robobee", mass=p["mass"],
        inertia_b=jnp.diag(jnp.stack([p["inertia_xx"], p["inertia_yy"], p["inertia_zz"]])),
        attitude_wb=as_array(np.eye(3)), surfaces=(wing,), actuators=(act, hinge),
        controls=_controls(p, gain), info=INFO,
        origin=origin("robobee", p, options=(("n_strips", n_strips),)),
    )


def vehicle(n_strips: int = 6, *, unsteady=False, **overrides) -> Vehicle:
    """The RoboBee preset; ``overrides`` replace any key of ``DEFAULTS`` (SI, degrees where named).

    ``unsteady``: ``True`` (or a :class:`~flapjax.aero.unsteady.Wagner`) gives the wing the
    unsteady strip model (:mod:`flapjax.aero.unsteady`), whose states join the vehicle's.
    """
    if unsteady is not False:
        return unsteady_variant(vehicle(n_strips, **overrides), unsteady)
    return build_compiled(build, check(overrides), n_strips).check()  # build records the origin


def stroke_peak(vehicle, u):
    """Peak steady stroke angle (rad) of either wing, ``|H| (φ₀ ± φ_r/2) + |φ_p|``."""
    act = vehicle.actuators[0]
    p_left, p_right = vehicle.controls.wing_params(jnp.asarray(u, dtype=float))
    gain, _ = act.response(p_left[act.params[0] + 2])
    peak = [gain * jnp.abs(act.take(p)[0]) + jnp.abs(act.take(p)[1]) for p in (p_left, p_right)]
    return jnp.maximum(*peak)
