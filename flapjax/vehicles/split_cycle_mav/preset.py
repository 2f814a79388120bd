"""Split-cycle flapping MAV (Nogar et al., after Doman et al.): two independently driven wings.

Published (SPEC §5.2): mass 25 g; body 10 × 3 × 1 cm (height × width × depth);
wing radius 7.5 cm; wing area moment of inertia ``I_A = ∫ c r² dr = 416 cm⁴``;
wing roots at ``[5, ±1.5, 0] cm`` in the publication's vehicle frame; rigid wing
pitch 25° to the stroke plane; horizontal stroke plane; tailless.  Quasi-steady
forces ``L = k_L φ̇²``, ``D = k_D φ̇²``, ``k = ½ρ C I_A``.  Hover near 46.9 Hz.

Frames.  The publication's vehicle frame P has ``x_p`` vertical (thrust), and
we take ``y_p`` to the right and ``z_p = x_p × y_p`` forward.  Ours (B) is
x forward, y left, z up, so ``v_b = R_bp v_p`` with
``R_bp = [[0, 0, 1], [0, −1, 0], [1, 0, 0]]`` (a proper rotation): the roots
``[5, ±1.5, 0] cm`` become ``hinge_b = (0, ∓1.5, 5) cm``, the left wing at
``+1.5 cm``.  The stroke plane is the body x–y plane (``R_bs = 1``), so
``Fz`` is lift and ``Fx`` forward force.

Chosen here (not in the source; every value overridable):

* a rectangular wing from the hinge, chord ``c = 3 I_A / R³ = 2.96 cm`` (area
  22.2 cm²): the planform whose ``Σ c r² Δr`` is the published ``I_A``
  exactly (Gauss strips integrate ``r²`` exactly);
* stroke amplitude ``A = 0.9 rad`` (51.6°): not in §5.2; with the simple model it
  puts the hover frequency (found by trim, ``ω₀ = √(m g / (k_L A²))``) at about
  47 Hz, near the published 46.9 Hz;
* coefficients: the blade-element model uses ``dickinson1999`` with the
  rotational (Kramer) force and the pitch axis at the quarter chord; the
  simple model uses *its* values at the rigid pitch angle,
  ``C_L = 1.3613``, ``C_D = 0.7544`` (computed from the fit at 25°, not typed),
  as angle-independent coefficients (:class:`~flapjax.aero.coefficients.ConstantCoefficients`),
  no rotational force, massless wings (no inertia): each strip then gives
  exactly ``½ρ C c r² φ̇² Δr``, so ``L = k_L φ̇²`` and ``D = k_D φ̇²``;
* wing mass 0.1 g each (``WING_MASS``: a carbon-spar, film wing of 22 cm²; counted at
  the hinges for the body's inertia) for the blade-element model; the simple model's
  wings are massless unless ``wing_mass`` is given (the closed loop's "+ inertia" case);
* the body a uniform box of the remaining mass, centred on the origin of P;
* the pitch flip ``flip_sharpness = 6`` (about a tenth of a cycle around each
  reversal, :mod:`flapjax.kinematics.split_cycle`).

Inputs (SI, right then left): ``d_omega_r, delta_r, eta_r, d_omega_l, delta_l,
eta_l`` — frequency change from hover ``ω₀`` (rad/s), split-cycle parameter
(rad/s), bias (rad).  Ranges as the publication's sweeps: ``±0.3 ω₀`` and
``±0.175 rad``.  The hover frequency ``ω₀`` is not typed in: the builder trims
the vehicle (:func:`flapjax.hover_trim`, free ``d_omega_r, d_omega_l``,
equations ``Fz, Mx``; the other four components vanish by symmetry and are
checked) and puts ``ω₀`` into the control map, so the nominal control vector
(all zero) is the hover trim.

Control effectiveness at hover, simple model (``×``: non-zero; derived in
``tests/test_split_cycle.py`` and checked entry by entry to 1e-8)::

          d_omega_r delta_r eta_r d_omega_l delta_l eta_l
    Fx        ·        ×      ·       ·        ×      ·
    Fy        ·        ·      ·       ·        ·      ·
    Fz        ×        ·      ·       ×        ·      ·
    Mx        ×        ·      ·       ×        ·      ·
    My        ·        ×      ×       ·        ×      ×
    Mz        ·        ×      ·       ·        ×      ·

Why: lift ``k_L ⟨φ̇²⟩`` depends on ω alone at first order (``∂⟨φ̇²⟩/∂δ = 0`` at δ = 0:
one half speeds up as much as the other slows), so Fz and the roll moment of
the lift (lever ``h_y`` plus the wing's own span) see only Δω.  The split makes
one half-stroke's drag win (``⟨φ̇|φ̇|⟩ = A²ω δ/2``): a fore-aft force, a pitch
moment of that force at the hinge height and a yaw moment, opposite on the two
wings.  The bias moves the lift fore or aft (pitch) and, at hover, nothing else
to first order; the drag's lateral parts cancel within each wing, so no input
makes a side force (the vehicle has five controllable axes).  The blade-element
model fills in small entries the simple one lacks — e.g. ``∂Fx/∂η`` and
``∂Mz/∂η``, from the rotational force, which differs between the flip into and
out of each half-stroke, and ``∂Fy/∂Δω`` — and its lift depends on the angle of
attack through the flip.
"""

from __future__ import annotations

import dataclasses
import functools

import equinox as eqx
import numpy as np

from flapjax.aero.blade_element import AeroModel
from flapjax.aero.coefficients import ConstantCoefficients, Dickinson1999
from flapjax.aero.scaled import Scaled
from flapjax.analysis.trim import hover_trim
from flapjax.controls import ControlSpace
from flapjax.geometry import mass as massprops
from flapjax.geometry.planform import rectangular
from flapjax.kinematics.split_cycle import SplitCycleKinematics
from flapjax.metadata import VehicleInfo
from flapjax.vehicle import GRAVITY, Surface, Vehicle, as_array
from flapjax.vehicles.parameters import origin, unsteady_variant

DEG = np.pi / 180.0
R_BP = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])  # publication → ours

DEFAULTS = dict(
    mass=25.0e-3,  # kg
    body_size_p=(0.10, 0.03, 0.01),  # m, along x_p (height), y_p (width), z_p (depth)
    wing_length=7.5e-2,  # m
    area_moment=416.0e-8,  # m⁴, I_A = Σ c r² Δr
    root_p=(0.05, 0.015, 0.0),  # m, right wing root in P (the left one mirrored)
    pitch_deg=25.0,  # chord to the stroke plane
    amplitude=0.9,  # rad
    wing_mass=None,  # kg each; None: WING_MASS for the blade-element model, 0 for the simple one
    flip_sharpness=6.0,
    rho=1.225,
    lift_scale=1.0,  # factors on the coefficient model's C_L and C_D
    drag_scale=1.0,
)
_P, _C = "published", "chosen"
_N = "Nogar et al. (after Doman et al.)"
#: name → (unit, provenance, source or reason); see the module docstring
PARAMETERS = dict(
    mass=("kg", _P, f"{_N}, 25 g"), body_size_p=("m", _P, f"{_N}, 10 x 3 x 1 cm"),
    wing_length=("m", _P, f"{_N}, 7.5 cm"), area_moment=("m^4", _P, f"{_N}, I_A = 416 cm^4"),
    root_p=("m", _P, f"{_N}, roots at [5, +-1.5, 0] cm in their vehicle frame"),
    pitch_deg=("deg", _P, f"{_N}, rigid wing pitch 25 deg"),
    amplitude=("rad", _C, "stroke amplitude of the split-cycle stroke"),
    wing_mass=("kg", _C, "None: 0.1 g for the blade-element model, 0 for the simple one"),
    flip_sharpness=("1", _C, "smooth pitch flip at stroke reversal"),
    rho=("kg/m^3", _P, "standard sea-level air"),
    lift_scale=("1", _C, "1: the coefficient model unscaled (a factor on C_L)"),
    drag_scale=("1", _C, "1: the coefficient model unscaled (a factor on C_D)"),
)
MODELS = ("simple", "blade_element")
WING_MASS = 1.0e-4  # kg, each wing of the blade-element model
INPUTS = ("d_omega_r", "delta_r", "eta_r", "d_omega_l", "delta_l", "eta_l")
TRIM_FREE = ("d_omega_r", "d_omega_l")
TRIM_EQUATIONS = ("Fz", "Mx")
BODY_AXES = "body axes x forward, y left, z up (stroke plane = body x-y plane)"
TITLE = __doc__.splitlines()[0]
SECTIONS = ("effectiveness", "sweep", "trim")
ETA_RANGE = 0.175  # rad
SPLIT_RANGE = 0.3  # of ω₀, for d_omega and delta
TRIM_SAMPLES = 96  # Gauss on each half-stroke: 5e-13 of the weight off-hover


def simple_coefficients(pitch_deg: float) -> tuple[float, float]:
    """``(C_L, C_D)`` of the simple model: ``dickinson1999`` at the rigid pitch angle."""
    c_l, c_d = Dickinson1999().fit(np.asarray(pitch_deg * DEG))
    return float(c_l), float(c_d)


def _aero(model, p):
    aero = _unscaled_aero(model, p)
    if (p["lift_scale"], p["drag_scale"]) == (1.0, 1.0):
        return aero
    return eqx.tree_at(lambda a: a.coefficients, aero,
                       Scaled(aero.coefficients, as_array(p["lift_scale"]),
                              as_array(p["drag_scale"])))


def _unscaled_aero(model, p):
    if model == "simple":
        c_l, c_d = simple_coefficients(p["pitch_deg"])
        return AeroModel(ConstantCoefficients(lift=c_l, drag=c_d), rho=p["rho"], rotational=False)
    return AeroModel(Dickinson1999(), rho=p["rho"])


def _controls(omega0, p) -> ControlSpace:
    """``u → (p_left, p_right)``: per-wing ``(A, ω₀ + Δω, δ, η, η, α₀)``."""
    names = SplitCycleKinematics.param_names
    n_p = len(names)
    a_l, a_r = np.zeros((n_p, 6)), np.zeros((n_p, 6))
    for a, first in ((a_r, 0), (a_l, 3)):  # right wing: inputs 0..2, left wing: 3..5
        a[names.index("omega"), first] = 1.0
        a[names.index("delta"), first + 1] = 1.0
        a[names.index("eta"), first + 2] = 1.0
        a[names.index("eta_next"), first + 2] = 1.0  # constant bias: a periodic wingbeat
    b = np.zeros(n_p)
    b[names.index("amplitude")] = p["amplitude"]
    b[names.index("omega")] = omega0
    b[names.index("alpha0")] = p["pitch_deg"] * DEG
    k = SPLIT_RANGE * omega0
    per_wing = dict(
        units=("rad/s", "rad/s", "rad"),
        ranges=((-k, k), (-k, k), (-ETA_RANGE, ETA_RANGE)),
        limits=((-omega0, omega0), (-0.5 * omega0, 0.5 * omega0), (-0.5 * np.pi, 0.5 * np.pi)),
    )
    return ControlSpace(
        names=INPUTS, units=per_wing["units"] * 2, nominal=as_array(np.zeros(6)),
        ranges=as_array(per_wing["ranges"] * 2), limits=as_array(per_wing["limits"] * 2),
        A_left=as_array(a_l), b_left=as_array(b), A_right=as_array(a_r), b_right=as_array(b),
    )


def _check(model, overrides) -> dict:
    if model not in MODELS:
        raise ValueError(f"split_cycle_mav: unknown model {model!r}; valid models: "
                         f"{', '.join(MODELS)}")
    unknown = set(overrides) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown split_cycle_mav parameter(s) {sorted(unknown)}; "
                         f"valid: {', '.join(DEFAULTS)}")
    p = {**DEFAULTS, **overrides}
    if p["wing_mass"] is None:
        p["wing_mass"] = 0.0 if model == "simple" else WING_MASS
    for key in ("mass", "wing_length", "area_moment", "amplitude", "flip_sharpness", "rho",
                "lift_scale", "drag_scale"):
        if not (np.isfinite(p[key]) and p[key] > 0):
            raise ValueError(f"split_cycle_mav: {key} must be positive and finite, got {p[key]!r}")
    if not (np.isfinite(p["wing_mass"]) and p["wing_mass"] >= 0):
        raise ValueError(f"split_cycle_mav: wing_mass must be ≥ 0, got {p['wing_mass']!r} kg")
    if not 0.0 < p["pitch_deg"] < 90.0:
        raise ValueError(f"split_cycle_mav: pitch_deg must lie in (0, 90), got {p['pitch_deg']!r}")
    if p["mass"] <= 2 * p["wing_mass"]:
        raise ValueError(f"split_cycle_mav: mass {p['mass']!r} kg must exceed the two wings' "
                         f"{2 * p['wing_mass']:.6g} kg")
    return p


def _assemble(model, p, n_strips, omega0) -> Vehicle:
    """The vehicle with hover frequency ``omega0`` (rad/s) in its control map."""
    wing_mass = p["wing_mass"]
    size_b = np.abs(R_BP @ np.asarray(p["body_size_p"], dtype=float))
    root_right_b = R_BP @ np.asarray(p["root_p"], dtype=float)
    root_left_b = root_right_b * np.array([1.0, -1.0, 1.0])
    parts = [massprops.box("body", p["mass"] - 2 * wing_mass, size_b, np.zeros(3))]
    if wing_mass > 0:
        parts += [massprops.point_mass("wing_l", wing_mass, root_left_b),
                  massprops.point_mass("wing_r", wing_mass, root_right_b)]
    _, com, inertia = massprops.assemble(parts)
    hinge_b = root_left_b - com
    length = p["wing_length"]
    chord = 3.0 * p["area_moment"] / length**3
    wing = Surface(
        planform=rectangular(length, chord * length, n_strips=n_strips, pitch_axis=0.25),
        hinge_b=as_array(hinge_b), R_bs=as_array(np.eye(3)),
        kinematics=SplitCycleKinematics(flip_sharpness=p["flip_sharpness"]),
        aero=_aero(model, p), mass=as_array(wing_mass), pairing="mirror",
    )
    info = VehicleInfo(title=f"{TITLE} [{model}]", body_axes=BODY_AXES, trim_inputs=TRIM_FREE,
                       trim_equations=TRIM_EQUATIONS, sections=SECTIONS)
    return Vehicle(name="split_cycle_mav", mass=as_array(p["mass"]), inertia_b=as_array(inertia),
                   attitude_wb=as_array(np.eye(3)), surfaces=(wing,),
                   controls=_controls(omega0, p), info=info).check()


def omega_estimate(p) -> float:
    """The simple model's hover frequency ``√(m g / (k_L A²))`` (rad/s): the trim's start."""
    c_l, _ = simple_coefficients(p["pitch_deg"])
    k_l = 0.5 * p["rho"] * c_l * p["area_moment"]
    return float(np.sqrt(p["mass"] * GRAVITY / (k_l * p["amplitude"] ** 2)))


@functools.lru_cache(maxsize=16)
def _hover_omega(model, n_strips, items) -> float:
    p = dict(items)
    omega = omega_estimate(p)
    if model == "simple":  # closed form: its trim agrees to 2e-15 (tests/test_split_cycle.py)
        return omega
    trim = hover_trim(_assemble(model, p, n_strips, omega), n_samples=TRIM_SAMPLES)
    d_omega = np.asarray(trim.x)
    return omega + float(d_omega.mean())


def hover_omega(model: str = "blade_element", n_strips: int = 8, **overrides) -> float:
    """Hover wingbeat frequency ``ω₀`` (rad/s): found by :func:`flapjax.hover_trim`; for the
    simple model its closed form :func:`omega_estimate` (``L = k_L φ̇²`` and the symmetric
    stroke ``A cos ωt`` give the mean lift ``k_L A² ω²`` exactly), which builds without a solve."""
    p = _check(model, overrides)
    return _hover_omega(model, int(n_strips), tuple(sorted((k, _key(v)) for k, v in p.items())))


def _key(v):
    return tuple(v) if isinstance(v, (tuple, list, np.ndarray)) else v


def vehicle(model: str = "blade_element", n_strips: int = 8, *, unsteady=False,
            **overrides) -> Vehicle:
    """The split-cycle MAV, ``model`` ``"simple"`` or ``"blade_element"``; overrides of ``DEFAULTS`` (SI).

    The unsteady model keeps the quasi-steady model's hover frequency ω₀ in the control
    map, so both are compared at the same controls.

    ``unsteady``: ``True`` (or a :class:`~flapjax.aero.unsteady.Wagner`) gives the wing the
    unsteady strip model (:mod:`flapjax.aero.unsteady`), whose states join the vehicle's.
    """
    if unsteady is not False:
        return unsteady_variant(vehicle(model, n_strips, **overrides), unsteady)
    p = _check(model, overrides)
    v = _assemble(model, p, int(n_strips), hover_omega(model, n_strips, **overrides))
    return dataclasses.replace(v, origin=origin(
        "split_cycle_mav", {**DEFAULTS, **overrides},
        options=(("model", model), ("n_strips", int(n_strips)))))
