"""Hawkmoth *Manduca sexta* (Kim & Han, control effectiveness by a multibody model).

Published (Kim & Han): wing mass 48.33 mg, span R = 48.30 mm, mean chord
18.09 mm, area 883.75 mm², r̂₂ = 0.51; body mass 1456.33 mg (wings included),
length 40.16 mm, head 34.01 mg, thorax 481.98 mg, abdomen 843.67 mg as
ellipsoids of revolution; 26 Hz; five strips per wing; nominal
φ_amp = 55°, α_amp = 45°, θ_amp = 0°, biases 0°; coefficients
``usherwood_hawkmoth``.

Chosen here (not in the source; every value overridable):

* segment lengths head 5.0 mm, thorax 12.0 mm, abdomen 23.16 mm (summing to the
  body length), laid head-first along body x; radii from the masses at a tissue
  density of 1100 kg/m³ (head 1.72 mm, thorax 4.17 mm, abdomen 3.98 mm);
* a ``mass`` override (total) scales head, thorax and abdomen alike; the
  published segment masses sum with the wings to 1456.32 mg, so the defaults
  are unchanged to 0.01 mg;
* wings hinged on the thorax's upper surface at its centre; for the centre of
  mass the wings count as point masses at their hinges.  This puts the hinge
  (+9.99, 0, +3.90) mm from the CoM along and above the long axis, which is
  ``hinge_b = (+2.53, 0, +10.42) mm`` in the body axes below (see
  :func:`vehicle`; the value is computed, not typed in);
* the body's long axis inclined ``body_axis_angle_deg = 55°`` nose-up to the
  stroke plane (hovering *Manduca* holds its body about 40° nose-up with the
  stroke plane about 15° to the horizontal, front edge down);
* pitch axis at the quarter chord (so ``C_rot = π/2``); β-distribution
  planform through Ellington's ``r̂₂ = 0.929 r̂₁^0.732``.

Body axes (as the publication's Fig. 2): the body frame B is attached to the
centre of mass and is *parallel to the stroke-plane frame* — ``x_b`` forward
along the stroke plane, ``y_b`` left, ``z_b`` along the stroke-plane normal
(``R_bs = 1``), so ``Fz`` is the lift and ``Fx`` the forward force.  In hover the
stroke plane is horizontal (``stroke_plane_angle_deg = 0``; a positive value
tips its front edge down, i.e. pitches the body nose-down).  The segments keep
their physical layout along the long axis, which lies at ``body_axis_angle_deg``
nose-up in B: the inertia tensor in B is therefore *not* diagonal (its x–z
product of inertia is non-zero).  :meth:`flapjax.vehicle.Vehicle.in_body_axes`
re-expresses the same physical vehicle in other body axes, e.g. the anatomical
ones (``rot_y(body_axis_angle)``).
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.actuators import PassiveHinge
from flapjax.aero.blade_element import AeroModel, LinearCentreOfPressure
from flapjax.aero.coefficients import UsherwoodHawkmoth
from flapjax.aero.scaled import Scaled
from flapjax.controls import symmetric_antisymmetric
from flapjax.dynamics.wings import wing_mass_properties
from flapjax.frames import euler_zyx_to_rotmat, rot_y
from flapjax.geometry.planform import beta_planform, check_beta
from flapjax.kinematics.harmonic import HarmonicKinematics
from flapjax.metadata import VehicleInfo
from flapjax.vehicle import Surface, Vehicle, as_array
from flapjax.vehicles.hawkmoth import SECTIONS, TITLE
from flapjax.vehicles.parameters import (
    build_compiled,
    float_arrays,
    origin,
    positive,
    require,
    require_mass_above_wings,
    unscaled,
    unsteady_variant,
    with_defaults,
)

DEG = np.pi / 180.0

DEFAULTS = dict(
    mass=1456.33e-6,  # kg, total with wings
    wing_mass=48.33e-6,  # kg, each
    wing_length=48.30e-3,  # m
    wing_area=883.75e-6,  # m²
    r2_hat=0.51,
    head_mass=34.01e-6,
    thorax_mass=481.98e-6,
    abdomen_mass=843.67e-6,
    head_length=5.0e-3,
    thorax_length=12.0e-3,
    abdomen_length=23.16e-3,
    tissue_density=1100.0,
    frequency=26.0,  # Hz
    body_axis_angle_deg=55.0,  # long axis to the stroke plane, nose-up
    stroke_plane_angle_deg=0.0,  # to the horizontal in hover, front edge down
    pitch_axis=0.25,
    rho=1.225,
    lift_scale=1.0,  # factors on the published fit's C_L and C_D
    drag_scale=1.0,
)

_SYM = ("phi_amp", "phi0", "alpha_amp", "alpha0", "theta_amp", "theta0")
_NOMINAL_DEG = dict(phi_amp=55.0, alpha_amp=45.0)
_RANGE_DEG = dict(phi_amp=(30.0, 80.0), alpha_amp=(20.0, 70.0))
_LIMITS_DEG = dict(phi_amp=(-180.0, 180.0), alpha_amp=(-90.0, 90.0))
BODY_AXES = "body axes parallel to the stroke plane (x forward, y left, z along its normal)"
TRIM_FREE = ("phi_amp", "phi0", "alpha0")  # hover-trim inputs (flapjax.analysis.trim)
INFO = VehicleInfo(title=TITLE, body_axes=BODY_AXES, trim_inputs=TRIM_FREE, sections=SECTIONS)


def _inputs():
    inputs = {}
    for name in _SYM:
        lim = _LIMITS_DEG.get(name, (-180.0, 180.0))
        inputs[name] = dict(
            param=name, kind="sym", unit="rad", nominal=_NOMINAL_DEG.get(name, 0.0) * DEG,
            range=tuple(x * DEG for x in _RANGE_DEG.get(name, (-25.0, 25.0))),
            limits=tuple(x * DEG for x in lim),
        )
    for name in _SYM:
        lim = _LIMITS_DEG.get(name, (-180.0, 180.0))
        inputs["d_" + name] = dict(
            param=name, kind="anti", unit="rad", nominal=0.0,
            range=(-25.0 * DEG, 25.0 * DEG),
            limits=(2 * lim[0] * DEG, 2 * lim[1] * DEG),
        )
    return inputs


_P, _C = "published", "chosen"
_KH = "Kim & Han"
#: name → (unit, provenance, source or reason); see the module docstring
PARAMETERS = dict(
    mass=("kg", _P, f"{_KH}, 1456.33 mg with the wings"),
    wing_mass=("kg", _P, f"{_KH}, 48.33 mg each"),
    wing_length=("m", _P, f"{_KH}, R = 48.30 mm"),
    wing_area=("m^2", _P, f"{_KH}, 883.75 mm^2"),
    r2_hat=("1", _P, f"{_KH}"),
    head_mass=("kg", _P, f"{_KH}"),
    thorax_mass=("kg", _P, f"{_KH}"),
    abdomen_mass=("kg", _P, f"{_KH}"),
    head_length=("m", _C, "segment lengths summing to the published 40.16 mm body length"),
    thorax_length=("m", _C, "segment lengths summing to the published 40.16 mm body length"),
    abdomen_length=("m", _C, "segment lengths summing to the published 40.16 mm body length"),
    tissue_density=("kg/m^3", _C, "insect tissue; gives the segments' radii from their masses"),
    frequency=("Hz", _P, f"{_KH}, 26 Hz"),
    body_axis_angle_deg=("deg", _C, "hovering Manduca: body about 40 deg nose-up, stroke plane "
                         "about 15 deg"),
    stroke_plane_angle_deg=("deg", _C, "stroke plane horizontal in hover"),
    pitch_axis=("1", _C, "quarter chord, so C_rot = pi/2"),
    rho=("kg/m^3", _P, "standard sea-level air"),
    lift_scale=("1", _C, "1: the published Usherwood fit unscaled (a factor on its C_L)"),
    drag_scale=("1", _C, "1: the published Usherwood fit unscaled (a factor on its C_D)"),
)
_POSITIVE = ("mass", "wing_mass", "wing_length", "wing_area", "frequency", "rho")


def check(p):
    """The physical checks (NumPy; scalars or arrays); the full parameter dict, defaults filled."""
    p = with_defaults(DEFAULTS, p, "hawkmoth")
    require("hawkmoth", p, _POSITIVE, positive, "be positive and finite")
    require("hawkmoth", p, ("body_axis_angle_deg", "stroke_plane_angle_deg"),
            lambda x: np.isfinite(x) & (x > -90.0) & (x < 90.0), "lie in (-90, 90) deg")
    require("hawkmoth", p, ("head_mass", "thorax_mass", "abdomen_mass", "head_length",
                            "thorax_length", "abdomen_length", "tissue_density", "lift_scale",
                            "drag_scale"), positive, "be positive and finite")
    require_mass_above_wings("hawkmoth", p)
    check_beta(p["r2_hat"])
    return p


def _ellipsoid(mass, length, x, density):
    """Prolate ellipsoid on x (semi-axes L/2, a, a; a from the mass at ``density``):
    ``(mass, position, inertia about its CoM, radius)`` (as :mod:`flapjax.geometry.mass`)."""
    a_x = 0.5 * length
    radius = jnp.sqrt(mass / (density * 4.0 / 3.0 * jnp.pi * a_x))
    ixx, iyy = 0.4 * mass * radius**2, 0.2 * mass * (a_x**2 + radius**2)
    zero = 0.0 * x
    return mass, jnp.stack([x, zero, zero]), jnp.diag(jnp.stack([ixx, iyy, iyy])), radius


def body_parts(p):
    """Head, thorax, abdomen ellipsoids head-first along x (nose at x = 0) and the hinge point
    on the thorax's upper surface (traceable)."""
    rho = p["tissue_density"]
    head = _ellipsoid(p["head_mass"], p["head_length"], -0.5 * p["head_length"], rho)
    x_thorax = -p["head_length"] - 0.5 * p["thorax_length"]
    thorax = _ellipsoid(p["thorax_mass"], p["thorax_length"], x_thorax, rho)
    x_abd = -p["head_length"] - p["thorax_length"] - 0.5 * p["abdomen_length"]
    abdomen = _ellipsoid(p["abdomen_mass"], p["abdomen_length"], x_abd, rho)
    return [head[:3], thorax[:3], abdomen[:3]], jnp.stack([x_thorax, 0.0 * x_thorax, thorax[3]])


def _assemble(parts):
    """Total mass, CoM and inertia about it (parallel axis), as :func:`flapjax.geometry.mass.assemble`."""
    mass = sum(m for m, _, _ in parts)
    com = sum(m * x for m, x, _ in parts) / mass
    inertia = jnp.zeros((3, 3))
    for m, x, i in parts:
        d = x - com
        inertia = inertia + i + m * (jnp.dot(d, d) * jnp.eye(3) - jnp.outer(d, d))
    return mass, com, inertia


def _controls(frequency):
    with jax.ensure_compile_time_eval():  # constants: the control map's matrices stay concrete
        c = symmetric_antisymmetric(HarmonicKinematics.param_names, _inputs(), {})
    e = np.zeros(len(HarmonicKinematics.param_names))
    e[HarmonicKinematics.param_names.index("frequency")] = 1.0
    b = c.b_left + frequency * e
    return eqx.tree_at(lambda c: (c.b_left, c.b_right), c, (b, b))


def build(p, n_strips: int = 5) -> Vehicle:
    """The hawkmoth from the full parameter dict ``p`` (pure ``jax.numpy``; no checks)."""
    bare = unscaled(p)  # before any conversion
    p = float_arrays(p)
    # a total-mass override scales the three segments alike (the wings keep their mass)
    segments = p["head_mass"] + p["thorax_mass"] + p["abdomen_mass"]
    k = (p["mass"] - 2 * p["wing_mass"]) / segments
    q = {**p, **{seg: p[seg] * k for seg in ("head_mass", "thorax_mass", "abdomen_mass")}}
    parts, hinge_nose = body_parts(q)
    # wings as point masses at the hinges, both sides
    wings = (2 * p["wing_mass"], hinge_nose, jnp.zeros((3, 3)))
    _, com, inertia_long = _assemble([*parts, wings])
    hinge_long = (hinge_nose - com) * jnp.asarray([1.0, 0.0, 1.0])
    # long-axis coordinates → body axes parallel to the stroke plane
    R_b_long = rot_y(-p["body_axis_angle_deg"] * DEG)
    inertia = R_b_long @ inertia_long @ R_b_long.T
    coefficients = UsherwoodHawkmoth()
    if not bare:
        coefficients = Scaled(coefficients, p["lift_scale"], p["drag_scale"])
    wing = Surface(
        planform=beta_planform(p["wing_length"], p["wing_area"], p["r2_hat"], n_strips=n_strips,
                               pitch_axis=p["pitch_axis"]),
        hinge_b=R_b_long @ hinge_long,
        R_bs=as_array(np.eye(3)),
        kinematics=HarmonicKinematics(),
        aero=AeroModel(coefficients, rho=p["rho"]),
        mass=p["wing_mass"],
        pairing="mirror",
    )
    zero = 0.0 * p["stroke_plane_angle_deg"]
    return Vehicle(
        name="hawkmoth",
        mass=p["mass"],
        inertia_b=inertia,
        attitude_wb=euler_zyx_to_rotmat(zero, p["stroke_plane_angle_deg"] * DEG, zero),
        surfaces=(wing,),
        controls=_controls(p["frequency"]),
        info=INFO,
        origin=origin("hawkmoth", p, options=(("n_strips", n_strips),)),
    )


def vehicle(n_strips: int = 5, *, unsteady=False, **overrides) -> Vehicle:
    """The hawkmoth preset.  ``overrides`` replace any key of ``DEFAULTS`` (SI).

    ``unsteady``: ``True`` (or a :class:`~flapjax.aero.unsteady.Wagner`) gives the wing the
    unsteady strip model (:mod:`flapjax.aero.unsteady`), whose states join the vehicle's.
    """
    if unsteady is not False:
        return unsteady_variant(vehicle(n_strips, **overrides), unsteady)
    return build_compiled(build, check(overrides), n_strips,  # build records the origin
                          structural=("lift_scale", "drag_scale")).check()


def passive_pitch_vehicle(n_strips: int = 5, *, stiffness=2.0e-4, damping_ratio=0.1,
                          **overrides) -> Vehicle:
    """The hawkmoth with passively pitching wings on a torsional hinge (SI).

    Stroke and deviation as the rigid preset; feathering free about the span
    axis on a :class:`~flapjax.actuators.PassiveHinge` of ``stiffness``
    (N·m/rad) with damping ``damping_ratio`` of critical for the wing's own
    pitch inertia, its rest angle the input ``alpha0``; centre of pressure
    moving aft with the angle of attack (Dickson et al.), so the air load
    feathers the wing.  Inputs: the rigid preset's minus ``alpha_amp``.
    """
    base = vehicle(n_strips, **overrides)
    wing = base.surface
    aero = AeroModel(UsherwoodHawkmoth(), rho=wing.aero.rho,
                     centre_of_pressure=LinearCentreOfPressure())
    inertia_g = wing_mass_properties(wing.planform, wing.mass).inertia_g
    c = 2.0 * damping_ratio * np.sqrt(stiffness * float(inertia_g[1, 1]))
    names = HarmonicKinematics.param_names
    alpha0 = names.index("alpha0")
    hinge = PassiveHinge(stiffness=as_array(stiffness), damping=as_array(c), surface=0,
                         coordinate="pitch", params=(alpha0, alpha0 + 1))
    inputs = {k: s for k, s in _inputs().items() if s["param"] != "alpha_amp"}
    controls = symmetric_antisymmetric(names, inputs, {"frequency": base.controls.b_left[-1]})
    surface = eqx.tree_at(lambda s: s.aero, wing, aero)
    info = base.info.replace(title="Hawkmoth with passively pitching wings on a torsional hinge")
    return dataclasses.replace(
        eqx.tree_at(lambda v: (v.surfaces, v.controls), base, ((surface,), controls)),
        name="hawkmoth-passive-pitch", actuators=(hinge,), info=info, origin=None,
    )
