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

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.aero.blade_element import AeroModel
from flapjax.aero.coefficients import ConstantCoefficients, Dickinson1999
from flapjax.aero.scaled import Scaled
from flapjax.analysis.trim import check as check_trim
from flapjax.analysis.trim import make_problem
from flapjax.analysis.trim_solve import solve
from flapjax.controls import ControlSpace
from flapjax.geometry import mass as massprops
from flapjax.geometry.planform import rectangular
from flapjax.kinematics.split_cycle import SplitCycleKinematics
from flapjax.metadata import VehicleInfo
from flapjax.vehicle import GRAVITY, Surface, Vehicle, as_array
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
_OMEGA = SplitCycleKinematics.param_names.index("omega")  # in a wing's parameter vector
TRIM_SAMPLES = 96  # Gauss on each half-stroke: 5e-13 of the weight off-hover


def simple_coefficients(pitch_deg: float) -> tuple[float, float]:
    """``(C_L, C_D)`` of the simple model: ``dickinson1999`` at the rigid pitch angle."""
    c_l, c_d = _simple_coefficients(np.asarray(pitch_deg, dtype=float))
    return float(c_l), float(c_d)


def _simple_coefficients(pitch_deg):
    return Dickinson1999().fit(pitch_deg * DEG)  # traceable


def _aero(model, p, unscaled: bool):
    if model == "simple":
        c_l, c_d = _simple_coefficients(p["pitch_deg"])
        aero = AeroModel(ConstantCoefficients(lift=c_l, drag=c_d), rho=p["rho"], rotational=False)
    else:
        aero = AeroModel(Dickinson1999(), rho=p["rho"])
    if unscaled:
        return aero
    return eqx.tree_at(lambda a: a.coefficients, aero,
                       Scaled(aero.coefficients, p["lift_scale"], p["drag_scale"]))


def _controls(omega0, p) -> ControlSpace:
    """``u → (p_left, p_right)``: per-wing ``(A, ω₀ + Δω, δ, η, η, α₀)`` (traceable in ``ω₀``)."""
    names = SplitCycleKinematics.param_names
    n_p = len(names)
    a_l, a_r = np.zeros((n_p, 6)), np.zeros((n_p, 6))
    for a, first in ((a_r, 0), (a_l, 3)):  # right wing: inputs 0..2, left wing: 3..5
        a[names.index("omega"), first] = 1.0
        a[names.index("delta"), first + 1] = 1.0
        a[names.index("eta"), first + 2] = 1.0
        a[names.index("eta_next"), first + 2] = 1.0  # constant bias: a periodic wingbeat
    e = np.eye(n_p)
    b = (p["amplitude"] * e[names.index("amplitude")] + omega0 * e[names.index("omega")]
         + p["pitch_deg"] * DEG * e[names.index("alpha0")])
    k = SPLIT_RANGE * omega0
    eta = ETA_RANGE * jnp.ones_like(omega0)
    half = 0.5 * np.pi * jnp.ones_like(omega0)
    ranges = jnp.stack([jnp.stack(r) for r in ((-k, k), (-k, k), (-eta, eta))] * 2)
    limits = jnp.stack([jnp.stack(r) for r in ((-omega0, omega0), (-0.5 * omega0, 0.5 * omega0),
                                                (-half, half))] * 2)
    with jax.ensure_compile_time_eval():  # constants: the control map's matrices stay concrete
        nominal, a_l, a_r = as_array(np.zeros(6)), as_array(a_l), as_array(a_r)
    return ControlSpace(names=INPUTS, units=("rad/s", "rad/s", "rad") * 2, nominal=nominal,
                        ranges=ranges, limits=limits, A_left=a_l, b_left=b, A_right=a_r, b_right=b)


def wing_mass_of(p, model: str):
    """Each wing's mass (kg): ``p["wing_mass"]``, or the model's own where it is ``None``."""
    if p["wing_mass"] is None:
        return 0.0 if model == "simple" else WING_MASS
    return p["wing_mass"]


def check(p, model: str = "blade_element") -> dict:
    """The physical checks (NumPy; scalars or arrays); the full parameter dict, defaults filled
    (``wing_mass`` stays ``None`` where not given: the model's own)."""
    if model not in MODELS:
        raise ValueError(f"split_cycle_mav: unknown model {model!r}; valid models: "
                         f"{', '.join(MODELS)}")
    p = with_defaults(DEFAULTS, p, "split_cycle_mav")
    require("split_cycle_mav", p, ("mass", "wing_length", "area_moment", "amplitude",
                                   "flip_sharpness", "rho", "lift_scale", "drag_scale"),
            positive, "be positive and finite")
    if p["wing_mass"] is not None:
        require("split_cycle_mav", p, ("wing_mass",), lambda x: np.isfinite(x) & (x >= 0),
                "be ≥ 0", " kg")
    require("split_cycle_mav", p, ("pitch_deg",), lambda x: (x > 0.0) & (x < 90.0),
            "lie in (0, 90)")
    require_mass_above_wings("split_cycle_mav", {**p, "wing_mass": wing_mass_of(p, model)})
    return p


def _assemble(model, p, n_strips, omega0, unscaled: bool) -> Vehicle:
    """The vehicle with hover frequency ``omega0`` (rad/s) in its control map (traceable)."""
    wing_mass = p["wing_mass"]
    size_b = [jnp.abs(sum(R_BP[i, j] * p["body_size_p"][j] for j in range(3))) for i in range(3)]
    root_right_b = [sum(R_BP[i, j] * p["root_p"][j] for j in range(3)) for i in range(3)]
    root_left_b = [root_right_b[0], -root_right_b[1], root_right_b[2]]
    parts = [massprops.box("body", p["mass"] - 2 * wing_mass, size_b, jnp.zeros(3)),
             massprops.point_mass("wing_l", wing_mass, root_left_b),
             massprops.point_mass("wing_r", wing_mass, root_right_b)]
    _, com, inertia = massprops.assemble(parts)
    hinge_b = jnp.stack(root_left_b) - com
    length = p["wing_length"]
    chord = 3.0 * p["area_moment"] / length**3
    wing = Surface(
        planform=rectangular(length, chord * length, n_strips=n_strips, pitch_axis=0.25),
        hinge_b=hinge_b, R_bs=as_array(np.eye(3)),
        kinematics=SplitCycleKinematics(flip_sharpness=p["flip_sharpness"]),
        aero=_aero(model, p, unscaled), mass=wing_mass, pairing="mirror",
    )
    info = VehicleInfo(title=f"{TITLE} [{model}]", body_axes=BODY_AXES, trim_inputs=TRIM_FREE,
                       trim_equations=TRIM_EQUATIONS, sections=SECTIONS)
    return Vehicle(name="split_cycle_mav", mass=p["mass"], inertia_b=inertia,
                   attitude_wb=as_array(np.eye(3)), surfaces=(wing,),
                   controls=_controls(omega0, p), info=info)


def omega_estimate(p):
    """The simple model's hover frequency ``√(m g / (k_L A²))`` (rad/s), ``k_L`` with the
    lift scale: the trim's start (traceable; a float for concrete parameters)."""
    c_l, _ = _simple_coefficients(p["pitch_deg"])
    k_l = 0.5 * p["rho"] * c_l * p["lift_scale"] * p["area_moment"]
    omega = jnp.sqrt(p["mass"] * GRAVITY / (k_l * p["amplitude"] ** 2))
    return omega if isinstance(omega, jax.core.Tracer) else float(omega)


def _trim_scale() -> tuple[float, float]:
    """The trim's scales of ``Δω_r, Δω_l`` (rad/s): half their sweep range at the published
    vehicle's estimate.  Newton's iterates do not depend on them (it is affine invariant)."""
    with jax.ensure_compile_time_eval():
        k = SPLIT_RANGE * float(omega_estimate(DEFAULTS))
    return (k, k)


def trimmed(p, model: str = "blade_element", n_strips: int = 8):
    """``(vehicle, trim)``: the vehicle at its hover frequency ``ω₀`` (traceable; no checks).

    The simple model's ``ω₀`` is its closed form :func:`omega_estimate` (``L = k_L φ̇²`` and
    the symmetric stroke ``A cos ωt`` give the mean lift ``k_L A² ω²`` exactly; its trim
    agrees to 2e-15, ``tests/test_split_cycle.py``) and ``trim`` is ``None``.  The
    blade-element model's is trimmed (:func:`flapjax.analysis.trim_solve.solve`, free
    ``Δω_r, Δω_l``, equations ``Fz, Mx``, ``TRIM_SAMPLES``) from the vehicle at that
    estimate, and is NaN where the trim fails (``trim.status`` says why); the trim's implicit
    adjoint gives its derivatives in every parameter.
    """
    first = _estimated(p, model, n_strips)
    if model == "simple":
        return first, None
    problem = make_problem(first, n_samples=TRIM_SAMPLES, scale=_trim_scale())
    trim = solve(problem, first, first.controls.nominal, jnp.zeros(len(TRIM_FREE)))
    omega = first.controls.b_left[_OMEGA]
    omega = jnp.where(trim.converged, omega + jnp.mean(trim.x), jnp.nan)
    return _estimated(p, model, n_strips, omega), trim


def _estimated(p, model, n_strips, omega=None) -> Vehicle:
    """The vehicle at hover frequency ``omega`` (default :func:`omega_estimate`), traceable."""
    bare = unscaled(p)  # before any conversion
    q = float_arrays({**p, "wing_mass": wing_mass_of(p, model)})
    omega = jnp.asarray(omega_estimate(q)) if omega is None else omega
    return _assemble(model, q, n_strips, omega, bare)


def build(p, model: str = "blade_element", n_strips: int = 8) -> Vehicle:
    """The split-cycle MAV from the full parameter dict ``p`` (pure ``jax.numpy``; no checks):
    :func:`trimmed`'s vehicle, its origin recorded."""
    v, _ = trimmed(p, model, n_strips)
    return _with_origin(v, p, model, n_strips)


def _with_origin(v, p, model, n_strips) -> Vehicle:
    return dataclasses.replace(v, origin=origin(
        "split_cycle_mav", p, options=(("model", model), ("n_strips", int(n_strips)))))


def build_solves(model: str = "blade_element", n_strips: int = 8) -> bool:
    """Whether :func:`build` solves (the blade-element model's trim), for the study's devices."""
    return model != "simple"


def hover_omega(model: str = "blade_element", n_strips: int = 8, **overrides) -> float:
    """Hover wingbeat frequency ``ω₀`` (rad/s) of the preset: :func:`trimmed`'s."""
    v = vehicle(model, n_strips, **overrides)
    return float(v.controls.b_left[_OMEGA])


def vehicle(model: str = "blade_element", n_strips: int = 8, *, unsteady=False,
            **overrides) -> Vehicle:
    """The split-cycle MAV, ``model`` ``"simple"`` or ``"blade_element"``; overrides of ``DEFAULTS`` (SI).

    Built as one compiled program (:func:`flapjax.vehicles.parameters.build_compiled`), its
    trim included; a trim that fails raises :class:`flapjax.TrimError` naming its residual.
    The unsteady model keeps the quasi-steady model's hover frequency ω₀ in the control
    map, so both are compared at the same controls.

    ``unsteady``: ``True`` (or a :class:`~flapjax.aero.unsteady.Wagner`) gives the wing the
    unsteady strip model (:mod:`flapjax.aero.unsteady`), whose states join the vehicle's.
    """
    if unsteady is not False:
        return unsteady_variant(vehicle(model, n_strips, **overrides), unsteady)
    p = check(overrides, model)
    v, trim = build_compiled(trimmed, p, int(n_strips), structural=("lift_scale", "drag_scale"),
                             options=(("model", model),))
    if trim is not None and not bool(trim.converged):  # TrimError naming the residual, and the
        check_trim(trim, _estimated(p, model, int(n_strips)))  # limits where the trim started
    return _with_origin(v, p, model, n_strips).check()
