"""Bat (*Cynopterus brachyotis*) reduced-order model: segment surfaces, bones, forward flight.

Parameters (SPEC §5.5): about 34 g in all, 21 % of it in the wings (bones,
proximal heavier), span about 36 cm, mean chord about 6 cm, 9.57 Hz, flight
speed 4.75 m/s.  The measured kinematics are not public: the default wing is
:func:`flapjax.vehicles.bat.synthetic.synthetic_kinematics`; ``kinematics=``
takes a :class:`~flapjax.vehicles.bat.data.WingKinematics` or a CSV path
(:func:`flapjax.vehicles.bat.data.load_kinematics`).

The left wing is one :class:`~flapjax.vehicle.Surface` with one strip per
segment (the segment's mean chord and width, pitch axis at the quarter chord,
span origin at the segment's quarter-chord point), its hinge at the body origin
and ``S = B`` (``R_bs = I``), kinematics
:class:`~flapjax.kinematics.segments.SegmentKinematics` (a frame and a moving
point per strip, from the Fourier series), the cambered thin-plate coefficients
``C_L = A sin 2(α − α₀)``, ``C_D = B − C cos 2(α − α₀)`` (no bat fit is published
here: A = 1.8, the thin plate's, and B = 1.03, C = 0.97, a membrane's profile drag
0.06 at zero lift and the flat plate's 2.0 broadside), Kramer's rotational force
from the segment's pitch rate, and a uniform momentum-theory downwash for the
weight at the flight speed (:class:`~flapjax.aero.inflow.ForwardFlightInflow`);
the ``"mirror"`` pairing makes the right wing.  The surfaces carry no mass of
their own: the wing's inertia is its bones (``vehicle.wing_masses``, a
:class:`~flapjax.vehicles.bat.inertia.BoneMasses`: point masses that follow the
segments, with the trunk alone as the body).

Body frame: x forward, y left, z up; origin at the trunk's centre of mass (the
root body of the articulated model).  ``vehicle.mass`` is the whole bat,
``vehicle.inertia_b`` the whole bat's inertia at the cycle-mean wing pose about
the trunk's CoM; :func:`trunk` (and ``vehicle.wing_masses.body``) the trunk alone.

Controls (per side the same, :data:`flapjax.kinematics.segments.PARAM_NAMES`):
``frequency_hz``, ``amplitude_scale`` (oscillation of the pose about its cycle
mean), ``twist_rad`` (added washout, tip most) and ``camber_scale``.  The
reference operating point is level forward flight at ``vehicle.flight_speed``.
"""

from __future__ import annotations

import functools
import pathlib

import jax.numpy as jnp
import numpy as np

from flapjax.aero.blade_element import AeroModel
from flapjax.aero.coefficients import CamberedThinPlate
from flapjax.aero.inflow import ForwardFlightInflow
from flapjax.controls import ControlSpace
from flapjax.geometry.mass import Part, assemble, ellipsoid_of_revolution, point_mass, xp
from flapjax.geometry.planform import Wing
from flapjax.kinematics.segments import PARAM_NAMES, SegmentKinematics
from flapjax.metadata import VehicleInfo
from flapjax.vehicle import GRAVITY, Surface, Vehicle, as_array
from flapjax.vehicles.bat.data import WingKinematics, load_kinematics
from flapjax.vehicles.bat.inertia import BoneMasses
from flapjax.vehicles.bat.synthetic import bone_masses, synthetic_kinematics
from flapjax.vehicles.parameters import (
    array_module,
    build_compiled,
    float_arrays,
    origin,
    require,
    with_defaults,
)

TITLE = "Bat (Cynopterus brachyotis): articulated segment wings, forward flight"
BODY_AXES = "body axes (x forward, y left, z up), origin at the trunk's centre of mass"
SECTIONS = ("effectiveness", "sweep", "simulate", "montecarlo")

DEFAULTS = {
    "mass_g": 34.0,
    "wing_mass_fraction": 0.21,  # of the whole mass, both wings together
    "flight_speed": 4.75,  # m/s, the reference operating point
    "rho": 1.225,
    "lift_coefficient": 1.8,  # A
    "drag_coefficient_0": 1.03,  # B
    "drag_coefficient_2": 0.97,  # C
    "span_m": 0.36,
    "trunk_length_m": 0.09,
    "bone_offset_chord": 0.25,  # bones at the leading edge: 0.25 c ahead of the quarter chord
    "rotational": True,
}
_P, _C = "published", "chosen"
_R = "reduced-order bat model (Cynopterus brachyotis)"
#: name → (unit, provenance, source or reason); see the module docstring
PARAMETERS = {
    "mass_g": ("g", _P, f"{_R}, about 34 g"),
    "wing_mass_fraction": ("1", _P, f"{_R}, about 21 % of the mass in the wings"),
    "flight_speed": ("m/s", _P, f"{_R}, 4.75 m/s"),
    "rho": ("kg/m^3", _P, "standard sea-level air"),
    "lift_coefficient": ("1", _C, "A of the cambered thin plate (the publication's A, B, C are "
                         "not public here)"),
    "drag_coefficient_0": ("1", _C, "B of the cambered thin plate"),
    "drag_coefficient_2": ("1", _C, "C of the cambered thin plate"),
    "span_m": ("m", _P, f"{_R}, span about 36 cm"),
    "trunk_length_m": ("m", _C, "trunk ellipsoid length"),
    "bone_offset_chord": ("1", _C, "bones at the leading edge, 0.25 c ahead of the quarter chord"),
    "rotational": ("", _C, "rotational (Kramer) force on"),
}


class BatVehicle(Vehicle):
    """A :class:`~flapjax.vehicle.Vehicle` with its reference flight speed (m/s)."""

    flight_speed: jnp.ndarray = 4.75

    @property
    def reference_velocity_b(self):
        """Level forward flight at the reference speed, ``(V, 0, 0)`` m/s (:func:`flight_velocity`)."""
        return flight_velocity(self)

    @property
    def operating_point(self) -> str:
        return f"level forward flight at {float(self.flight_speed):.2f} m/s"


def check(p):
    """The physical checks (NumPy; scalars or arrays); the full parameter dict, defaults filled."""
    q = with_defaults(DEFAULTS, p, "bat")
    numbers = [name for name in q if name != "rotational"]
    require("bat", q, numbers, np.isfinite, "be finite")
    require("bat", q, [n for n in numbers if n not in ("bone_offset_chord", "drag_coefficient_2")],
            lambda x: x > 0, "be positive")
    require("bat", q, ("wing_mass_fraction",), lambda x: x < 1, "be below 1")
    return q


def as_kinematics(kinematics) -> WingKinematics:
    """``None`` → synthetic; a path → loaded; a :class:`WingKinematics` → checked."""
    if kinematics is None:
        return synthetic_kinematics()
    if isinstance(kinematics, str | pathlib.Path):
        return load_kinematics(kinematics)
    if isinstance(kinematics, WingKinematics):
        return kinematics.check()
    raise ValueError(f"kinematics must be None, a CSV path or WingKinematics, "
                     f"got {type(kinematics).__name__}")


def trunk(mass_g=DEFAULTS["mass_g"], wing_mass_fraction=DEFAULTS["wing_mass_fraction"],
          length=DEFAULTS["trunk_length_m"]):
    """The trunk alone: ``(mass kg, inertia about its CoM (3, 3) kg·m²)`` (an ellipsoid on x;
    traceable)."""
    if xp(mass_g, wing_mass_fraction, length) is np:
        mass_g, wing_mass_fraction, length = (float(x) for x in (mass_g, wing_mass_fraction,
                                                                  length))
    mass = 1e-3 * mass_g * (1.0 - wing_mass_fraction)
    part, _ = ellipsoid_of_revolution("trunk", mass, length, 0.0)
    return part.mass, part.inertia


def _surface(kin: WingKinematics, aero: AeroModel) -> Surface:
    coef = np.asarray(kin.coefficients, dtype=float)
    n = coef.shape[0]
    c_ref, w_ref = coef[:, 6, 0], coef[:, 7, 0]  # cycle-mean chord and width
    fields = dict(coefficients=coef, span_fraction=(np.arange(n) + 0.5) / n,
                  reference_chord=c_ref, reference_width=w_ref)
    SegmentKinematics(**fields).check("bat wing")  # on the NumPy values, inside a trace too
    seg = SegmentKinematics(**{k: as_array(v) for k, v in fields.items()})
    return Surface(planform=Wing(r=as_array(np.zeros(n)), chord=as_array(c_ref),
                                 width=as_array(w_ref), pitch_axis=0.25),
                   hinge_b=as_array(np.zeros(3)), R_bs=as_array(np.eye(3)), kinematics=seg,
                   aero=aero, mass=as_array(0.0), pairing="mirror", params=(0, len(PARAM_NAMES)),
                   name="wing")


@functools.lru_cache(maxsize=1)
def _synthetic() -> WingKinematics:
    """The default wing (its Fourier fit computed once per process)."""
    return synthetic_kinematics()


def _controls(frequency):
    n = len(PARAM_NAMES)
    eye = np.eye(n)
    zero = np.zeros(n)
    nominal = np.array([frequency, 1.0, 0.0, 1.0])
    ranges = np.array([[0.8 * frequency, 1.2 * frequency], [0.8, 1.2],
                       [-np.deg2rad(10.0), np.deg2rad(10.0)], [0.0, 1.5]])
    limits = np.array([[0.0, np.inf], [0.0, 3.0], [-np.pi / 2, np.pi / 2], [-5.0, 5.0]])
    return ControlSpace(names=PARAM_NAMES, units=("Hz", "1", "rad", "1"),
                        nominal=jnp.asarray(nominal), ranges=jnp.asarray(ranges),
                        limits=jnp.asarray(limits), A_left=jnp.asarray(eye),
                        b_left=jnp.asarray(zero), A_right=jnp.asarray(eye),
                        b_right=jnp.asarray(zero), active=tuple(range(n)))


def _assemble(p, kin: WingKinematics, built) -> BatVehicle:
    """The bat of the full parameter dict ``p`` (traceable) and the wing ``kin`` (concrete)."""
    x = array_module(p)
    mass = 1e-3 * p["mass_g"]
    weight = mass * GRAVITY
    disc = np.pi * p["span_m"] ** 2 / 4.0
    aero = AeroModel(CamberedThinPlate(p["lift_coefficient"], p["drag_coefficient_0"],
                                       p["drag_coefficient_2"]), rho=p["rho"],
                     rotational=bool(p["rotational"]),
                     inflow=ForwardFlightInflow(as_array(weight), as_array(disc)))
    n = kin.n_segments
    wing_mass = 0.5 * p["wing_mass_fraction"] * mass
    masses = np.asarray(kin.masses) if kin.masses is not None else bone_masses(n, wing_mass)
    keep = np.ones(n, bool) if kin.masses is None else np.asarray(kin.masses) > 0
    coef = np.asarray(kin.coefficients)
    offset = x.stack([p["bone_offset_chord"] * coef[:, 6, 0], 0.0 * coef[:, 6, 0],
                      0.0 * coef[:, 6, 0]], axis=1)
    # whole-bat inertia with the bones at their cycle-mean points (both wings)
    t_mass, t_inertia = trunk(p["mass_g"], p["wing_mass_fraction"], p["trunk_length_m"])
    parts = [Part("trunk", t_mass, np.zeros(3), t_inertia)]
    parts += [point_mass(f"bone{k}", masses[k], coef[k, :3, 0] * [1.0, sgn, 1.0])
              for k in range(n) for sgn in (1.0, -1.0) if keep[k]]
    _, _, inertia = assemble(parts)
    # the bat is mirror-symmetric: (I + S I S)/2, S = diag(1, −1, 1), leaves every entry as it
    # is but I_xy, I_yz, which it makes exactly 0 (a traced assembly sums in another order and
    # leaves ~1e-18 of round-off there, which would couple roll and yaw)
    mirror = np.diag([1.0, -1.0, 1.0])
    inertia = 0.5 * (inertia + mirror @ inertia @ mirror)
    total = t_mass + 2 * masses.sum()
    bones = BoneMasses(masses=as_array(masses), offset_g=as_array(offset),
                       body_mass=as_array(t_mass), body_inertia=as_array(t_inertia))
    info = VehicleInfo(title=TITLE, body_axes=BODY_AXES, sections=SECTIONS,
                       trim_inputs=("frequency_hz", "amplitude_scale", "twist_rad"))
    return BatVehicle(name="bat", mass=as_array(total), inertia_b=as_array(inertia),
                      attitude_wb=as_array(np.eye(3)), surfaces=(_surface(kin, aero),),
                      controls=_controls(kin.frequency_hz), info=info, wing_masses=bones,
                      flight_speed=as_array(p["flight_speed"]), origin=built)


def build(p, n_strips: int = 0) -> BatVehicle:
    """The bat with the default (synthetic) wing from the full parameter dict ``p`` (pure
    ``jax.numpy``; no checks; ``n_strips`` unused: one strip per segment of the wing)."""
    del n_strips
    q = float_arrays(p)
    return _assemble(q, _synthetic(), origin("bat", q))


def vehicle(kinematics=None, **overrides) -> BatVehicle:
    """The bat preset; ``overrides`` replace any key of :data:`DEFAULTS`."""
    p = check(overrides)
    if kinematics is None:
        return build_compiled(build, p, 0).check()  # build records the origin
    out = _assemble(p, as_kinematics(kinematics), None)
    out.check()
    return out


def flight_velocity(vehicle: BatVehicle):
    """Body velocity of level forward flight at the reference speed, ``(V, 0, 0)`` m/s."""
    return jnp.stack([vehicle.flight_speed, 0.0 * vehicle.flight_speed, 0.0 * vehicle.flight_speed])
