import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.aero import coefficients as co
from flapjax.aero.blade_element import AeroModel, factorised_forces, strip_forces
from flapjax.aero.wrench import stroke_wrench, to_body
from flapjax.geometry.planform import rectangular
from flapjax.kinematics.base import motion_from_angles
from flapjax.kinematics.harmonic import HarmonicKinematics

DEG = np.pi / 180


def test_coefficient_fits_match_published_formulas():
    a = 35.0
    cl, cd = co.Dickinson1999(closure_power=0)(a * DEG)
    np.testing.assert_allclose(cl, 0.225 + 1.58 * np.sin(np.deg2rad(2.13 * a - 7.20)), rtol=1e-14)
    np.testing.assert_allclose(cd, 1.92 - 1.55 * np.cos(np.deg2rad(2.04 * a - 9.82)), rtol=1e-14)
    cl, cd = co.UsherwoodHawkmoth().fit(a * DEG)
    np.testing.assert_allclose(
        cl, 15.84 * np.sin(0.04167 * a + 0.0262) + 14.74 * np.sin(0.04238 * a - 3.109) + 0.0654,
        rtol=1e-14)
    np.testing.assert_allclose(
        cd, 22.55 * np.sin(0.02481 * a + 0.595) + 21.87 * np.sin(0.02607 * a + 3.761) + 0.0983,
        rtol=1e-14)
    cl, cd = co.SamaraFlatPlate(closure_power=0)(a * DEG)
    np.testing.assert_allclose([cl, cd], [0.130 + 1.672 * np.sin(2 * a * DEG),
                                          0.046 + 1.142 * (1 - np.cos(2 * a * DEG))], rtol=1e-14)
    cl, cd = co.CamberedThinPlate(alpha0=-4 * DEG)(a * DEG)
    np.testing.assert_allclose([cl, cd], [1.8 * np.sin(2 * 39 * DEG), 1.9 - 1.5 * np.cos(2 * 39 * DEG)],
                               rtol=1e-14)


@pytest.mark.parametrize("name", ["dickinson1999", "usherwood_hawkmoth", "samara_flat_plate"])
def test_symmetric_fits_obey_flat_plate_symmetry(name):
    m = co.coefficient_model(name)
    for a in (10.0, 40.0, 80.0):
        cl, cd = m(a * DEG)
        for b, sign in ((-a, -1), (180 - a, -1), (a - 180, 1)):
            cl2, cd2 = m(b * DEG)
            np.testing.assert_allclose([cl2, cd2], [sign * cl, cd], rtol=1e-13)


@pytest.mark.parametrize("name", ["dickinson1999", "usherwood_hawkmoth", "samara_flat_plate"])
def test_lift_closure_makes_lift_continuous_and_barely_moves_the_fit(name):
    m = co.coefficient_model(name)
    eps = 1e-9
    for edge in (0.0, 90.0):
        below, _ = m((edge - eps) * DEG)
        above, _ = m((edge + eps) * DEG)
        assert abs(float(below)) < 1e-8 and abs(float(above)) < 1e-8
    a = jnp.deg2rad(jnp.arange(30.0, 61.0, 5.0))
    raw = m.fit(a)[0]
    np.testing.assert_allclose(m(a)[0], raw, atol=2.5e-3)
    np.testing.assert_array_equal(m(a)[1], m.fit(a)[1])  # drag untouched


def test_usherwood_fit_is_a_plausible_lift_curve():
    a = np.deg2rad(np.arange(0, 91, 1.0))
    cl, cd = co.UsherwoodHawkmoth()(jnp.asarray(a))
    assert np.all(cl[1:90] > 0)  # positive lift at every positive incidence below 90°
    assert 30 <= np.argmax(cl) <= 55  # stall-free peak near 45°
    assert np.all(np.diff(cd[5:]) > 0)  # drag grows with incidence beyond 5°


def test_unknown_model_is_named():
    with pytest.raises(ValueError, match="valid: dickinson1999"):
        co.coefficient_model("nope")


def _frozen_wing_vehicle(alpha_deg, coefficients, n_strips=1):
    """Body-fixed wing (zero amplitudes) on a rectangular one-strip planform."""
    v = flapjax.vehicle("hawkmoth")
    wing = rectangular(0.02, 0.02 * 0.005, n_strips=n_strips, root_offset=0.01)
    v = eqx.tree_at(lambda v: (v.wing, v.aero, v.R_bs), v,
                    (wing, AeroModel(coefficients), jnp.eye(3)))
    p = jnp.array([0.0, 0.0, 0.0, -alpha_deg * DEG, 0.0, 0.0, 26.0])  # α = α₀ fixed
    return v, p


@pytest.mark.parametrize("alpha_deg", [10.0, 30.0, 55.0])
def test_single_strip_steady_translation_gives_analytic_lift(alpha_deg):
    model = co.Dickinson1999()
    v, p = _frozen_wing_vehicle(alpha_deg, model)
    speed = 3.0
    # the body flies forward: the wing (chord 90° - α from the stroke plane... ) sees -x air
    s = v.surface
    motion = s.kinematics.motion_at_time(0.0, p)
    w = to_body(s, stroke_wrench(s, motion, jnp.array([speed, 0.0, 0.0]), jnp.zeros(3)))
    # geometric angle of attack: chord at -α₀ from the normal → 90° - α_deg to the flow
    aoa = (90.0 - alpha_deg) * DEG
    cl, cd = model(aoa)
    q = 0.5 * 1.225 * speed**2 * float(v.wing.chord[0] * v.wing.width[0])
    force = np.asarray(w[:3])
    np.testing.assert_allclose(force[2], q * cl, rtol=1e-12)  # lift ⟂ flow, up
    np.testing.assert_allclose(-force[0], q * cd, rtol=1e-12)  # drag opposes motion
    np.testing.assert_allclose(force[1], 0.0, atol=1e-15)


@pytest.mark.parametrize("alpha_amp_deg", [25.0, 45.0, 70.0])
def test_revolving_wing_mid_stroke_force_is_the_analytic_quasi_steady_force(alpha_amp_deg):
    """Mid-stroke (s = 0 and 1/2) with θ = 0: pure revolution at φ̇ = ±2πf φ_amp with α̇ = 0, so
    the factorised path must give F_s = ½ρφ̇² S₂₁ (∓C_D, 0, C_L) and M_s = ½ρφ̇² S₃₁ (C_L, 0, ±C_D)
    at the geometric angle of attack 90° − α_amp: lift up in both half-strokes, drag against
    the motion, lift centred at S₃₁/S₂₁ along the span."""
    wing = flapjax.vehicle("hawkmoth").wing
    model = co.UsherwoodHawkmoth()
    aero = AeroModel(model)
    f, phi_amp = 26.0, 55 * DEG
    p = jnp.array([phi_amp, 0.0, alpha_amp_deg * DEG, 0.0, 0.0, 0.0, f])
    cl, cd = (float(x) for x in model((90.0 - alpha_amp_deg) * DEG))
    assert cl > 0.5 and cd > 0.2  # a non-trivial angle: both terms matter
    q = 0.5 * aero.rho * (2 * np.pi * f * phi_amp) ** 2
    s21, s31 = float(wing.moment(2, 1)), float(wing.moment(3, 1))
    for phase, direction in ((0.0, 1.0), (0.5, -1.0)):  # downstroke (+x_s), upstroke (−x_s)
        m = HarmonicKinematics().motion(jnp.asarray(phase), p)
        force_g, moment_g = factorised_forces(wing, aero, m)
        force_s, moment_s = np.asarray(m.R_sg @ force_g), np.asarray(m.R_sg @ moment_g)
        np.testing.assert_allclose(force_s, q * s21 * np.array([-direction * cd, 0.0, cl]),
                                   rtol=1e-12, atol=1e-15 * q * s21)
        np.testing.assert_allclose(moment_s, q * s31 * np.array([cl, 0.0, direction * cd]),
                                   rtol=1e-12, atol=1e-15 * q * s31)


def _random_motion(seed=0):
    kin = HarmonicKinematics()
    p = jnp.array([1.0, 0.1, 0.7, -0.05, 0.15, 0.05, 26.0])
    return kin.motion(jnp.asarray(0.137 + 0.2 * seed), p)


@pytest.mark.parametrize("added_mass,damping", [(False, 0.0), (True, 0.0), (True, 3.0)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_factorised_path_equals_strip_path_at_rest(added_mass, damping, seed):
    wing = flapjax.vehicle("hawkmoth", n_strips=7).wing
    aero = AeroModel(co.UsherwoodHawkmoth(), added_mass=added_mass, rotational_damping=damping)
    m = _random_motion(seed)
    f1, m1 = factorised_forces(wing, aero, m)
    f2, m2 = strip_forces(wing, aero, m, jnp.zeros(3), jnp.zeros(3))
    np.testing.assert_allclose(f1, f2, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(m1, m2, rtol=1e-12, atol=1e-20)


@pytest.mark.slow
def test_added_mass_uses_rate_of_normal_velocity():
    """f_am = -(π/4) ρ c² Δr d/dt(U_n at the half chord), checked by differencing U_n(t)."""
    v = flapjax.vehicle("hawkmoth", n_strips=3)
    aero_on = AeroModel(co.UsherwoodHawkmoth(), rotational=False, added_mass=True)
    aero_off = AeroModel(co.UsherwoodHawkmoth(), rotational=False, added_mass=False)
    kin, wing = v.kinematics, v.wing
    p = jnp.array([1.0, 0.1, 0.7, -0.05, 0.15, 0.05, 26.0])
    s = 0.137
    m = kin.motion(jnp.asarray(s), p)
    fz = factorised_forces(wing, aero_on, m)[0][2] - factorised_forces(wing, aero_off, m)[0][2]

    def u_normal(x):  # normal velocity of each half-chord point, wing frame
        mm = kin.motion(jnp.asarray(x), p)
        pts = jnp.stack([(wing.pitch_axis - 0.5) * wing.chord, wing.r, 0 * wing.r])
        return np.asarray(jnp.cross(mm.omega_g[:, None], pts, axis=0)[2])

    h = 1e-6
    rate = (u_normal(s + h) - u_normal(s - h)) / (2 * h) * 26.0
    expected = -0.25 * np.pi * 1.225 * np.sum(wing.chord**2 * wing.width * rate)
    np.testing.assert_allclose(fz, expected, rtol=1e-6)


def test_rotational_force_coefficient():
    """A wing only pitching (no translation) at the hinge has U = 0: no rotational force;
    with translation, f_rot = π(0.75 - x̂₀) ρ α̇ |U| c² Δr."""
    v, p = _frozen_wing_vehicle(30.0, co.ThinPlate(lift=0.0, drag0=0.0, drag2=0.0))
    # feather at a constant rate via the wing's angular velocity: use the strip path directly
    m = v.kinematics.motion(jnp.asarray(0.0), p)
    m = eqx.tree_at(lambda m: m.omega_g, m, jnp.array([0.0, -5.0, 0.0]))  # α̇ = +5 rad/s
    speed = 2.0
    f, _ = strip_forces(v.wing, v.aero, m, m.R_sg @ jnp.array([0.0, 0, 0]) + jnp.array([speed, 0, 0]),
                        jnp.zeros(3))
    u_g = m.R_sg.T @ jnp.array([speed, 0.0, 0.0])
    u_perp = float(jnp.hypot(u_g[0], u_g[2]))
    c, dr = float(v.wing.chord[0]), float(v.wing.width[0])
    expected = np.pi * (0.75 - v.wing.pitch_axis) * 1.225 * 5.0 * u_perp * c**2 * dr
    np.testing.assert_allclose(f[2], expected, rtol=1e-12)
    np.testing.assert_allclose(f[0], 0.0, atol=1e-18)


@pytest.mark.slow
def test_gradients_finite_at_zero_airspeed(hawkmoth):
    """The trapezoid grid samples stroke reversal exactly (U = 0): gradients stay finite."""

    f = lambda u: flapjax.averaged_wrench(hawkmoth, u, n_samples=8, method="trapezoid")
    j = jax.jacfwd(f)(hawkmoth.controls.nominal)
    assert np.all(np.isfinite(j))
    g = jax.grad(lambda u: f(u)[2])(hawkmoth.controls.nominal)
    assert np.all(np.isfinite(g))


@pytest.mark.parametrize("pitch_axis", [0.0, 0.25, 0.6])
def test_rotational_damping_integrates_the_pressure_over_the_chord(pitch_axis):
    """A wing only pitching about its span axis: the damping pressure −½ρC_rd|v|v, v = −Ω_y x,
    integrated over the chord by a fine midpoint rule, gives the closed-form force and moment;
    the moment opposes the pitch rate."""
    wing = rectangular(0.02, 0.02 * 0.005, n_strips=3, pitch_axis=pitch_axis)
    off = AeroModel(co.ThinPlate(), rotational=False)
    on = AeroModel(co.ThinPlate(), rotational=False, rotational_damping=4.0)
    m = motion_from_angles(jnp.zeros(3), jnp.array([0.0, 0.0, 30.0]),
                                                   jnp.zeros(3))
    w_y = float(m.omega_g[1])
    f = np.asarray(factorised_forces(wing, on, m)[0] - factorised_forces(wing, off, m)[0])
    mo = np.asarray(factorised_forces(wing, on, m)[1] - factorised_forces(wing, off, m)[1])
    n = 20000
    xi = (pitch_axis - (np.arange(n) + 0.5) / n)  # chord points from the axis, towards the LE
    fn, my = 0.0, 0.0
    for c, dr in zip(np.asarray(wing.chord), np.asarray(wing.width), strict=True):
        v = -w_y * xi * c
        p = -0.5 * 1.225 * 4.0 * np.abs(v) * v * c * dr / n
        fn, my = fn + p.sum(), my - (xi * c * p).sum()
    np.testing.assert_allclose(f[2], fn, rtol=1e-7)
    np.testing.assert_allclose(mo[1], my, rtol=1e-7)
    assert my * w_y < 0
